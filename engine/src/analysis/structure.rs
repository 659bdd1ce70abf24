//! Structure of the bed: coordination histogram (physics.md §5, [P §3.1, Fig. 2a]), density
//! profiles in a column below the impact point and in shells around it (physics.md §9 "Density
//! profiles", [P Fig. 3]), and the displacement field of a slice ([P Fig. 4]).

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::io::Write;
use std::path::Path;

use serde::Serialize;

use super::cells::CellList;
use super::geometry::Lateral;
use super::spectrum;
use super::Analysis;
use crate::error::EngineError;
use crate::io::dump::write_atomic;

/// Coordination numbers: neighbours with centre distance d ≤ r_i + r_j (physics.md §5).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coordination {
    /// Contacts per grain → number of grains.
    pub histogram: BTreeMap<usize, usize>,
    /// Mean over all grains counted.
    pub mean: f64,
    /// Mean over the interior grains (more than 2R from the bottom and below z_s − 2R), the
    /// measure of the target recipe (physics.md §8).
    pub mean_interior: Option<f64>,
    /// Grains counted.
    pub grains: usize,
    /// Interior grains.
    pub interior_grains: usize,
}

/// One bin of a density profile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProfileBin {
    /// Lower edge: depth below z_s (column) or distance from the impact point (shells) (m).
    pub lo_m: f64,
    /// Upper edge (m).
    pub hi_m: f64,
    /// Grain volume fraction before.
    pub filling_initial: f64,
    /// Grain volume fraction after.
    pub filling_final: f64,
    /// filling_initial / reference filling.
    pub relative_initial: f64,
    /// filling_final / reference filling.
    pub relative_final: f64,
    /// Fraction of the bin's nominal volume (half-shell, or column slab) that lies in the sampled
    /// bed: below 1 for shells reaching beyond half the box side or below the bed's floor, and for
    /// a column bin reaching below the floor. The fillings are per sampled volume.
    pub sampled_fraction: f64,
}

/// Displacement x(t_end) − x(t₀) of one target grain (minimum image in x, y).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Displacement {
    /// Grain id.
    pub id: u64,
    /// Initial position (m).
    pub initial_m: [f64; 3],
    /// Displacement (m).
    pub displacement_m: [f64; 3],
}

/// The displacement field of the slice in two numbers, for the paper's description of Fig. 4
/// [P §3.1]: "Around the projectile impact point, a radial motion of the material is observed
/// [...] outside the final crater formed – an exclusively downward motion of the target [...] no
/// crater rims are observed". Only grains that moved by at least half a grain radius and were not
/// ejected (final centre below z_s + the ejecta cut) count; O = (x₀, y₀, z_s) is the impact point
/// on the original surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DisplacementPattern {
    /// Smallest displacement counted (m): R/2.
    pub moved_threshold_m: f64,
    /// Radius of the near zone around O (m): the crater depth d, at least 2R.
    pub near_radius_m: f64,
    /// Moved grains that started within the near zone.
    pub near_moved: usize,
    /// Their median cosine between the displacement and the outward direction from O (1 =
    /// radial; the pattern counts as radial at ≥ cos 45° = 0.71).
    pub near_median_cos_radial: Option<f64>,
    /// Lateral distance from the impact axis beyond which a grain is outside the crater (m): the
    /// crater radius r.
    pub outside_lateral_m: f64,
    /// Moved grains that started outside the crater (lateral distance > r, below z_s).
    pub outside_moved: usize,
    /// The fraction of them that moved down (Δz < 0): 1 for an exclusively downward motion; the
    /// rest moved up, as a rim would.
    pub outside_downward_fraction: Option<f64>,
}

