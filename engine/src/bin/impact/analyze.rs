//! `impact analyze`: the analysis of `impact run` on any pair of snapshots (interfaces.md).
//!
//! Prints the `crater` and `ejecta` objects of result.json (plus `surface` and `grains`), as JSON
//! with `--json` or as a readable summary otherwise. Bad input (unreadable or malformed dump,
//! non-physical option) is a user error: one line on stderr, exit status 2.

use std::path::PathBuf;

use anyhow::Context;
use engine::analysis::{self, AnalysisOptions};
use engine::io::dump::read_dump;

use crate::UsageError;

/// Options of `impact analyze` (interfaces.md). Lengths in m, energies in J.
#[derive(clap::Args)]
pub struct AnalyzeArgs {
    /// Snapshot at t₀ (LAMMPS text dump): the target, with or without the projectile.
    #[arg(long)]
    initial: PathBuf,
    /// Snapshot at t_end (LAMMPS text dump).
    #[arg(long = "final")]
    final_: PathBuf,
    /// `type` value of projectile grains.
    #[arg(long, default_value_t = 2)]
    np_type: u8,
    /// Print JSON instead of a summary.
    #[arg(long)]
    json: bool,
    /// x of the impact axis (m); default: box centre.
    #[arg(long, allow_hyphen_values = true)]
    impact_x: Option<f64>,
    /// y of the impact axis (m); default: box centre.
    #[arg(long, allow_hyphen_values = true)]
    impact_y: Option<f64>,
    /// Total impact energy E_tot (J) for the ejecta energy fraction; default: kinetic energy of
    /// the initial projectile grains.
    #[arg(long, allow_hyphen_values = true)]
    impact_energy: Option<f64>,
    /// Probe-sphere radius of the surface construction (m).
    #[arg(long, default_value_t = 3e-6, allow_hyphen_values = true)]
    probe_radius: f64,
    /// Voxel edge of the exterior grid (m).
    #[arg(long, default_value_t = 0.25e-6, allow_hyphen_values = true)]
    voxel: f64,
    /// Ejection height above the original surface (m).
    #[arg(long, default_value_t = 3.5e-6, allow_hyphen_values = true)]
    ejecta_cut: f64,
    /// Depth below the original surface z_s at which the crater's opening diameters are
    /// measured (m); default 2R, below the surface roughness.
    #[arg(long, allow_hyphen_values = true)]
    radius_depth: Option<f64>,
    /// Grain radius R (m).
    #[arg(long, default_value_t = 0.76e-6, allow_hyphen_values = true)]
    grain_radius: f64,
    /// Grain mass (kg); default (4/3)πR³·2000 kg/m³ for the given radius.
    #[arg(long, allow_hyphen_values = true)]
    grain_mass: Option<f64>,
    /// Also write the plot files (density profiles, displacement slice, coordination, energy
    /// spectrum; CSV) into this directory.
    #[arg(long)]
    structure_dir: Option<PathBuf>,
    /// Measure in the fixed (lab) frame, as physics.md §9 literally says, instead of the frame of
    /// the drifting bed (the default; the other frame's values are printed too).
    #[arg(long)]
    lab_frame: bool,
}

/// A positive, finite value, or a usage error naming the option and the value.
fn positive(name: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(UsageError(format!("{name}: {v} is not a positive finite number")).into()) }
}

fn finite(name: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() { Ok(v) } else { Err(UsageError(format!("{name}: {v} is not a finite number")).into()) }
}

