-- As ../0014_protocol_versions.sql.
CREATE TABLE protocol_versions (
  study_id TEXT NOT NULL REFERENCES studies (id),
  version BIGINT NOT NULL CHECK (version >= 1),
  protocol_json TEXT NOT NULL,
  protocol_sha256 TEXT NOT NULL,
  trajectory_set_sha256 TEXT,
  created_at TEXT NOT NULL DEFAULT scalestudy_now(),
  PRIMARY KEY (study_id, version)
);
INSERT INTO protocol_versions (study_id, version, protocol_json, protocol_sha256, created_at)
  SELECT id, 1, protocol_json, protocol_sha256, created_at FROM studies;
ALTER TABLE studies ADD COLUMN protocol_version BIGINT NOT NULL DEFAULT 1;
ALTER TABLE participants ADD COLUMN protocol_version BIGINT NOT NULL DEFAULT 1;