/// The [`DisplacementPattern`] of `slice` around the impact point `origin` = (x₀, y₀, z_s), for
/// a crater of `depth_m` and `radius_m`; grains whose final centre is at or above `ejected_z_m`
/// are left out.
pub fn displacement_pattern(
    slice: &[Displacement],
    origin: [f64; 3],
    lat: &Lateral,
    grain_radius_m: f64,
    depth_m: f64,
    radius_m: f64,
    ejected_z_m: f64,
) -> DisplacementPattern {
    let threshold = 0.5 * grain_radius_m;
    let near_radius = depth_m.max(2.0 * grain_radius_m);
    let (mut cosines, mut outside, mut down) = (Vec::new(), 0usize, 0usize);
    for g in slice {
        let d = g.displacement_m;
        let moved = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if moved < threshold || g.initial_m[2] + d[2] >= ejected_z_m {
            continue;
        }
        let rel = lat.separation(g.initial_m, origin);
        let dist = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]).sqrt();
        if dist < near_radius && dist > 0.0 {
            cosines.push((rel[0] * d[0] + rel[1] * d[1] + rel[2] * d[2]) / (dist * moved));
        }
        if (rel[0] * rel[0] + rel[1] * rel[1]).sqrt() > radius_m && rel[2] < 0.0 {
            outside += 1;
            down += usize::from(d[2] < 0.0);
        }
    }
    cosines.sort_by(f64::total_cmp);
    let median = (!cosines.is_empty()).then(|| {
        let n = cosines.len();
        if n % 2 == 1 { cosines[n / 2] } else { 0.5 * (cosines[n / 2 - 1] + cosines[n / 2]) }
    });
    DisplacementPattern {
        moved_threshold_m: threshold,
        near_radius_m: near_radius,
        near_moved: cosines.len(),
        near_median_cos_radial: median,
        outside_lateral_m: radius_m,
        outside_moved: outside,
        outside_downward_fraction: (outside > 0).then(|| down as f64 / outside as f64),
    }
}

/// The structure block of an analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Structure {
    /// Coordination of the initial target grains.
    pub coordination_initial: Coordination,
    /// Coordination of the final non-ejected grains.
    pub coordination_final: Coordination,
    /// Reference filling factor: the initial target's, between z_bottom + 2R and z_s − 2R.
    pub reference_filling: f64,
    /// Column profile: a square column `column_width_m` wide on the impact axis, bins in depth
    /// below z_s; grain volume split exactly between bins (spherical segments).
    pub column_profile: Vec<ProfileBin>,
    /// Column width (m).
    pub column_width_m: f64,
    /// Shell profile: shells around (x₀, y₀, z_s) in the lower half-space, grains counted by
    /// centre.
    pub shell_profile: Vec<ProfileBin>,
    /// Displacements of the target grains in the slice |y − y₀| ≤ half thickness (written to a
    /// CSV file by [`write_structure_files`], not serialised).
    #[serde(skip)]
    pub displacement_slice: Vec<Displacement>,
    /// Number of grains in the displacement slice.
    pub displacement_slice_grains: usize,
    /// The slice's displacement field in numbers ([`DisplacementPattern`]).
    pub displacement_pattern: DisplacementPattern,
    /// Slice thickness (m).
    pub slice_thickness_m: f64,
}

/// Coordination of the grains at `pos`; grains with z in `interior` also enter `mean_interior`.
pub fn coordination(lat: Lateral, pos: &[[f64; 3]], radius: &[f64], interior: [f64; 2]) -> Coordination {
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    let mut counts = vec![0usize; pos.len()];
    if !pos.is_empty() {
        let cells = CellList::new(lat, pos, 2.0 * r_max);
        for i in 0..pos.len() {
            cells.for_each_near(pos[i], |j| {
                if j > i {
                    let d = lat.separation(pos[i], pos[j]);
                    let reach = radius[i] + radius[j];
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= reach * reach {
                        counts[i] += 1;
                        counts[j] += 1;
                    }
                }
            });
        }
    }
    let mut histogram = BTreeMap::new();
    for &c in &counts {
        *histogram.entry(c).or_default() += 1;
    }
    let inner: Vec<usize> = (0..pos.len()).filter(|&i| pos[i][2] >= interior[0] && pos[i][2] <= interior[1]).collect();
    let mean = if pos.is_empty() { 0.0 } else { counts.iter().sum::<usize>() as f64 / pos.len() as f64 };
    let mean_interior = (!inner.is_empty()).then(|| inner.iter().map(|&i| counts[i]).sum::<usize>() as f64 / inner.len() as f64);
    Coordination { histogram, mean, mean_interior, grains: pos.len(), interior_grains: inner.len() }
}

/// Volume of a sphere of radius `r` centred at height 0 that lies below height `t` (m³).
fn sphere_volume_below(r: f64, t: f64) -> f64 {
    let t = t.clamp(-r, r);
    PI * (r * r * (t + r) - (t * t * t + r * r * r) / 3.0)
}

