-- As ../0004_soft_choice_name.sql: 'soft' is 'soft_choice'. PostgreSQL changes the CHECK in
-- place (SQLite rebuilds the table).
ALTER TABLE queries DROP CONSTRAINT queries_feedback_check;
UPDATE queries SET feedback = 'soft_choice' WHERE feedback = 'soft';
ALTER TABLE queries ADD CONSTRAINT queries_feedback_check
  CHECK (feedback IN ('scale', 'soft_choice'));
