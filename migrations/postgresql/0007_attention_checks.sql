-- As ../0007_attention_checks.sql: steps may be of kind 'attention_check' (the CHECK changed in
-- place; SQLite rebuilds the table), and their answers have a table of their own.
ALTER TABLE steps DROP CONSTRAINT steps_kind_check;
ALTER TABLE steps ADD CONSTRAINT steps_kind_check
  CHECK (kind IN ('consent', 'instructions', 'quiz', 'form', 'query', 'attention_check',
                  'rating', 'survey', 'complete'));

CREATE TABLE attention_checks (
  step_id BIGINT PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position BIGINT NOT NULL,
  check_index BIGINT NOT NULL,
  trajectory_a TEXT NOT NULL,
  trajectory_b TEXT NOT NULL,
  expect TEXT NOT NULL CHECK (expect IN ('a', 'equal', 'b')),
  level BIGINT NOT NULL,
  value DOUBLE PRECISION NOT NULL,
  passed BIGINT NOT NULL CHECK (passed IN (0, 1)),
  rt_ms BIGINT,
  meta_json TEXT NOT NULL DEFAULT '{}',
  received_at TEXT NOT NULL DEFAULT scalestudy_now()
);
