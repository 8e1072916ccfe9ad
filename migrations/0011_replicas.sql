-- Several servers on one database (the PostgreSQL store; harmless on SQLite):
-- - participants.revision counts the writes of a participant's progress; a server that holds a
--   participant in memory compares it on every request and reloads when another server has
--   moved the participant on, and every write requires the revision it read (no lost update);
-- - studies.next_counterbalance_slot is the next registration's slot, taken by
--   UPDATE ... RETURNING in the registration's transaction: concurrent registrations through
--   any number of servers get distinct, gap-free slots;
-- - link_secrets holds a fingerprint (HMAC of a fixed text, never the key) of the secret that
--   participant links are made with, so that a server started with another secret file refuses
--   to start even before the first participant exists.
ALTER TABLE participants ADD COLUMN revision INTEGER NOT NULL DEFAULT 0;
ALTER TABLE studies ADD COLUMN next_counterbalance_slot INTEGER NOT NULL DEFAULT 0;
UPDATE studies SET next_counterbalance_slot = COALESCE(
  (SELECT MAX(counterbalance_slot) + 1 FROM participants p WHERE p.study_id = studies.id), 0);
CREATE TABLE link_secrets (
  id INTEGER PRIMARY KEY CHECK (id = 1),  -- one row: one secret per database
  fingerprint TEXT NOT NULL,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
