SELECT quantity, against, regime, form, exponent, ci_lo, ci_hi, prefactor, points, cells, excluded, r2
FROM fits WHERE sweep_id = ?1 ORDER BY rowid;
