//! Crater and ejecta observables of physics.md §9, from an initial and a final snapshot.
//!
//! [`analyze`] matches grains by id (grains missing from the final snapshot are counted, not an
//! error), treats x and y as periodic with the initial snapshot's box, z as free, and computes:
//! - the original surface height z_s ([`surface`]), from the probe-accessible exterior of the
//!   initial target ([`exterior`]: voxels, flood fill, exact distance-transform dilation);
//! - the crater volume from the alpha-shape of the centres ([`alpha`], [`delaunay`]: OVITO's
//!   method, which the paper used), with the voxel estimate of physics.md §9 (b) beside it;
//! - the crater depth, radius, aspect ratio and ellipsoidal volume ([`crater`]), from the
//!   voxel exterior;
//! - the ejecta: yield, origin (projectile or target), clusters ([`clusters`]), energies and the
//!   maximum-likelihood U of the spectrum ([`spectrum`]), depth of origin, energy fraction
//!   ([`ejecta`]);
//! - the structure: coordination, density profiles, displacement field ([`structure`]).
//!
//! Projectile grains (`type` = [`AnalysisOptions::projectile_type`]) of the initial snapshot are
//! not part of the target: they are ignored for z_s and the initial solid volume. In the final
//! snapshot they count like target grains (a lodged projectile fills the crater, as in OVITO).

pub mod alpha;
pub mod cells;
pub mod clusters;
pub mod crater;
pub mod delaunay;
pub mod edt;
pub mod ejecta;
pub mod exterior;
pub mod geometry;
pub mod projectile;
pub mod spectrum;
pub mod structure;
pub mod surface;
pub mod synthetic;

use std::collections::{BTreeMap, HashMap};
use std::time::Instant;

use serde::Serialize;

pub use crater::Crater;
pub use ejecta::Ejecta;
pub use structure::{write_structure_files, Structure};

use crate::error::{EngineError, ParamError};
use crate::io::dump::Snapshot;
use crate::material::Material;
use exterior::{Exterior, GridSpec};
use geometry::Lateral;

/// Parameters of the analysis. Defaults follow physics.md §1 and §9.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// Grain radius R (m), for the heights z_s − 2R and the 2R search floor. Default 0.76 µm
    /// [P §2.1]. Contacts use the snapshots' own radii.
    pub grain_radius_m: f64,
    /// Grain mass m (kg) for E = ½m|v|². Default (4/3)πR³ρ = 3.6776e-15 kg (physics.md §1).
    pub grain_mass_kg: f64,
    /// Probe-sphere radius of the surface construction (m). Default 3 µm [P §3.2].
    pub probe_radius_m: f64,
    /// Voxel edge of the exterior grid (m); x and y are adjusted to tile the period. Default
    /// 0.25 µm (physics.md §9 (b)).
    pub voxel_m: f64,
    /// Ejection height above z_s (m). Default 3.5 µm [P §4.1].
    pub ejecta_cut_m: f64,
    /// Depth below z_s at which the opening diameters D_x, D_y of the radius are measured (m).
    /// `None` (default): 2R, below the surface roughness (physics.md §9 "Radius r" [R]). The
    /// paper measures "the diameter of the crater top opening" [P §3.3] and names no height;
    /// a bowl narrows with depth, so a shallow crater's r depends on this choice.
    pub radius_depth_m: Option<f64>,
    /// Top of the volume slab above z_s (m). Default 5 µm (physics.md §9).
    pub slab_top_m: f64,
    /// Bottom of the volume slab above the bed's lowest grain (m). Default 10 µm (physics.md
    /// §9); clipped to a quarter of the bed thickness for beds thinner than 40 µm.
    pub slab_bottom_margin_m: f64,
    /// Column width for z_s (m). Default 0.5 µm (physics.md §9).
    pub surface_column_m: f64,
    /// Impact axis (x₀, y₀) (m). Default: the centre of the initial box.
    pub impact_xy_m: Option<[f64; 2]>,
    /// `type` of projectile grains. Default 2 (interfaces.md).
    pub projectile_type: u8,
    /// Total impact energy E_tot (J) for the energy fraction. Default: the kinetic energy of the
    /// initial snapshot's projectile grains, when they move.
    pub impact_energy_j: Option<f64>,
    /// Depth-bin width of the column profile (m). Default 1 µm (physics.md §9: 1–2 µm).
    pub profile_bin_m: f64,
    /// Edge of the square column of the column profile (m). Default 10 µm [P Fig. 3a].
    pub column_width_m: f64,
    /// Shell thickness of the shell profile (m). Default 5 µm [P Fig. 3b].
    pub shell_width_m: f64,
    /// Thickness of the displacement slice around y = y₀ (m). Default 10 µm [P Fig. 4].
    pub slice_thickness_m: f64,
    /// Measure in the frame of the drifting bed (default; see [`Frames`]); `false` measures in
    /// the fixed frame of physics.md §9 literally.
    pub bed_frame: bool,
    /// Also measure V, d, r, Y in the other frame (default; [`Frames::other`]). Off where only the
    /// main values are read (the early-stop checks), which saves a second alpha shape and
    /// exterior.
    pub other_frame: bool,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        let m = Material::silica();
        Self {
            grain_radius_m: m.grain_radius_m,
            grain_mass_kg: m.grain_mass_kg(),
            probe_radius_m: 3e-6,
            voxel_m: 0.25e-6,
            ejecta_cut_m: 3.5e-6,
            radius_depth_m: None,
            slab_top_m: 5e-6,
            slab_bottom_margin_m: 10e-6,
            surface_column_m: 0.5e-6,
            impact_xy_m: None,
            projectile_type: 2,
            impact_energy_j: None,
            profile_bin_m: 1e-6,
            column_width_m: 10e-6,
            shell_width_m: 5e-6,
            slice_thickness_m: 10e-6,
            bed_frame: true,
            other_frame: true,
        }
    }
}

