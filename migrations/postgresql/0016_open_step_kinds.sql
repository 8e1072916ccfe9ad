-- As ../0016_open_step_kinds.sql: steps.kind without a CHECK list of the kinds (the server
-- registers them).
ALTER TABLE steps DROP CONSTRAINT steps_kind_check;
