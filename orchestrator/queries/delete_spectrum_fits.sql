DELETE FROM spectrum_fits WHERE sweep_id = ?1;
