-- Client events are sent by the participant's page (POST /api/participants/{token}/events) with
-- the browser tab's random id and a sequence number per tab, so that a batch sent twice (a
-- beacon, then a retry) is stored once. Rows from before this migration have neither.
ALTER TABLE client_events ADD COLUMN tab TEXT;
ALTER TABLE client_events ADD COLUMN seq INTEGER;
CREATE UNIQUE INDEX client_events_once ON client_events (participant_id, tab, seq);
