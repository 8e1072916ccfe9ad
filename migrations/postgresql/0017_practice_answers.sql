-- As ../0017_practice_answers.sql.
CREATE TABLE practice_answers (
  step_id BIGINT PRIMARY KEY REFERENCES steps (id) ON DELETE CASCADE,
  block_position BIGINT NOT NULL,
  block TEXT NOT NULL,
  trajectory_a TEXT NOT NULL,
  trajectory_b TEXT NOT NULL,
  feedback TEXT NOT NULL CHECK (feedback IN ('scale', 'soft_choice')),
  response DOUBLE PRECISION NOT NULL,
  level BIGINT NOT NULL,
  feedback_text TEXT NOT NULL,
  rt_ms BIGINT,
  meta TEXT NOT NULL DEFAULT '{}',
  received_at TEXT NOT NULL DEFAULT scalestudy_now()
);
