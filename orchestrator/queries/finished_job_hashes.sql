-- Every finished job in the database, of any sweep or of none (a job the study file no longer
-- lists stays in `jobs` with its result).
SELECT hash FROM jobs WHERE state = 'done';
