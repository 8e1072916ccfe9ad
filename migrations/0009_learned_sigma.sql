-- sigma learned online (protocol "model": {"sigma": {"learn": true, ...}}): the posterior mean
-- and sample standard deviation of sigma in each snapshot, the mean in each learning answer.
-- NULL when the study's sigma is fixed. samples_json then also has "sigma": [s_1, ..., s_M].
ALTER TABLE posterior_snapshots ADD COLUMN mean_sigma REAL;
ALTER TABLE posterior_snapshots ADD COLUMN sd_sigma REAL;
ALTER TABLE answers ADD COLUMN posterior_mean_sigma REAL;
