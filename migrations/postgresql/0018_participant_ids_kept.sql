-- As ../0018_participant_ids_kept.sql: a participant's id is never given again. PostgreSQL's
-- identity column never gives a value twice, so nothing changes here.
SELECT 1;
