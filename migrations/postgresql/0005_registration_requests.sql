-- As ../0005_registration_requests.sql.
ALTER TABLE participants ADD COLUMN client_request_sha256 TEXT;
CREATE UNIQUE INDEX participants_client_request ON participants (study_id, client_request_sha256)
  WHERE client_request_sha256 IS NOT NULL;
