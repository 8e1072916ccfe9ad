-- Preview participants (a study's preview link, for experimenters and ethics boards): the whole
-- study with its real learning, but no counterbalancing slot of the study's counter, no place
-- under the participant cap, left out of the analysis and the dashboard's counts, marked in every
-- export table, deleted together in one action.
ALTER TABLE participants ADD COLUMN preview INTEGER NOT NULL DEFAULT 0 CHECK (preview IN (0, 1));