/// Grain volume fraction in depth bins of `bin_m` below `z_s` inside the square column of
/// half-width `half_m` on the axis; `bins` bins. Each grain's volume is split exactly between
/// the bins its sphere crosses; grains are selected laterally by centre.
#[allow(clippy::too_many_arguments)]
pub fn column_filling(lat: &Lateral, pos: &[[f64; 3]], radius: &[f64], axis: [f64; 2], z_s: f64, half_m: f64, bin_m: f64, bins: usize) -> Vec<f64> {
    let mut vol = vec![0.0; bins];
    if bins == 0 {
        return vol;
    }
    for (p, &r) in pos.iter().zip(radius) {
        let [dx, dy] = lat.min_image(*p, [axis[0], axis[1], 0.0]);
        if dx.abs() > half_m || dy.abs() > half_m {
            continue;
        }
        // Depths covered by the sphere: [z_s − z − r, z_s − z + r].
        let depth = z_s - p[2];
        let k_lo = (((depth - r) / bin_m).floor().max(0.0)) as usize;
        let k_hi = ((depth + r) / bin_m).floor();
        if k_hi < 0.0 {
            continue;
        }
        let k_hi = (k_hi as usize).min(bins - 1);
        for (k, v) in vol.iter_mut().enumerate().take(k_hi + 1).skip(k_lo) {
            // Bin k spans heights z_s − (k+1)b .. z_s − k b, i.e. t ∈ [top − b, top] relative to centre.
            let top = z_s - k as f64 * bin_m - p[2];
            *v += sphere_volume_below(r, top) - sphere_volume_below(r, top - bin_m);
        }
    }
    let area = (2.0 * half_m).min(lat.len[0]) * (2.0 * half_m).min(lat.len[1]);
    vol.iter().map(|v| v / (area * bin_m)).collect()
}

/// Grain volume fraction (by centre) in the shells of `width_m` around `centre`, lower
/// half-space z ≤ centre z only, one per entry of `sampled_m3`: the volume each shell samples
/// ([`shell_volumes`]). A grain counts at its minimum-image distance.
pub fn shell_filling(lat: &Lateral, pos: &[[f64; 3]], radius: &[f64], centre: [f64; 3], width_m: f64, sampled_m3: &[f64]) -> Vec<f64> {
    let mut vol = vec![0.0; sampled_m3.len()];
    for (p, &r) in pos.iter().zip(radius) {
        if p[2] > centre[2] {
            continue;
        }
        let d = lat.separation(*p, centre);
        let k = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / width_m) as usize;
        if k < vol.len() {
            vol[k] += 4.0 / 3.0 * PI * r * r * r;
        }
    }
    vol.iter().zip(sampled_m3).map(|(v, s)| if *s > 0.0 { v / s } else { f64::NAN }).collect()
}

/// (sampled volume (m³), sampled fraction of the half-shell) of each of `shells` shells of
/// `width_m`: a shell reaching beyond half the box side samples only its part inside the periodic
/// cell around the centre, and nothing below `depth_m` under it (the bed's floor),
/// [`half_shell_volume_in_cell`]. The geometry of the profile, the same before and after.
pub fn shell_volumes(lat: &Lateral, width_m: f64, shells: usize, depth_m: f64) -> Vec<(f64, f64)> {
    let (half_x, half_y) = (0.5 * lat.len[0], 0.5 * lat.len[1]);
    (0..shells)
        .map(|k| {
            let (lo, hi) = (k as f64 * width_m, (k + 1) as f64 * width_m);
            let nominal = 2.0 / 3.0 * PI * width_m.powi(3) * (((k + 1) as f64).powi(3) - (k as f64).powi(3));
            let inside = hi <= half_x.min(half_y).min(depth_m);
            let sampled = if inside { nominal } else { half_shell_volume_in_cell(lo, hi, half_x, half_y, depth_m) };
            (sampled, sampled / nominal)
        })
        .collect()
}

