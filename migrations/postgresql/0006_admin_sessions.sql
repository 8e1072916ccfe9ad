-- As ../0006_admin_sessions.sql.
CREATE TABLE admin_sessions (
  id_sha256 TEXT PRIMARY KEY,
  created_at TEXT NOT NULL,
  expires_at TEXT NOT NULL,
  revoked_at TEXT
);
