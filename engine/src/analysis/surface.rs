//! Original surface height z_s (physics.md §9, "Original surface height z_s"; [P §3.3, §4.1]
//! only say "original surface").

use super::exterior::Exterior;
use super::geometry::Lateral;

/// Surface height from the probe exterior of the initial target: the mean, over (x, y) columns
/// about `column_m` wide that tile the periodic cross-section, of the height of the highest solid
/// point in the column (the top face of its highest non-exterior voxel). Returns the height (m),
/// the number of columns, and how many columns held no solid at all (skipped).
pub fn exterior_surface_z(ext: &Exterior, column_m: f64) -> (f64, [usize; 2], usize) {
    let [nx, ny, _] = ext.spec.n;
    let tops = ext.column_tops();
    // Blocks of whole voxel columns: n_b = round(L / column) blocks per axis, voxel i in block
    // ⌊i n_b / n⌋, so the blocks tile the period exactly (they differ by at most one voxel).
    let nb = [0, 1].map(|k| ((ext.spec.n[k] as f64 * ext.spec.h[k] / column_m).round() as usize).clamp(1, ext.spec.n[k]));
    let mut best = vec![f64::NEG_INFINITY; nb[0] * nb[1]];
    for iy in 0..ny {
        let by = iy * nb[1] / ny;
        for ix in 0..nx {
            if let Some(t) = tops[iy * nx + ix] {
                let b = &mut best[by * nb[0] + ix * nb[0] / nx];
                *b = b.max(t);
            }
        }
    }
    let (mut sum, mut used) = (0.0, 0usize);
    for &b in &best {
        if b.is_finite() {
            sum += b;
            used += 1;
        }
    }
    let empty = best.len() - used;
    (if used > 0 { sum / used as f64 } else { f64::NAN }, nb, empty)
}

/// The simpler variant of physics.md §9: the mean over lateral bins about `bin_m` wide of the
/// highest grain-centre z in the bin (empty bins skipped). NaN when there is no grain.
pub fn grain_top_surface_z(lat: &Lateral, centres: impl Iterator<Item = [f64; 3]>, bin_m: f64) -> f64 {
    let nb = [0, 1].map(|k| ((lat.len[k] / bin_m).round() as usize).max(1));
    let mut best = vec![f64::NEG_INFINITY; nb[0] * nb[1]];
    for c in centres {
        let [u, v] = lat.fractions(c);
        let bx = ((u * nb[0] as f64) as usize).min(nb[0] - 1);
        let by = ((v * nb[1] as f64) as usize).min(nb[1] - 1);
        let b = &mut best[by * nb[0] + bx];
        *b = b.max(c[2]);
    }
    let finite: Vec<f64> = best.into_iter().filter(|b| b.is_finite()).collect();
    if finite.is_empty() { f64::NAN } else { finite.iter().sum::<f64>() / finite.len() as f64 }
}
