-- Forgets which jobs made up a sweep (before linking the current grid); the jobs stay.
DELETE FROM sweep_jobs WHERE sweep_id = ?1;
