-- How many launches and retryable failures an imported finished job took where it ran.
UPDATE jobs SET attempt = ?2, failures = ?3 WHERE hash = ?1;
