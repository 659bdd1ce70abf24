DELETE FROM fits WHERE sweep_id = ?1;
