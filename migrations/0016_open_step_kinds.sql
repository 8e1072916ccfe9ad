-- steps.kind without a CHECK list of the kinds: a step kind is registered in the server
-- (server/study/steps/step_types.cc), which writes and reads only the kinds it knows, so a new
-- kind needs no rebuild of this table. SQLite cannot drop a CHECK in place: the table is rebuilt
-- as in 0007 (foreign keys off while migrating, PRAGMA foreign_key_check before committing).
CREATE TABLE steps_new (
  id INTEGER PRIMARY KEY,
  participant_id INTEGER NOT NULL REFERENCES participants (id) ON DELETE CASCADE,
  step_index INTEGER NOT NULL,
  public_id TEXT NOT NULL UNIQUE,           -- opaque id given to the client
  kind TEXT NOT NULL,                       -- a registered step kind (vocabulary.h's StepKind)
  block_position INTEGER,                   -- for the steps of a block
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
