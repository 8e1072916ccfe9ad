-- As ../0009_learned_sigma.sql.
ALTER TABLE posterior_snapshots ADD COLUMN mean_sigma DOUBLE PRECISION;
ALTER TABLE posterior_snapshots ADD COLUMN sd_sigma DOUBLE PRECISION;
ALTER TABLE answers ADD COLUMN posterior_mean_sigma DOUBLE PRECISION;
