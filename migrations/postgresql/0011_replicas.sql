-- As ../0011_replicas.sql.
ALTER TABLE participants ADD COLUMN revision BIGINT NOT NULL DEFAULT 0;
ALTER TABLE studies ADD COLUMN next_counterbalance_slot BIGINT NOT NULL DEFAULT 0;
UPDATE studies SET next_counterbalance_slot = COALESCE(
  (SELECT MAX(counterbalance_slot) + 1 FROM participants p WHERE p.study_id = studies.id), 0);
CREATE TABLE link_secrets (
  id BIGINT PRIMARY KEY CHECK (id = 1),
  fingerprint TEXT NOT NULL,
  created_at TEXT NOT NULL DEFAULT scalestudy_now()
);