impl AnalysisOptions {
    /// Refuses non-physical values, naming the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ParamError::new(field, format!("{v} is not a positive finite number"))) }
        };
        positive("grain_radius_m", self.grain_radius_m)?;
        positive("grain_mass_kg", self.grain_mass_kg)?;
        positive("probe_radius_m", self.probe_radius_m)?;
        positive("voxel_m", self.voxel_m)?;
        positive("ejecta_cut_m", self.ejecta_cut_m)?;
        positive("slab_top_m", self.slab_top_m)?;
        positive("surface_column_m", self.surface_column_m)?;
        positive("profile_bin_m", self.profile_bin_m)?;
        positive("column_width_m", self.column_width_m)?;
        positive("shell_width_m", self.shell_width_m)?;
        positive("slice_thickness_m", self.slice_thickness_m)?;
        if !(self.slab_bottom_margin_m.is_finite() && self.slab_bottom_margin_m >= 0.0) {
            return Err(ParamError::new("slab_bottom_margin_m", format!("{} is not a non-negative length", self.slab_bottom_margin_m)));
        }
        // The dilation keeps distances in voxels in a byte; a probe under two voxels is no probe.
        if !(self.probe_radius_m >= 2.0 * self.voxel_m && self.probe_radius_m <= 250.0 * self.voxel_m) {
            return Err(ParamError::new("voxel_m", format!("{} must lie between probe_radius/250 and probe_radius/2 ({} m)", self.voxel_m, self.probe_radius_m)));
        }
        if let Some(h) = self.radius_depth_m {
            if !(h.is_finite() && h >= 0.0) {
                return Err(ParamError::new("radius_depth_m", format!("{h} is not a non-negative length")));
            }
        }
        if let Some(e) = self.impact_energy_j {
            positive("impact_energy_j", e)?;
        }
        if let Some(xy) = self.impact_xy_m {
            if !(xy[0].is_finite() && xy[1].is_finite()) {
                return Err(ParamError::new("impact_xy_m", format!("{xy:?} is not finite")));
            }
        }
        Ok(())
    }
}

/// The original surface and the reference geometry of the analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Surface {
    /// z_s (m): see `surface_definition`.
    pub surface_z_m: f64,
    /// How z_s was computed (physics.md §9 asks that it be reported).
    pub surface_definition: String,
    /// The simpler variant of physics.md §9: mean over 2 × 2 µm² bins of the highest grain
    /// centre (m), for comparison.
    pub surface_z_grain_top_m: f64,
    /// Lowest target-grain centre of the initial snapshot (m).
    pub bottom_z_m: f64,
    /// Highest target-grain centre of the initial snapshot (m).
    pub top_grain_z_m: f64,
    /// Columns without any solid voxel (skipped in the mean).
    pub empty_columns: usize,
    /// The impact axis (x₀, y₀) (m).
    pub impact_xy_m: [f64; 2],
}

/// Grain bookkeeping: matching by id.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GrainCounts {
    /// Grains in the initial snapshot.
    pub initial: usize,
    /// Projectile grains in the initial snapshot.
    pub initial_projectile: usize,
    /// Grains in the final snapshot.
    #[serde(rename = "final")]
    pub final_: usize,
    /// Initial grains absent from the final snapshot (deleted by the code that ran, e.g. lost
    /// atoms); counted, not an error.
    pub missing_in_final: usize,
    /// Final grains whose id is not in the initial snapshot.
    pub new_in_final: usize,
}

