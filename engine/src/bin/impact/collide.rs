//! `impact collide`: head-on collision of two free grains (interfaces.md).

use engine::scenes::collide::Collision;
use engine::{AdhesionPreset, Material, ParamError};

fn positive(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ParamError::new(name, format!("must be a positive finite number, got {v}"))) }
}

/// Options of `impact collide`.
#[derive(clap::Args)]
pub struct CollideArgs {
    /// Relative approach speed (m/s).
    #[arg(long, allow_hyphen_values = true)]
    v: f64,
    /// Adhesion force preset: eq2 (8πγR_red, [P Eq. 2]) or dmt-reduced (4πγR_red).
    #[arg(long, default_value = "eq2")]
    adhesion: String,
    /// Time step (s).
    #[arg(long, default_value_t = 5e-11, allow_hyphen_values = true)]
    dt: f64,
    /// Dissipation constant A of [P Eq. 1] (s).
    #[arg(long, default_value_t = 0.5e-9, allow_hyphen_values = true)]
    damping_a: f64,
    /// Where in a time step the contact begins, in [0, 1).
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    contact_phase: f64,
    /// Clamp the repulsive normal force at zero (physics.md §2).
    #[arg(long)]
    clamp: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(args: CollideArgs) -> anyhow::Result<()> {
    let mut material = Material::silica().with_adhesion(AdhesionPreset::parse(&args.adhesion)?);
    positive("v", args.v)?;
    positive("dt", args.dt)?;
    if !(args.damping_a.is_finite() && args.damping_a >= 0.0) {
        return Err(ParamError::new("damping-a", format!("must be a non-negative finite number (s), got {}", args.damping_a)).into());
    }
    material.dissipation_a_s = args.damping_a;
    material.validate()?;
    crate::check_speed(&material, args.v)?;
    crate::check_time_step(&material, args.v, args.dt)?;
    // The observation window is ~300 ns (approach, contact, ring-down: `Collision::run`).
    let steps = 300e-9 / args.dt;
    if steps > crate::MAX_STEPS as f64 {
        return Err(ParamError::new("dt", format!("{:e} s would need {steps:.1e} steps to observe the collision (at most {:e})", args.dt, crate::MAX_STEPS as f64)).into());
    }
    let mut c = Collision::new(args.v);
    c.material = material;
    c.dt_s = args.dt;
    c.contact_phase = args.contact_phase;
    c.options.clamp_repulsion = args.clamp;
    let out = c.run()?;
    if args.json {
        println!("{}", serde_json::to_string(&out)?);
    } else if out.stuck {
        println!("v_in = {} m/s: stuck (observed {:.3e} s in contact)", out.v_in_m_s, out.contact_time_s);
    } else {
        println!(
            "v_in = {} m/s: v_out = {:.6} m/s, COR = {:.6}, contact time {:.3e} s",
            out.v_in_m_s, out.v_out_m_s, out.cor, out.contact_time_s
        );
    }
    Ok(())
}
