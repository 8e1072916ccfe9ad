-- Protocol versions: a study's protocol changed while it has participants becomes a new version
-- (study/protocol_versions.h). Each version keeps the protocol text as served, its SHA-256 and
-- the fingerprint of the trajectory set it was served with (every version of a study must share
-- one); each participant is bound to the version they registered under and served by it to the
-- end. studies.protocol_json / protocol_sha256 stay the current version's.
CREATE TABLE protocol_versions (
  study_id TEXT NOT NULL REFERENCES studies (id),
  version INTEGER NOT NULL CHECK (version >= 1),
  protocol_json TEXT NOT NULL,
  protocol_sha256 TEXT NOT NULL,
  trajectory_set_sha256 TEXT,               -- NULL: stored before versions (filled at next start)
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  PRIMARY KEY (study_id, version)
);
INSERT INTO protocol_versions (study_id, version, protocol_json, protocol_sha256, created_at)
  SELECT id, 1, protocol_json, protocol_sha256, created_at FROM studies;
ALTER TABLE studies ADD COLUMN protocol_version INTEGER NOT NULL DEFAULT 1;
ALTER TABLE participants ADD COLUMN protocol_version INTEGER NOT NULL DEFAULT 1;