/// Everything [`analyze`] measures. `crater` and `ejecta` are the objects of result.json.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The original surface.
    pub surface: Surface,
    /// Grain matching.
    pub grains: GrainCounts,
    /// Crater observables.
    pub crater: Crater,
    /// Ejecta observables.
    pub ejecta: Ejecta,
    /// The frame of the measurement and the values in the other frame (`None` when no grain
    /// below the slab defines the bed's drift).
    pub frames: Option<Frames>,
    /// Structure of the bed.
    pub structure: Structure,
    /// What became of the projectile aggregate (`None` without projectile grains).
    pub projectile: Option<projectile::ProjectileFate>,
    /// Wall time of each phase (s), for benchmarks; not serialised.
    #[serde(skip)]
    pub timings_s: Vec<(&'static str, f64)>,
}

fn input_err(which: &str, reason: impl Into<String>) -> EngineError {
    EngineError::Input { path: format!("{which} snapshot"), reason: reason.into() }
}

/// Analyses an impact: `initial` at t₀, `final_` at t_end (physics.md §9).
pub fn analyze(initial: &Snapshot, final_: &Snapshot, opts: &AnalysisOptions) -> Result<Analysis, EngineError> {
    opts.validate()?;
    for (which, s) in [("initial", initial), ("final", final_)] {
        s.check_lengths().map_err(|r| input_err(which, r))?;
        let bad = (0..s.len()).find(|&i| !(s.pos[i].iter().chain(&s.vel[i]).all(|v| v.is_finite()) && s.radius[i] > 0.0));
        if let Some(i) = bad {
            return Err(input_err(which, format!("grain {}: non-finite position or velocity, or non-positive radius", s.id[i])));
        }
    }
    let mut timings = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, timings: &mut Vec<(&'static str, f64)>| {
        timings.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };

    let len = initial.box_len();
    let lat = Lateral { lo: [initial.box_lo[0], initial.box_lo[1]], len: [len[0], len[1]] };
    let flen = final_.box_len();
    for k in 0..2 {
        if !(len[k] > 0.0 && len[k].is_finite()) {
            return Err(input_err("initial", format!("box edge {} on axis {} is not positive", len[k], k)));
        }
        if (flen[k] - len[k]).abs() > 1e-9 * len[k] || (final_.box_lo[k] - initial.box_lo[k]).abs() > 1e-9 * len[k] {
            return Err(input_err("final", format!("periodic box on axis {k} differs from the initial one ({}..{} vs {}..{})", final_.box_lo[k], final_.box_hi[k], initial.box_lo[k], initial.box_hi[k])));
        }
    }
    let axis = opts.impact_xy_m.unwrap_or([lat.lo[0] + 0.5 * lat.len[0], lat.lo[1] + 0.5 * lat.len[1]]);
    let ptype = opts.projectile_type;
    let (r_p, h) = (opts.probe_radius_m, opts.voxel_m);

    // Target of the initial snapshot (its projectile is still in flight).
    let target: Vec<usize> = (0..initial.len()).filter(|&i| initial.kind[i] != ptype).collect();
    if target.is_empty() {
        return Err(input_err("initial", format!("no target grains (every grain has type {ptype})")));
    }
    let target_pos: Vec<[f64; 3]> = target.iter().map(|&i| initial.pos[i]).collect();
    let z_bottom = target_pos.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    let z_top = target_pos.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max);
    // Slab bottom (physics.md §9: z_bottom + 10 µm). Thin test beds keep three quarters of their
    // thickness measurable: the margin is clipped to a quarter of the bed.
    let slab_lo = z_bottom + opts.slab_bottom_margin_m.min(0.25 * (z_top - z_bottom));
    // One grid for both snapshots, so that their solid volumes subtract voxel by voxel. Its top
    // clears every included grain by r_probe: initial grains are ≤ z_top, final ones < z_s + cut,
    // and z_s ≤ z_top + h.
    let spec = GridSpec::new(lat.lo, lat.len, slab_lo - r_p - 2.0 * h, z_top + opts.ejecta_cut_m + r_p + 4.0 * h, h);
    let voxels = spec.layer_len() as f64 * spec.n[2] as f64;
    if voxels > 2e9 {
        return Err(input_err("initial", format!("target spans {:e} m in z: {voxels:e} voxels of {h:e} m exceed the 2e9 limit (a stray grain?)", z_top - z_bottom)));
    }
    lap("setup", &mut timings);

    let ext_i = Exterior::compute(spec, &target_pos, r_p);
    lap("exterior initial", &mut timings);
    let (z_s, columns, empty_columns) = surface::exterior_surface_z(&ext_i, opts.surface_column_m);
    if !z_s.is_finite() {
        return Err(input_err("initial", "no solid found: the probe reaches the bottom in every column"));
    }
    let solid_i = ext_i.solid_per_layer();
    let slab_hi = z_s + opts.slab_top_m;
    let solid_vol_i = crater::slab_solid_volume(&ext_i, &solid_i, slab_lo, slab_hi);
    drop(ext_i);
    let surface = Surface {
        surface_z_m: z_s,
        surface_definition: format!(
            "mean over {}x{} lateral columns (~{:e} m wide, tiling the period) of the top of the highest solid voxel of the initial target; \
             solid = not probe-accessible exterior (probe radius {:e} m, voxel {:e} m, flood fill from above, dilation by the probe radius); physics.md §9",
            columns[0], columns[1], opts.surface_column_m, r_p, h
        ),
        surface_z_grain_top_m: surface::grain_top_surface_z(&lat, target_pos.iter().copied(), 2e-6),
        bottom_z_m: z_bottom,
        top_grain_z_m: z_top,
        empty_columns,
        impact_xy_m: axis,
    };
    lap("surface", &mut timings);
    let alpha_i = alpha::solid_volume_in_slab(&target_pos, &lat, r_p, slab_lo, slab_hi);

    let reference = Reference { lat, spec, axis, z_s, slab: [slab_lo, slab_hi], alpha_initial_m3: alpha_i, voxel_initial_m3: solid_vol_i };
    // The frame (see [`Frames`]): the final snapshot shifted back by the bed's drift, or as it is.
    let drift = bed_drift(initial, final_, &lat, &target, slab_lo);
    let shifted = drift.map(|(d, _)| shift(final_, d));
    let primary = match &shifted {
        Some(s) if opts.bed_frame => s,
        _ => final_,
    };
    let measured = measure(&reference, primary, opts, &mut timings);

    // Matching by id.
    let index_i: HashMap<u64, usize> = initial.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let final_ids: std::collections::HashSet<u64> = final_.id.iter().copied().collect();
    let grains = GrainCounts {
        initial: initial.len(),
        initial_projectile: initial.len() - target.len(),
        final_: final_.len(),
        missing_in_final: initial.id.iter().filter(|id| !final_ids.contains(id)).count(),
        new_in_final: final_.id.iter().filter(|id| !index_i.contains_key(id)).count(),
    };

    let ejecta = ejecta_block(initial, primary, opts, &lat, &measured.ejected, &index_i, z_s, measured.cut_z, axis);
    lap("ejecta", &mut timings);
    let structure = structure_block(initial, primary, opts, &lat, &target, &measured, &index_i, axis, z_s, z_bottom);
    lap("structure", &mut timings);
    let crater = measured.crater;

    let frames = drift.map(|(displacement_m, reference_grains)| {
        let other = opts.other_frame.then(|| {
            let (snap, frame) = match &shifted {
                Some(s) if !opts.bed_frame => (s, "bed"),
                _ => (final_, "lab"),
            };
            let m = measure(&reference, snap, opts, &mut timings);
            let e = ejecta_block(initial, snap, opts, &lat, &m.ejected, &index_i, z_s, m.cut_z, axis);
            FrameValues::new(frame, &m.crater, &e, &ejecta)
        });
        Frames {
            measured_in: if opts.bed_frame { "bed" } else { "lab" }.into(),
            bed_drift_m: displacement_m,
            drift_reference_grains: reference_grains,
            other,
        }
    });
    lap("other frame", &mut timings);
    let projectile = projectile::fate(initial, final_, &lat, ptype);

    Ok(Analysis { surface, grains, crater, ejecta, frames, structure, projectile, timings_s: timings })
}

