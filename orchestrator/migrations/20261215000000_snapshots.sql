-- Snapshot runs ([[snapshots]] of a study): an impact of the grid run again to an earlier time, so
-- that its state at that time is in the database. They belong to the sweep but are not impacts of
-- its grid: fits, plots and per-cell statistics leave them out.
ALTER TABLE sweep_jobs ADD COLUMN snapshot INTEGER NOT NULL DEFAULT 0;
