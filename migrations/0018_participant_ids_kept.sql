-- A participant's id is never given again. SQLite gave the highest id again after its row was
-- deleted (a withdrawal, an experimenter's deletion): the next registration got the deleted
-- participant's id, which earlier exports, the participant's own records and the audit log
-- name. AUTOINCREMENT keeps the highest id ever used (sqlite_sequence). SQLite cannot add it in
-- place, so the table is rebuilt (the migration runner turns foreign keys off while migrating
-- and runs PRAGMA foreign_key_check before committing); the tables that refer to participants
-- keep referring to it by name. An id deleted before this migration may still be given again
-- once: the database no longer knows it.
CREATE TABLE participants_new (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  study_id TEXT NOT NULL REFERENCES studies (id),
  token_sha256 TEXT NOT NULL UNIQUE,        -- the token itself is never stored
  token_nonce TEXT NOT NULL,                -- token = HMAC(server secret, nonce) (token.h)
  label TEXT,
  prolific_pid TEXT,                        -- recruitment ids: only if the protocol says so
  prolific_study_id TEXT,
  prolific_session_id TEXT,
  mturk_worker_id TEXT,
  mturk_assignment_id TEXT,
  user_agent TEXT,
  seed INTEGER NOT NULL,                    -- seeds every random choice for this participant
  counterbalance_slot INTEGER NOT NULL,     -- which block order (balanced across participants)
  status TEXT NOT NULL DEFAULT 'started'
    CHECK (status IN ('started', 'in_progress', 'completed', 'withdrawn', 'returned',
                      'timed_out')),
  current_step INTEGER NOT NULL DEFAULT 0,  -- index of the step the participant is on
  consent_version TEXT,
  consent_given INTEGER CHECK (consent_given IN (0, 1)),
  consent_at TEXT,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  last_seen_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  completed_at TEXT,
  client_request_sha256 TEXT,
  condition_id TEXT,
  revision INTEGER NOT NULL DEFAULT 0,
  preview INTEGER NOT NULL DEFAULT 0 CHECK (preview IN (0, 1)),
  protocol_version INTEGER NOT NULL DEFAULT 1
);

INSERT INTO participants_new (id, study_id, token_sha256, token_nonce, label, prolific_pid,
    prolific_study_id, prolific_session_id, mturk_worker_id, mturk_assignment_id, user_agent, seed,
    counterbalance_slot, status, current_step, consent_version, consent_given, consent_at,
    created_at, last_seen_at, completed_at, client_request_sha256, condition_id, revision, preview,
    protocol_version)
  SELECT id, study_id, token_sha256, token_nonce, label, prolific_pid, prolific_study_id,
    prolific_session_id, mturk_worker_id, mturk_assignment_id, user_agent, seed,
    counterbalance_slot, status, current_step, consent_version, consent_given, consent_at,
    created_at, last_seen_at, completed_at, client_request_sha256, condition_id, revision, preview,
    protocol_version
  FROM participants;
DROP TABLE participants;
ALTER TABLE participants_new RENAME TO participants;

CREATE UNIQUE INDEX participants_prolific ON participants (study_id, prolific_pid)
  WHERE prolific_pid IS NOT NULL;
CREATE INDEX participants_study_slot ON participants (study_id, counterbalance_slot);
CREATE UNIQUE INDEX participants_client_request ON participants (study_id, client_request_sha256)
  WHERE client_request_sha256 IS NOT NULL;
