-- Between-subject conditions (protocol "conditions"): the condition each participant was
-- assigned at registration, with their counterbalancing slot (slot mod the number of
-- conditions); NULL when the protocol has none.
ALTER TABLE participants ADD COLUMN condition_id TEXT;
