-- The spread of each posterior snapshot (sample standard deviations of w_j and alpha), for the
-- dashboard's error bars. samples_json (0001) is filled for the last answer of each learning
-- block: {"alpha": [a_1, ..., a_M], "delta": [delta(w_1), ...], "w": [[w_11, ..., w_1d], ...]},
-- the posterior that chose the block's rated trajectory, at full double precision.
ALTER TABLE posterior_snapshots ADD COLUMN sd_w_json TEXT;
ALTER TABLE posterior_snapshots ADD COLUMN sd_alpha REAL;
