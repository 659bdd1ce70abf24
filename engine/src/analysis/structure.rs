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

/// Grain volume fraction (by centre) in shells of `width_m` around `centre`, lower half-space
/// z ≤ centre z only; `shells` shells.
pub fn shell_filling(lat: &Lateral, pos: &[[f64; 3]], radius: &[f64], centre: [f64; 3], width_m: f64, shells: usize) -> Vec<f64> {
    let mut vol = vec![0.0; shells];
    for (p, &r) in pos.iter().zip(radius) {
        if p[2] > centre[2] {
            continue;
        }
        let d = lat.separation(*p, centre);
        let k = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() / width_m) as usize;
        if k < shells {
            vol[k] += 4.0 / 3.0 * PI * r * r * r;
        }
    }
    (0..shells)
        .map(|k| {
            let shell = 2.0 / 3.0 * PI * width_m.powi(3) * (((k + 1) as f64).powi(3) - (k as f64).powi(3));
            vol[k] / shell
        })
        .collect()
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
            writeln!(w, "{lo},{hi},filling_initial,filling_final,relative_initial,relative_final")?;
            for b in bins {
                writeln!(w, "{:e},{:e},{:e},{:e},{:e},{:e}", b.lo_m, b.hi_m, b.filling_initial, b.filling_final, b.relative_initial, b.relative_final)?;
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