/// Volume (m³) of the lower half-shell lo ≤ |x − c| < hi, z ≤ c_z, that lies within
/// |x − c_x| ≤ `half_x`, |y − c_y| ≤ `half_y` (the points whose minimum image about c is in the
/// shell) and above c_z − `depth_m`.
///
/// A shell inside all three bounds is the half-shell, (2π/3)(hi³ − lo³), evaluated as such.
/// Otherwise: V = ∫ρ² dρ ∫dμ f(ρ√(1−μ²)) over μ = cos θ ∈ [max(−1, −depth/ρ), 0], where f(s) is
/// the fraction of the circle of radius s inside the rectangle, exact: 1 − (2/π)[acos(a/s) +
/// acos(b/s)] (each term only when s exceeds that half-width; the two cut arcs cannot overlap
/// while s² ≤ a² + b², and beyond that the circle misses the rectangle). The two outer integrals
/// by the midpoint rule (64 × 256 points; tested against the box volume to 1e-4).
pub fn half_shell_volume_in_cell(lo: f64, hi: f64, half_x: f64, half_y: f64, depth_m: f64) -> f64 {
    if hi <= half_x.min(half_y).min(depth_m) {
        return 2.0 / 3.0 * PI * (hi.powi(3) - lo.powi(3));
    }
    let circle_inside = |s: f64| -> f64 {
        if s * s >= half_x * half_x + half_y * half_y {
            return 0.0;
        }
        let cut = |h: f64| if s > h { (h / s).acos() } else { 0.0 };
        1.0 - 2.0 / PI * (cut(half_x) + cut(half_y))
    };
    const N_RHO: usize = 64;
    const N_MU: usize = 256;
    let d_rho = (hi - lo) / N_RHO as f64;
    let mut total = 0.0;
    for i in 0..N_RHO {
        let rho = lo + (i as f64 + 0.5) * d_rho;
        let mu_min = (-depth_m / rho).max(-1.0);
        let d_mu = -mu_min / N_MU as f64;
        let ring: f64 = (0..N_MU).map(|j| circle_inside(rho * (1.0 - (mu_min + (j as f64 + 0.5) * d_mu).powi(2)).sqrt())).sum();
        total += rho * rho * d_rho * ring * d_mu;
    }
    2.0 * PI * total
}

