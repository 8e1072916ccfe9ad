-- A registration may carry a client_request_id (the entry page keeps a random one per browser
-- session): a retried registration whose reply was lost returns the same participant instead of
-- leaving an orphan. Only its SHA-256 is stored, like the tokens: a copy of the database cannot
-- be used to resume someone.
ALTER TABLE participants ADD COLUMN client_request_sha256 TEXT;
CREATE UNIQUE INDEX participants_client_request ON participants (study_id, client_request_sha256)
  WHERE client_request_sha256 IS NOT NULL;