/// What the final snapshot is measured against: the initial target's geometry.
struct Reference {
    lat: Lateral,
    spec: GridSpec,
    axis: [f64; 2],
    z_s: f64,
    /// The volume slab [z_bottom + margin, z_s + 5 µm] (m).
    slab: [f64; 2],
    alpha_initial_m3: f64,
    voxel_initial_m3: f64,
}

/// The crater of a final snapshot and its split into ejected and kept grains.
struct Measured {
    crater: Crater,
    cut_z: f64,
    /// Ejected grains (indices into the final snapshot), sorted by id.
    ejected: Vec<usize>,
    kept: Vec<usize>,
}

/// Crater observables and the ejecta cut of `final_` against the initial geometry (physics.md
/// §9 "Crater volume V", "Depth d", "Radius r", "Yield Y").
fn measure(reference: &Reference, final_: &Snapshot, opts: &AnalysisOptions, timings: &mut Vec<(&'static str, f64)>) -> Measured {
    let mut clock = Instant::now();
    let mut lap = |name: &'static str| {
        timings.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let Reference { lat, spec, axis, z_s, slab: [slab_lo, slab_hi], .. } = *reference;
    let (r_p, two_r) = (opts.probe_radius_m, 2.0 * opts.grain_radius_m);
    // Ejecta (physics.md §9 "Yield"): every final grain at least `cut` above z_s.
    let cut_z = z_s + opts.ejecta_cut_m;
    let is_ejected = |i: usize| final_.pos[i][2] >= cut_z;
    let mut ejected: Vec<usize> = (0..final_.len()).filter(|&i| is_ejected(i)).collect();
    ejected.sort_by_key(|&i| final_.id[i]);
    let kept: Vec<usize> = (0..final_.len()).filter(|&i| !is_ejected(i)).collect();
    let kept_pos: Vec<[f64; 3]> = kept.iter().map(|&i| final_.pos[i]).collect();
    let kept_ids: Vec<u64> = kept.iter().map(|&i| final_.id[i]).collect();

    let alpha_f = alpha::solid_volume_in_slab(&kept_pos, &lat, r_p, slab_lo, slab_hi);
    lap("alpha final");
    let ext_f = Exterior::compute(spec, &kept_pos, r_p);
    lap("exterior final");
    let solid_f = ext_f.solid_per_layer();
    let solid_vol_f = crater::slab_solid_volume(&ext_f, &solid_f, slab_lo, slab_hi);
    let z_r = z_s - opts.radius_depth_m.unwrap_or(two_r);
    let dx = crater::opening_width(&ext_f, axis, z_r, 0, two_r);
    let dy = crater::opening_width(&ext_f, axis, z_r, 1, two_r);
    let radius = 0.25 * (dx + dy);
    let search = radius.max(two_r);
    let deepest = crater::deepest_surface_grain(&ext_f, &lat, &kept_ids, &kept_pos, axis, search);
    let depth = deepest.map(|(_, z)| z_s - z).unwrap_or(0.0);
    let crater = Crater {
        volume_m3: reference.alpha_initial_m3 - alpha_f,
        depth_m: depth,
        radius_m: radius,
        aspect_ratio: (radius > 0.0).then(|| depth / radius),
        ellipsoid_volume_m3: 2.0 * std::f64::consts::PI / 3.0 * radius * radius * depth,
        diameter_x_m: dx,
        diameter_y_m: dy,
        radius_height_m: z_r,
        depth_search_radius_m: search,
        deepest_grain_id: deepest.map(|(id, _)| id),
        volume_voxel_m3: reference.voxel_initial_m3 - solid_vol_f,
        solid_volume_initial_m3: reference.alpha_initial_m3,
        solid_volume_final_m3: alpha_f,
        slab_z_m: [slab_lo, slab_hi],
        probe_radius_m: r_p,
        voxel_m: spec.h,
        method: "alpha shape (Delaunay tetrahedra with circumradius < probe radius are solid, as OVITO ConstructSurfaceMesh): \
                 V = V_solid(initial) - V_solid(final) in the slab, ejecta removed (physics.md §9 (a), native); volume_voxel_m3 is route (b)"
            .into(),
    };
    lap("crater");
    Measured { crater, cut_z, ejected, kept }
}

/// The frame of the measurement, and the main observables in the other one.
///
/// Why a bed frame: the target's bottom is free [P §2.1], so the bed takes up the projectile's
/// momentum (less the ejecta's) and drifts: its bottom moves down 1.5 µm by 20 µs after
/// N_p = 50 at 150 m/s, 0.04 µm after N_p = 10 at 25 m/s (measured). The slab of physics.md §9
/// is fixed in space, so a rigid shift Δz of the bed changes the fixed-slab V by A·Δz with A the
/// box cross-section (5000 µm²): +7,300 µm³ (+28 %) and +210 µm³ (+21 %) in those two impacts, a
/// bias that is no power law of the impact energy, and d by Δz; it also moves bed grains against
/// the fixed yield cut. The paper's whole-sample OVITO volume [P §3.2] is blind to a rigid shift.
/// So by default (`AnalysisOptions::bed_frame`) the final snapshot is shifted back by the drift
/// before anything is measured, a departure from physics.md §9's literal recipe (recorded in
/// README, physics choices). The drift is the per-axis median displacement (minimum image in x
/// and y) of the target grains that start below the volume slab: the bed's bottom, far from the
/// crater, which moves rigidly. Velocities (ejecta energies) stay those of the lab frame: the
/// bed's speed (≈ 0.1 m/s) is small against the ejecta's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frames {
    /// The frame of `crater`, `ejecta` and `structure`: "bed" (default) or "lab".
    pub measured_in: String,
    /// Displacement of the bed's bottom between the snapshots (m).
    pub bed_drift_m: [f64; 3],
    /// Target grains below the slab that define the drift.
    pub drift_reference_grains: usize,
    /// The main observables in the other frame (`None` with `AnalysisOptions::other_frame` off).
    pub other: Option<FrameValues>,
}