/// Writes the plot files of an analysis into `dir` (created if missing), each atomically:
/// `column_profile.csv`, `shell_profile.csv` (density profiles), `displacement_slice.csv`
/// (displacement field of the slice), `coordination.csv` and `energy_spectrum.csv` (log bins, 10
/// per decade, with the fitted pdf).
pub fn write_structure_files(dir: &Path, a: &Analysis) -> Result<(), EngineError> {
    std::fs::create_dir_all(dir).map_err(|e| EngineError::io(format!("creating {}", dir.display()), e))?;
    let s = &a.structure;
    let profile = |name: &str, lo: &str, hi: &str, bins: &[ProfileBin]| {
        write_atomic(&dir.join(name), |w| {
            writeln!(w, "{lo},{hi},filling_initial,filling_final,relative_initial,relative_final,sampled_fraction")?;
            for b in bins {
                let (i, f) = (b.filling_initial, b.filling_final);
                writeln!(w, "{:e},{:e},{i:e},{f:e},{:e},{:e},{:e}", b.lo_m, b.hi_m, b.relative_initial, b.relative_final, b.sampled_fraction)?;
            }
            Ok(())
        })
    };
    profile("column_profile.csv", "depth_lo_m", "depth_hi_m", &s.column_profile)?;
    profile("shell_profile.csv", "r_lo_m", "r_hi_m", &s.shell_profile)?;
    write_atomic(&dir.join("displacement_slice.csv"), |w| {
        writeln!(w, "id,x_m,y_m,z_m,dx_m,dy_m,dz_m")?;
        for d in &s.displacement_slice {
            let (p, u) = (d.initial_m, d.displacement_m);
            writeln!(w, "{},{:e},{:e},{:e},{:e},{:e},{:e}", d.id, p[0], p[1], p[2], u[0], u[1], u[2])?;
        }
        Ok(())
    })?;
    write_atomic(&dir.join("coordination.csv"), |w| {
        writeln!(w, "contacts,grains_initial,grains_final")?;
        let max = s.coordination_initial.histogram.keys().chain(s.coordination_final.histogram.keys()).copied().max().unwrap_or(0);
        for c in 0..=max {
            let get = |h: &BTreeMap<usize, usize>| h.get(&c).copied().unwrap_or(0);
            writeln!(w, "{c},{},{}", get(&s.coordination_initial.histogram), get(&s.coordination_final.histogram))?;
        }
        Ok(())
    })?;
    write_atomic(&dir.join("energy_spectrum.csv"), |w| {
        writeln!(w, "e_lo_j,e_hi_j,count,density_per_j,fit_pdf_per_j")?;
        for b in spectrum::log_histogram(&a.ejecta.energies_j, 10) {
            let mid = (b.lo_j * b.hi_j).sqrt();
            let fit = a.ejecta.spectrum_u_j.map(|u| spectrum::pdf(mid, u)).unwrap_or(f64::NAN);
            writeln!(w, "{:e},{:e},{},{:e},{:e}", b.lo_j, b.hi_j, b.count, b.density_per_j, fit)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shells of every radius out to beyond the box's corner tile the sampled box exactly
    /// (4 a b depth); a shell wholly below the floor but within a wide box is the analytic band
    /// π depth (hi² − lo²); a shell inside every bound is the half-shell.
    #[test]
    fn half_shells_in_the_cell_tile_the_box() {
        let (a, b, depth) = (3.0, 2.0, 4.0);
        let total: f64 = (0..60).map(|k| half_shell_volume_in_cell(0.1 * k as f64, 0.1 * (k + 1) as f64, a, b, depth)).sum();
        assert!((total / (4.0 * a * b * depth) - 1.0).abs() < 1e-4, "tiled volume {total} vs {}", 4.0 * a * b * depth);
        let band = half_shell_volume_in_cell(5.0, 6.0, 1e3, 1e3, 4.0);
        assert!((band / (PI * 4.0 * (36.0 - 25.0)) - 1.0).abs() < 1e-4, "band {band}");
        let inner = half_shell_volume_in_cell(1.0, 1.5, a, b, depth);
        assert_eq!(inner, 2.0 / 3.0 * PI * (1.5f64.powi(3) - 1.0));
    }

    /// A field that is radial within the crater depth of O and downward beyond the crater radius
    /// gives cosine 1 and downward fraction 1; tangential motion near O and upward motion outside
    /// (a rim) give 0; grains that barely moved or were ejected do not count.
    #[test]
    fn displacement_pattern_of_known_fields() {
        let lat = Lateral { lo: [0.0, 0.0], len: [100e-6, 100e-6] };
        let o = [50e-6, 50e-6, 60e-6];
        let (r_grain, depth, radius, ejected_z) = (0.76e-6, 20e-6, 12e-6, 63.5e-6);
        let grain = |id: u64, at: [f64; 3], d: [f64; 3]| Displacement { id, initial_m: at, displacement_m: d };
        let field = |near: &dyn Fn([f64; 3]) -> [f64; 3], far: [f64; 3]| {
            let mut v = Vec::new();
            for k in 0..20 {
                let a = k as f64 * 0.3;
                // Near O: 10 µm away, in the lower half-space, in the slice plane.
                let u = [a.cos(), 0.0, -a.sin().abs() - 0.1];
                let n = (u[0] * u[0] + u[2] * u[2]).sqrt();
                let at = [o[0] + 10e-6 * u[0] / n, o[1], o[2] + 10e-6 * u[2] / n];
                v.push(grain(k, at, near([u[0] / n, 0.0, u[2] / n])));
                // Outside the crater: 30 µm off the axis, 5 µm below the surface.
                v.push(grain(100 + k, [o[0] + 30e-6, o[1], o[2] - 5e-6 - k as f64 * 1e-7], far));
            }
            // Barely moved, and ejected: both ignored.
            v.push(grain(500, [o[0] + 30e-6, o[1], o[2] - 5e-6], [0.0, 0.0, 0.1e-6]));
            v.push(grain(501, [o[0] + 30e-6, o[1], o[2] - 1e-6], [0.0, 0.0, 10e-6]));
            v
        };
        let radial = field(&|u| [u[0] * 1e-6, 0.0, u[2] * 1e-6], [0.0, 0.0, -1e-6]);
        let p = displacement_pattern(&radial, o, &lat, r_grain, depth, radius, ejected_z);
        assert_eq!((p.near_moved, p.outside_moved), (20, 20));
        assert!((p.near_median_cos_radial.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(p.outside_downward_fraction, Some(1.0));
        // Tangential near O (perpendicular to the radial direction), upward outside.
        let sideways = field(&|u| [-u[2] * 1e-6, 0.0, u[0] * 1e-6], [0.0, 0.0, 1e-6]);
        let q = displacement_pattern(&sideways, o, &lat, r_grain, depth, radius, ejected_z);
        assert!(q.near_median_cos_radial.unwrap().abs() < 1e-12);
        assert_eq!(q.outside_downward_fraction, Some(0.0));
        assert_eq!(displacement_pattern(&[], o, &lat, r_grain, depth, radius, ejected_z).near_median_cos_radial, None);
    }
}
