-- scalestudy schema, version 1. Forward-only: later changes are new numbered files.
-- Times are UTC ISO-8601 text. Slider answers are stored as level indices (integers) with the
-- step epsilon, so mu = -1 + level * epsilon has no floating-point drift. psi > 0 / a positive
-- value prefers trajectory A, the first, shown on the left (learner/feedback_model.h).

CREATE TABLE studies (
  id TEXT PRIMARY KEY,                      -- the protocol's study id
  title TEXT NOT NULL,
  protocol_json TEXT NOT NULL,              -- the protocol as loaded, for reproducibility
  protocol_sha256 TEXT NOT NULL,
  is_open INTEGER NOT NULL DEFAULT 1 CHECK (is_open IN (0, 1)),
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE participants (
  id INTEGER PRIMARY KEY,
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
    CHECK (status IN ('started', 'in_progress', 'completed', 'withdrawn', 'returned')),
  current_step INTEGER NOT NULL DEFAULT 0,  -- index of the step the participant is on
  consent_version TEXT,
  consent_given INTEGER CHECK (consent_given IN (0, 1)),
  consent_at TEXT,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  last_seen_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  completed_at TEXT
);
CREATE UNIQUE INDEX participants_prolific ON participants (study_id, prolific_pid)
  WHERE prolific_pid IS NOT NULL;
CREATE INDEX participants_study_slot ON participants (study_id, counterbalance_slot);

-- The order of a participant's query blocks (position 0, 1, ... -> the protocol's block index).
CREATE TABLE block_assignments (
  participant_id INTEGER NOT NULL REFERENCES participants (id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  block_index INTEGER NOT NULL,
  PRIMARY KEY (participant_id, position)
);

-- Every step shown to a participant, in order; answered steps carry the request that answered
-- them, so a repeated identical submission returns the stored result (idempotency).
CREATE TABLE steps (
  id INTEGER PRIMARY KEY,
  participant_id INTEGER NOT NULL REFERENCES participants (id) ON DELETE CASCADE,
  step_index INTEGER NOT NULL,
  public_id TEXT NOT NULL UNIQUE,           -- opaque id given to the client
  kind TEXT NOT NULL CHECK (kind IN ('consent', 'instructions', 'quiz', 'form', 'query',
                                     'rating', 'survey', 'complete')),
  block_position INTEGER,                   -- for query and rating steps
  payload_json TEXT NOT NULL,               -- what the page was given
  shown_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  answered_at TEXT,
  request_sha256 TEXT,                      -- of the accepted request body
  response_json TEXT,
  UNIQUE (participant_id, step_index)
);

CREATE TABLE queries (
  step_id INTEGER PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position INTEGER NOT NULL,
  query_index INTEGER NOT NULL,             -- within its block
  role TEXT NOT NULL CHECK (role IN ('learning', 'validation')),
  feedback TEXT NOT NULL CHECK (feedback IN ('scale', 'soft')),
  epsilon REAL NOT NULL,
  algorithm TEXT NOT NULL CHECK (algorithm IN ('information', 'regret', 'random')),
  trajectory_a TEXT NOT NULL,               -- trajectory ids as in the set's features.csv
  trajectory_b TEXT NOT NULL,
  score REAL                                -- the strategy's score (IG in bits, ...)
);

CREATE TABLE answers (
  step_id INTEGER PRIMARY KEY REFERENCES queries (step_id) ON DELETE CASCADE,
  level INTEGER NOT NULL,                   -- slider level index
  value REAL NOT NULL,                      -- -1 + level * epsilon, for readers of the table
  rt_ms INTEGER,
  slider_start REAL,
  moved INTEGER,
  replays INTEGER,
  meta_json TEXT,                           -- every client measurement as sent
  posterior_mean_w_json TEXT,               -- after this answer (learning blocks)
  posterior_mean_alpha REAL,
  acceptance_rate REAL,
  query_score REAL,                         -- the query's score when it was chosen
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE ratings (
  step_id INTEGER PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position INTEGER NOT NULL,
  trajectory TEXT NOT NULL,                 -- the learned optimum that was shown
  rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 5),
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

-- Preference forms and post-surveys.
CREATE TABLE surveys (
  step_id INTEGER PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  kind TEXT NOT NULL CHECK (kind IN ('form', 'survey')),
  response_json TEXT NOT NULL,
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE quiz_attempts (
  id INTEGER PRIMARY KEY,
  step_id INTEGER NOT NULL REFERENCES steps (id) ON DELETE CASCADE,
  attempt INTEGER NOT NULL,
  response_json TEXT NOT NULL,
  correct INTEGER NOT NULL CHECK (correct IN (0, 1)),
  request_sha256 TEXT NOT NULL,             -- a retried identical attempt is not stored twice
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  UNIQUE (step_id, attempt)
);

CREATE TABLE client_events (
  id INTEGER PRIMARY KEY,
  participant_id INTEGER NOT NULL REFERENCES participants (id) ON DELETE CASCADE,
  step_id INTEGER REFERENCES steps (id) ON DELETE CASCADE,
  kind TEXT NOT NULL,
  payload_json TEXT,
  client_time_ms REAL,
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX client_events_participant ON client_events (participant_id);

-- Posterior summaries (and optionally samples) after each answer of a learning block; the
-- posterior itself can be rebuilt by replaying the answers with the participant's seed.
CREATE TABLE posterior_snapshots (
  participant_id INTEGER NOT NULL REFERENCES participants (id) ON DELETE CASCADE,
  block_position INTEGER NOT NULL,
  answer_count INTEGER NOT NULL,
  mean_w_json TEXT NOT NULL,
  mean_alpha REAL NOT NULL,
  step_size REAL NOT NULL,
  samples_json TEXT,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  PRIMARY KEY (participant_id, block_position, answer_count)
);

-- That a deletion happened (withdrawal or admin), with no personal data.
CREATE TABLE deletions (
  id INTEGER PRIMARY KEY,
  study_id TEXT NOT NULL,
  reason TEXT NOT NULL CHECK (reason IN ('withdrawn', 'admin')),
  deleted_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
