INSERT INTO fits (sweep_id, quantity, against, regime, form, exponent, ci_lo, ci_hi, prefactor, points,
                  cells, excluded, r2, bootstrap, seed, computed_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16);
