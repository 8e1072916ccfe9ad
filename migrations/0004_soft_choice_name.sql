-- One name for the soft-choice feedback everywhere: 'soft_choice', as the API, the protocols and
-- the exports say (0001 stored 'soft'). SQLite cannot change a CHECK constraint in place, so the
-- table is rebuilt (the migration runner turns foreign keys off while migrating and runs
-- PRAGMA foreign_key_check before committing); answers keep referring to it by name.
CREATE TABLE queries_new (
  step_id INTEGER PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position INTEGER NOT NULL,
  query_index INTEGER NOT NULL,             -- within its block
  role TEXT NOT NULL CHECK (role IN ('learning', 'validation')),
  feedback TEXT NOT NULL CHECK (feedback IN ('scale', 'soft_choice')),
  epsilon REAL NOT NULL,
  algorithm TEXT NOT NULL CHECK (algorithm IN ('information', 'regret', 'random')),
  trajectory_a TEXT NOT NULL,               -- trajectory ids as in the set's features.csv
  trajectory_b TEXT NOT NULL,
  score REAL                                -- the strategy's score (IG in bits, ...)
);
INSERT INTO queries_new (step_id, block_position, query_index, role, feedback, epsilon, algorithm,
                         trajectory_a, trajectory_b, score)
  SELECT step_id, block_position, query_index, role,
         CASE feedback WHEN 'soft' THEN 'soft_choice' ELSE feedback END,
         epsilon, algorithm, trajectory_a, trajectory_b, score
  FROM queries;
DROP TABLE queries;
ALTER TABLE queries_new RENAME TO queries;