/// The main observables in one frame (the definitions of [`Crater`] and [`Ejecta`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameValues {
    /// "lab" or "bed".
    pub frame: String,
    /// Crater volume V (m³).
    pub volume_m3: f64,
    /// The voxel estimate of V (m³).
    pub volume_voxel_m3: f64,
    /// Crater depth d (m).
    pub depth_m: f64,
    /// Crater radius r (m).
    pub radius_m: f64,
    /// d / r.
    pub aspect_ratio: Option<f64>,
    /// Y.
    #[serde(rename = "yield")]
    pub yield_count: usize,
    /// Mean depth of origin of the ejected target grains (m).
    pub mean_origin_depth_m: Option<f64>,
    /// Kinetic energy of the ejecta over E_tot.
    pub energy_fraction: Option<f64>,
    /// U of the ejecta energy spectrum (J).
    pub spectrum_u_j: Option<f64>,
    /// The yield at the other ejection heights in this frame (as [`Ejecta::yield_by_cut`]): the
    /// cut's sensitivity [P §4.1] against the same surface as this frame's Y. Recorded whatever
    /// the grains, since a drift moves grains across every cut.
    pub yield_by_cut: Vec<ejecta::CutYield>,
    /// This frame's ejected grains where they are not those of the measured frame (absent when
    /// they are the same grains): the per-grain lists and tables of [`Ejecta`], for spectra,
    /// clusters and origins counted against the original surface fixed in space [P §4.1] (the
    /// orchestrator's `frame` module).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ejecta: Option<FrameEjecta>,
}

