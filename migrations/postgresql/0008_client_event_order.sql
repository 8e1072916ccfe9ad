-- As ../0008_client_event_order.sql.
ALTER TABLE client_events ADD COLUMN tab TEXT;
ALTER TABLE client_events ADD COLUMN seq BIGINT;
CREATE UNIQUE INDEX client_events_once ON client_events (participant_id, tab, seq);
