-- Practice questions (a protocol block's "practice", server/study/steps/practice_step.cc): a
-- query shown before its block, answered like the block's queries, answered back with the
-- protocol's feedback text, never learned from. Its columns are the step kind's StepTable.
CREATE TABLE practice_answers (
  step_id INTEGER PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position INTEGER NOT NULL,
  block TEXT NOT NULL,                      -- the block's id in the protocol
  trajectory_a TEXT NOT NULL,
  trajectory_b TEXT NOT NULL,
  feedback TEXT NOT NULL CHECK (feedback IN ('scale', 'soft_choice')),  -- the block's
  response REAL NOT NULL,                   -- -1 + level * epsilon; > 0 prefers A
  level INTEGER NOT NULL,
  feedback_text TEXT NOT NULL,              -- the protocol's text the participant was shown
  rt_ms INTEGER,
  meta TEXT NOT NULL DEFAULT '{}',
  received_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
