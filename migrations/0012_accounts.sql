-- Experimenter accounts (`scalestudy accounts`), their memberships of studies, and the audit log:
-- - accounts: a person by email, superuser or experimenter; the password only as its argon2id
--   hash (libsodium's crypto_pwhash_str), null until the one-time setup link was used (only the
--   link token's SHA-256 is kept, with its expiry); a disabled account cannot log in;
-- - study_members: an experimenter's role in one study (owner, analyst or viewer);
-- - admin_sessions.account_id: whose login a session is (null: the admin token's, a superuser);
-- - audit_log: who did what, when and from where; rows are only ever inserted.
CREATE TABLE accounts (
  id INTEGER PRIMARY KEY,
  email TEXT NOT NULL UNIQUE,
  role TEXT NOT NULL CHECK (role IN ('superuser', 'experimenter')),
  password_hash TEXT,
  setup_sha256 TEXT UNIQUE,
  setup_expires_at TEXT,
  disabled INTEGER NOT NULL DEFAULT 0 CHECK (disabled IN (0, 1)),
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE TABLE study_members (
  study_id TEXT NOT NULL,
  account_id INTEGER NOT NULL REFERENCES accounts (id) ON DELETE CASCADE,
  role TEXT NOT NULL CHECK (role IN ('owner', 'analyst', 'viewer')),
  PRIMARY KEY (study_id, account_id)
);
ALTER TABLE admin_sessions ADD COLUMN account_id INTEGER REFERENCES accounts (id) ON DELETE CASCADE;
CREATE TABLE audit_log (
  id INTEGER PRIMARY KEY,
  at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  actor TEXT NOT NULL,
  action TEXT NOT NULL,
  study_id TEXT,
  detail TEXT NOT NULL DEFAULT '',
  address TEXT NOT NULL DEFAULT ''
);
CREATE INDEX audit_log_by_study ON audit_log (study_id, id);