/// The ejected grains of one frame, as the same fields of [`Ejecta`] define them (lists in
/// ascending id order).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameEjecta {
    /// Ids of the ejected grains.
    pub ids: Vec<u64>,
    /// Their translational energies ½m|v|² (J).
    pub energies_j: Vec<f64>,
    /// Ejected projectile grains.
    pub from_projectile: usize,
    /// Ejected target grains.
    pub from_target: usize,
    /// Cluster size → number of clusters [P Table 1].
    pub cluster_sizes: BTreeMap<usize, usize>,
    /// Depth of origin of every ejected target grain (m) [P §4.2].
    pub origin_depths_m: Vec<f64>,
    /// Lateral distance of each origin from the impact axis (m) [P §3.1, Fig. 11].
    pub origin_radii_m: Vec<f64>,
}

impl FrameValues {
    /// The values of crater `c` and ejecta `e` in `frame`, with `e`'s grains listed where they
    /// differ from those of the measured frame's `measured` ejecta.
    fn new(frame: &str, c: &Crater, e: &Ejecta, measured: &Ejecta) -> Self {
        let ejecta = (e.ids != measured.ids).then(|| FrameEjecta {
            ids: e.ids.clone(),
            energies_j: e.energies_j.clone(),
            from_projectile: e.from_projectile,
            from_target: e.from_target,
            cluster_sizes: e.cluster_sizes.clone(),
            origin_depths_m: e.origin_depths_m.clone(),
            origin_radii_m: e.origin_radii_m.clone(),
        });
        FrameValues {
            frame: frame.into(),
            volume_m3: c.volume_m3,
            volume_voxel_m3: c.volume_voxel_m3,
            depth_m: c.depth_m,
            radius_m: c.radius_m,
            aspect_ratio: c.aspect_ratio,
            yield_count: e.yield_count,
            mean_origin_depth_m: e.mean_origin_depth_m,
            energy_fraction: e.energy_fraction,
            spectrum_u_j: e.spectrum_u_j,
            yield_by_cut: e.yield_by_cut.clone(),
            ejecta,
        }
    }
}

/// The bed's displacement (see [`Frames`]) and the number of grains that define it; `None` when
/// no target grain starts below `slab_lo` and reaches the final snapshot.
fn bed_drift(initial: &Snapshot, final_: &Snapshot, lat: &Lateral, target: &[usize], slab_lo: f64) -> Option<([f64; 3], usize)> {
    let index_f: HashMap<u64, usize> = final_.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let moves: Vec<[f64; 3]> = target
        .iter()
        .filter(|&&i| initial.pos[i][2] < slab_lo)
        .filter_map(|&i| index_f.get(&initial.id[i]).map(|&f| lat.separation(final_.pos[f], initial.pos[i])))
        .collect();
    if moves.is_empty() {
        return None;
    }
    let median = |k: usize| {
        let mut v: Vec<f64> = moves.iter().map(|d| d[k]).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
    };
    Some(([median(0), median(1), median(2)], moves.len()))
}

