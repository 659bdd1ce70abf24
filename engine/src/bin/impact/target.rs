//! `impact target`: builds and relaxes a target (interfaces.md).

use std::path::PathBuf;

use engine::io::dump::write_dump;
use engine::scenes::snapshot::to_snapshot;
use engine::scenes::target::{Construction, TargetSpec, build_target};
use engine::{AdhesionPreset, Material};

use crate::progress::Progress;

/// Options of `impact target`.
#[derive(clap::Args)]
pub struct TargetArgs {
    /// Lateral side of the periodic box (m). The paper: 70.7e-6.
    #[arg(long, allow_hyphen_values = true)]
    side: f64,
    /// Height of the bed (m); default: the side (a cube, as in the paper).
    #[arg(long, allow_hyphen_values = true)]
    height: Option<f64>,
    /// Filling factor.
    #[arg(long, default_value_t = 0.36, allow_hyphen_values = true)]
    filling: f64,
    /// RNG seed.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    seed: u64,
    /// Probability of a double-contact insertion (tunes the mean coordination; 0.295 → 2.75).
    #[arg(long, default_value_t = 0.295, allow_hyphen_values = true)]
    p_double: f64,
    /// Placement: `insertion` (algorithm S, random sticky insertion; `--p-double` tunes ⟨C⟩) or
    /// `aggregation` (algorithm T: homogeneous placement, de-overlap, adhesive aggregation;
    /// `--aggregation-speed` and `--aggregation-time` tune ⟨C⟩), physics.md §8.
    #[arg(long, default_value = "insertion")]
    construction: String,
    /// Algorithm T: rms speed v₀ of the random velocities of the aggregation (m/s).
    #[arg(long, default_value_t = 0.2, allow_hyphen_values = true)]
    aggregation_speed: f64,
    /// Algorithm T: duration of the undamped aggregation (s).
    #[arg(long, default_value_t = 2e-6, allow_hyphen_values = true)]
    aggregation_time: f64,
    /// Algorithm T: extra grains placed, as a fraction of N, to make up for the unattached ones
    /// removed at the end (tunes the final filling factor).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    aggregation_surplus: f64,
    /// Relaxation steps under drag.
    #[arg(long, default_value_t = 3000, allow_hyphen_values = true)]
    relax_steps: u64,
    /// Adhesion preset (eq2 or dmt-reduced).
    #[arg(long, default_value = "eq2")]
    adhesion: String,
    /// Output dump file (LAMMPS text dump). Statistics go next to it as <out>.json.
    #[arg(long)]
    out: PathBuf,
    /// Print the statistics as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(args: TargetArgs) -> anyhow::Result<()> {
    let material = Material::silica().with_adhesion(AdhesionPreset::parse(&args.adhesion)?);
    let mut spec = TargetSpec::cube(args.side, args.seed);
    spec.height_m = args.height.unwrap_or(args.side);
    spec.filling = args.filling;
    spec.p_double = args.p_double;
    spec.relax_steps = args.relax_steps;
    spec.construction = match args.construction.as_str() {
        "insertion" => Construction::Insertion,
        "aggregation" => {
            if !(args.aggregation_time.is_finite() && args.aggregation_time >= 0.0) {
                return Err(engine::ParamError::new("aggregation-time", format!("{} s is not a duration", args.aggregation_time)).into());
            }
            let steps = (args.aggregation_time / spec.dt_s).round();
            if steps > crate::MAX_STEPS as f64 {
                return Err(engine::ParamError::new("aggregation-time", format!("{} s exceeds {} steps", args.aggregation_time, crate::MAX_STEPS)).into());
            }
            Construction::Aggregation { speed_m_s: args.aggregation_speed, steps: steps as u64, surplus: args.aggregation_surplus }
        }
        other => return Err(engine::ParamError::new("construction", format!("`{other}` is neither `insertion` nor `aggregation`")).into()),
    };
    spec.validate(&material)?;
    let aggregation_steps = match spec.construction {
        Construction::Aggregation { steps, .. } => steps,
        Construction::Insertion => 0,
    };
    if spec.relax_steps.saturating_add(spec.settle_steps).saturating_add(aggregation_steps) > crate::MAX_STEPS {
        return Err(engine::ParamError::new("relax-steps", format!("{} exceeds {} steps", spec.relax_steps, crate::MAX_STEPS)).into());
    }
    crate::check_output_parent(&args.out)?;
    crate::check_output_parent(&crate::sidecar(&args.out))?;
    let mut progress = Progress::new("target", 1000, 0);
    let target = build_target(&material, &spec, &mut |phase, f| progress.phase(phase, f))?;
    progress.finish();
    let snapshot = to_snapshot(&target.grains, &target.domain, material.grain_radius_m, 0);
    write_dump(&args.out, &snapshot)?;
    let stats = serde_json::to_string_pretty(&target.stats)?;
    engine::io::checkpoint::atomic_write(&crate::sidecar(&args.out), stats.as_bytes())?;
    if args.json {
        println!("{}", serde_json::to_string(&target.stats)?);
    } else {
        let s = &target.stats;
        println!(
            "{} grains, φ = {:.4} (interior {:.4}), ⟨C⟩ = {:.3}, isolated {:.2} %, max speed {:.2e} m/s → {}",
            s.grains,
            s.filling_factor,
            s.interior_filling_factor,
            s.mean_coordination,
            100.0 * s.isolated_fraction,
            s.max_speed_m_s,
            args.out.display()
        );
    }
    Ok(())
}
