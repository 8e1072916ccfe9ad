-- The experimenters' login sessions: `POST /admin/login` with the admin token gives a random
-- session id in a cookie (never the token itself); only its SHA-256 is kept. A session ends when
-- it expires (12 hours) or at logout (revoked_at). Times are UTC ISO 8601 text, as everywhere.
CREATE TABLE admin_sessions (
  id_sha256 TEXT PRIMARY KEY,
  created_at TEXT NOT NULL,
  expires_at TEXT NOT NULL,
  revoked_at TEXT
);