/// `s` with every position moved by −`d` (x and y stay unwrapped: every lateral measurement is
/// periodic).
fn shift(s: &Snapshot, d: [f64; 3]) -> Snapshot {
    let mut out = s.clone();
    for p in out.pos.iter_mut() {
        for k in 0..3 {
            p[k] -= d[k];
        }
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn ejecta_block(
    initial: &Snapshot,
    final_: &Snapshot,
    opts: &AnalysisOptions,
    lat: &Lateral,
    ejected: &[usize],
    index_i: &HashMap<u64, usize>,
    z_s: f64,
    cut_z: f64,
    axis: [f64; 2],
) -> Ejecta {
    let ptype = opts.projectile_type;
    // Translational energy per grain (physics.md §11 #14), with the mass of its radius: a grain
    // larger than the others (a monomer projectile, engine::large_grain) weighs (r/R)³ grains.
    let ke = |s: &Snapshot, i: usize| {
        let ratio = s.radius[i] / opts.grain_radius_m;
        let mass = if ratio == 1.0 { opts.grain_mass_kg } else { opts.grain_mass_kg * ratio * ratio * ratio };
        let v = s.vel[i];
        0.5 * mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    };
    let energies: Vec<f64> = ejected.iter().map(|&i| ke(final_, i)).collect();
    let from_projectile = ejected.iter().filter(|&&i| final_.kind[i] == ptype).count();
    let pos: Vec<[f64; 3]> = ejected.iter().map(|&i| final_.pos[i]).collect();
    let rad: Vec<f64> = ejected.iter().map(|&i| final_.radius[i]).collect();
    let labels = clusters::labels(*lat, &pos, &rad);
    let cluster_sizes = clusters::size_histogram(&labels);
    let fit = spectrum::fit_u(&energies);
    // Depth of origin z_s − z(t₀) of the ejected target grains [P §4.2].
    let origins: Vec<[f64; 3]> = ejected
        .iter()
        .filter(|&&i| final_.kind[i] != ptype)
        .filter_map(|&i| index_i.get(&final_.id[i]).map(|&j| initial.pos[j]))
        .collect();
    let origin_depths: Vec<f64> = origins.iter().map(|p| z_s - p[2]).collect();
    let origin_radii: Vec<f64> = origins.iter().map(|&p| lat.axis_dist2(p, axis).sqrt()).collect();
    let (mean_depth, depth_se) = ejecta::mean_stderr(&origin_depths);
    let total: f64 = energies.iter().sum();
    let projectile_ke: f64 = (0..initial.len()).filter(|&i| initial.kind[i] == ptype).map(|i| ke(initial, i)).sum();
    let (e_tot, source) = match opts.impact_energy_j {
        Some(e) => (Some(e), "option"),
        None if projectile_ke > 0.0 => (Some(projectile_ke), "initial projectile kinetic energy"),
        None => (None, "unknown"),
    };
    Ejecta {
        yield_count: ejected.len(),
        from_projectile,
        from_target: ejected.len() - from_projectile,
        clusters: cluster_sizes.values().sum(),
        cluster_sizes,
        ids: ejected.iter().map(|&i| final_.id[i]).collect(),
        energies_j: energies,
        spectrum_u_j: fit.map(|f| f.u_j),
        spectrum_u_stderr_j: fit.map(|f| f.stderr_j).filter(|s| s.is_finite()),
        mean_origin_depth_m: mean_depth,
        origin_depth_stderr_m: depth_se,
        origin_depths_m: origin_depths,
        origin_radii_m: origin_radii,
        energy_fraction: e_tot.map(|e| total / e),
        total_energy_j: total,
        impact_energy_j: e_tot,
        impact_energy_source: source.into(),
        cut_z_m: cut_z,
        yield_by_cut: ejecta::SENSITIVITY_CUTS_M
            .iter()
            .map(|&c| ejecta::CutYield { cut_m: c, yield_count: final_.pos.iter().filter(|p| p[2] >= z_s + c).count() })
            .collect(),
    }
}

#[allow(clippy::too_many_arguments)]
fn structure_block(
    initial: &Snapshot,
    final_: &Snapshot,
    opts: &AnalysisOptions,
    lat: &Lateral,
    target: &[usize],
    measured: &Measured,
    index_i: &HashMap<u64, usize>,
    axis: [f64; 2],
    z_s: f64,
    z_bottom: f64,
) -> Structure {
    let two_r = 2.0 * opts.grain_radius_m;
    let interior = [z_bottom + two_r, z_s - two_r];
    let pick = |s: &Snapshot, idx: &[usize]| -> (Vec<[f64; 3]>, Vec<f64>) { (idx.iter().map(|&i| s.pos[i]).collect(), idx.iter().map(|&i| s.radius[i]).collect()) };
    let (pos_i, rad_i) = pick(initial, target);
    let (pos_f, rad_f) = pick(final_, &measured.kept);
    let (coordination_initial, coordination_final) =
        rayon::join(|| structure::coordination(*lat, &pos_i, &rad_i, interior), || structure::coordination(*lat, &pos_f, &rad_f, interior));

    // Reference filling of the initial target between z_bottom + 2R and z_s − 2R (centres).
    let thickness = interior[1] - interior[0];
    let vol: f64 = pos_i.iter().zip(&rad_i).filter(|(p, _)| p[2] >= interior[0] && p[2] < interior[1]).map(|(_, r)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).sum();
    let reference = if thickness > 0.0 { vol / (lat.len[0] * lat.len[1] * thickness) } else { f64::NAN };

    let bin = opts.profile_bin_m;
    let bins = ((z_s - z_bottom) / bin).ceil().max(0.0) as usize;
    let half = 0.5 * opts.column_width_m;
    let col_i = structure::column_filling(lat, &pos_i, &rad_i, axis, z_s, half, bin, bins);
    let col_f = structure::column_filling(lat, &pos_f, &rad_f, axis, z_s, half, bin, bins);
    let w = opts.shell_width_m;
    // Shells out to the corner of the periodic cell (L/√2) or the bed's floor, whichever is
    // nearer: beyond half the box side a shell samples only its part inside the cell (the same
    // region before and after, so compaction ratios stay exact): the compaction of a paper-size
    // impact can be followed past 35 µm [P §3.1, Fig. 3b; physics.md §10 #12].
    let depth = z_s - z_bottom;
    let shells = (((std::f64::consts::FRAC_1_SQRT_2 * lat.len[0].min(lat.len[1])).min(depth) / w).floor().max(0.0)) as usize;
    let centre = [axis[0], axis[1], z_s];
    let (sampled_m3, shell_sampled): (Vec<f64>, Vec<f64>) = structure::shell_volumes(lat, w, shells, depth).into_iter().unzip();
    let shell_i = structure::shell_filling(lat, &pos_i, &rad_i, centre, w, &sampled_m3);
    let shell_f = structure::shell_filling(lat, &pos_f, &rad_f, centre, w, &sampled_m3);
    // A column bin samples the part of its slab above the floor, and of its square the part
    // inside the box (a column wider than the box).
    let area_fraction = (2.0 * half).min(lat.len[0]) * (2.0 * half).min(lat.len[1]) / (4.0 * half * half);
    let column_sampled = |k: usize| ((depth - k as f64 * bin) / bin).clamp(0.0, 1.0) * area_fraction;
    let bins_of = |fi: &[f64], ff: &[f64], sampled: &dyn Fn(usize) -> f64, width: f64| -> Vec<structure::ProfileBin> {
        fi.iter()
            .zip(ff)
            .enumerate()
            .map(|(k, (&a, &b))| structure::ProfileBin {
                lo_m: k as f64 * width,
                hi_m: (k + 1) as f64 * width,
                filling_initial: a,
                filling_final: b,
                relative_initial: a / reference,
                relative_final: b / reference,
                sampled_fraction: sampled(k),
            })
            .collect()
    };

    // Displacement field of the target grains in the slice |y − y₀| ≤ thickness/2 [P Fig. 4].
    let half_slice = 0.5 * opts.slice_thickness_m;
    let mut slice: Vec<structure::Displacement> = final_
        .id
        .iter()
        .enumerate()
        .filter(|&(i, _)| final_.kind[i] != opts.projectile_type)
        .filter_map(|(i, id)| index_i.get(id).map(|&j| (i, j)))
        .filter(|&(_, j)| lat.min_image(initial.pos[j], [0.0, axis[1], 0.0])[1].abs() <= half_slice)
        .map(|(i, j)| {
            let d = lat.separation(final_.pos[i], initial.pos[j]);
            structure::Displacement { id: final_.id[i], initial_m: initial.pos[j], displacement_m: d }
        })
        .collect();
    slice.sort_by_key(|d| d.id);

    Structure {
        coordination_initial,
        coordination_final,
        reference_filling: reference,
        column_profile: bins_of(&col_i, &col_f, &column_sampled, bin),
        column_width_m: opts.column_width_m,
        shell_profile: bins_of(&shell_i, &shell_f, &|k| shell_sampled[k], w),
        displacement_slice_grains: slice.len(),
        displacement_pattern: structure::displacement_pattern(
            &slice,
            [axis[0], axis[1], z_s],
            lat,
            opts.grain_radius_m,
            measured.crater.depth_m,
            measured.crater.radius_m,
            measured.cut_z,
        ),
        displacement_slice: slice,
        slice_thickness_m: opts.slice_thickness_m,
    }
}
