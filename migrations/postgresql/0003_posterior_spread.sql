-- As ../0003_posterior_spread.sql.
ALTER TABLE posterior_snapshots ADD COLUMN sd_w_json TEXT;
ALTER TABLE posterior_snapshots ADD COLUMN sd_alpha DOUBLE PRECISION;
