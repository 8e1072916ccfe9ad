-- As ../0010_conditions.sql.
ALTER TABLE participants ADD COLUMN condition_id TEXT;