/// Runs the subcommand.
pub fn run(args: AnalyzeArgs) -> anyhow::Result<()> {
    let mut opts = AnalysisOptions {
        probe_radius_m: positive("--probe-radius", args.probe_radius)?,
        voxel_m: positive("--voxel", args.voxel)?,
        bed_frame: !args.lab_frame,
        ..AnalysisOptions::default()
    };
    if !(opts.probe_radius_m >= 2.0 * opts.voxel_m && opts.probe_radius_m <= 250.0 * opts.voxel_m) {
        return Err(UsageError(format!("--voxel: {} must lie between probe radius/250 and probe radius/2", opts.voxel_m)).into());
    }
    opts.ejecta_cut_m = positive("--ejecta-cut", args.ejecta_cut)?;
    opts.grain_radius_m = positive("--grain-radius", args.grain_radius)?;
    let density = engine::Material::silica().density_kg_m3;
    opts.grain_mass_kg = match args.grain_mass {
        Some(m) => positive("--grain-mass", m)?,
        None => 4.0 / 3.0 * std::f64::consts::PI * opts.grain_radius_m.powi(3) * density,
    };
    opts.radius_depth_m = args
        .radius_depth
        .map(|h| if h.is_finite() && h >= 0.0 { Ok(h) } else { Err(UsageError(format!("--radius-depth: {h} is not a non-negative length"))) })
        .transpose()?;
    opts.impact_energy_j = args.impact_energy.map(|e| positive("--impact-energy", e)).transpose()?;
    opts.projectile_type = args.np_type;
    if args.np_type == 0 {
        return Err(UsageError("--np-type: 0 is not a LAMMPS atom type (1..=255)".into()).into());
    }
    if let Some(dir) = &args.structure_dir {
        if dir.exists() && !dir.is_dir() {
            return Err(UsageError(format!("--structure-dir {}: exists and is not a directory", dir.display())).into());
        }
    }
    let initial = read_dump(&args.initial)?;
    let final_ = read_dump(&args.final_)?;
    let centre = |k: usize| initial.box_lo[k] + 0.5 * (initial.box_hi[k] - initial.box_lo[k]);
    opts.impact_xy_m = match (args.impact_x, args.impact_y) {
        (None, None) => None,
        (x, y) => Some([finite("--impact-x", x.unwrap_or(centre(0)))?, finite("--impact-y", y.unwrap_or(centre(1)))?]),
    };
    if let Some(xy) = opts.impact_xy_m {
        for (k, name) in [(0, "--impact-x"), (1, "--impact-y")] {
            let (lo, hi) = (initial.box_lo[k], initial.box_hi[k]);
            if !(xy[k] >= lo && xy[k] <= hi) {
                return Err(UsageError(format!("{name}: {} m is outside the initial box [{lo:e}, {hi:e}] m", xy[k])).into());
            }
        }
    }
    // The alpha shape replicates the bed over a margin of twice the probe radius on every side:
    // a probe wider than the box multiplies the points beyond any use (and memory).
    let edge = (initial.box_hi[0] - initial.box_lo[0]).min(initial.box_hi[1] - initial.box_lo[1]);
    if opts.probe_radius_m > edge {
        return Err(UsageError(format!("--probe-radius: {} m exceeds the lateral box edge {edge:e} m", opts.probe_radius_m)).into());
    }
    let a = analysis::analyze(&initial, &final_, &opts)?;
    if let Some(dir) = &args.structure_dir {
        analysis::write_structure_files(dir, &a)?;
    }
    if args.json {
        let out = serde_json::json!({
            "surface": a.surface,
            "grains": a.grains,
            "crater": a.crater,
            "ejecta": a.ejecta,
            "frames": a.frames,
        });
        println!("{}", serde_json::to_string_pretty(&out).context("serialising the analysis")?);
    } else {
        print_summary(&a);
    }
    Ok(())
}

/// `v` scaled and formatted (scientific when `sci`), or "n/a".
fn opt(v: Option<f64>, scale: f64, unit: &str, sci: bool) -> String {
    match v {
        Some(x) if sci => format!("{:.3e} {unit}", x * scale),
        Some(x) => format!("{:.4} {unit}", x * scale),
        None => "n/a".into(),
    }
}

fn print_summary(a: &analysis::Analysis) {
    let (c, e, s) = (&a.crater, &a.ejecta, &a.surface);
    println!("surface  z_s = {:.4} µm ({})", s.surface_z_m * 1e6, s.surface_definition);
    println!(
        "grains   initial {} (projectile {}), final {}, missing in final {}, new in final {}",
        a.grains.initial, a.grains.initial_projectile, a.grains.final_, a.grains.missing_in_final, a.grains.new_in_final
    );
    println!("crater   volume {:.2} µm³ (ellipsoid (2π/3)r²d: {:.2} µm³)", c.volume_m3 * 1e18, c.ellipsoid_volume_m3 * 1e18);
    println!(
        "         depth {:.3} µm, radius {:.3} µm (D_x {:.3}, D_y {:.3} µm at {:.3} µm below z_s), aspect d/r {}",
        c.depth_m * 1e6,
        c.radius_m * 1e6,
        c.diameter_x_m * 1e6,
        c.diameter_y_m * 1e6,
        (s.surface_z_m - c.radius_height_m) * 1e6,
        opt(c.aspect_ratio, 1.0, "", false)
    );
    let sizes: Vec<String> = e.cluster_sizes.iter().map(|(n, k)| format!("{n}:{k}")).collect();
    println!("ejecta   yield {} (projectile {}, target {}), clusters size:count {}", e.yield_count, e.from_projectile, e.from_target, sizes.join(" "));
    println!(
        "         U = {} ± {}, mean origin depth {} ± {}, energy fraction {}",
        opt(e.spectrum_u_j, 1.0, "J", true),
        opt(e.spectrum_u_stderr_j, 1.0, "J", true),
        opt(e.mean_origin_depth_m, 1e6, "µm", false),
        opt(e.origin_depth_stderr_m, 1e6, "µm", false),
        opt(e.energy_fraction, 1.0, "", true)
    );
    if let Some((f, b)) = a.frames.as_ref().and_then(|f| f.other.as_ref().map(|b| (f, b))) {
        let d = f.bed_drift_m;
        println!(
            "frames   measured in the {} frame; bed drift ({:.3}, {:.3}, {:.3}) µm; {} frame: volume {:.2} µm³, depth {:.3} µm, radius {:.3} µm, aspect d/r {}, yield {}, mean origin depth {}",
            f.measured_in,
            d[0] * 1e6,
            d[1] * 1e6,
            d[2] * 1e6,
            b.frame,
            b.volume_m3 * 1e18,
            b.depth_m * 1e6,
            b.radius_m * 1e6,
            opt(b.aspect_ratio, 1.0, "", false),
            b.yield_count,
            opt(b.mean_origin_depth_m, 1e6, "µm", false)
        );
    }
}
