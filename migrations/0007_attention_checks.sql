-- Attention checks (a protocol block's "attention_checks"): a step of kind 'attention_check',
-- shown to the participant exactly like a query, never used for learning, stored here with
-- whether it was passed. SQLite cannot change the CHECK constraint on steps.kind in place, so
-- the table is rebuilt (the migration runner turns foreign keys off while migrating and runs
-- PRAGMA foreign_key_check before committing); the tables that refer to steps keep doing so by
-- name.
CREATE TABLE steps_new (
  id INTEGER PRIMARY KEY,
  participant_id INTEGER NOT NULL REFERENCES participants (id) ON DELETE CASCADE,
  step_index INTEGER NOT NULL,
  public_id TEXT NOT NULL UNIQUE,           -- opaque id given to the client
  kind TEXT NOT NULL CHECK (kind IN ('consent', 'instructions', 'quiz', 'form', 'query',
                                     'attention_check', 'rating', 'survey', 'complete')),
  block_position INTEGER,                   -- for query, attention check and rating steps
  payload_json TEXT NOT NULL,               -- what the page was given
  shown_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  answered_at TEXT,
  request_sha256 TEXT,                      -- of the accepted request body
  response_json TEXT,
  UNIQUE (participant_id, step_index)
);
INSERT INTO steps_new (id, participant_id, step_index, public_id, kind, block_position,
                       payload_json, shown_at, answered_at, request_sha256, response_json)
  SELECT id, participant_id, step_index, public_id, kind, block_position, payload_json, shown_at,
         answered_at, request_sha256, response_json
  FROM steps;
DROP TABLE steps;
ALTER TABLE steps_new RENAME TO steps;

CREATE TABLE attention_checks (
  step_id INTEGER PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position INTEGER NOT NULL,
  check_index INTEGER NOT NULL,             -- within its block's attention_checks
  trajectory_a TEXT NOT NULL,
  trajectory_b TEXT NOT NULL,
  expect TEXT NOT NULL CHECK (expect IN ('a', 'equal', 'b')),
  level INTEGER NOT NULL,                   -- the answer, as for answers.level
  value REAL NOT NULL,                      -- -1 + level * epsilon; > 0 prefers A
  passed INTEGER NOT NULL CHECK (passed IN (0, 1)),
  rt_ms INTEGER,
  meta_json TEXT NOT NULL DEFAULT '{}',
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
