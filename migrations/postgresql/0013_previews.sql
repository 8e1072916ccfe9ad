-- As ../0013_previews.sql.
ALTER TABLE participants ADD COLUMN preview BIGINT NOT NULL DEFAULT 0 CHECK (preview IN (0, 1));
