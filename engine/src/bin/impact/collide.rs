//! `impact collide`: head-on collision of two free grains (interfaces.md).

use engine::scenes::collide::Collision;
use engine::{AdhesionPreset, Material};

/// Options of `impact collide`.
#[derive(clap::Args)]
pub struct CollideArgs {
    /// Relative approach speed (m/s).
    #[arg(long)]
    v: f64,
    /// Adhesion force preset: eq2 (8πγR_red, [P Eq. 2]) or dmt-reduced (4πγR_red).
    #[arg(long, default_value = "eq2")]
    adhesion: String,
    /// Time step (s).
    #[arg(long, default_value_t = 5e-11)]
    dt: f64,
    /// Dissipation constant A of [P Eq. 1] (s).
    #[arg(long, default_value_t = 0.5e-9)]
    damping_a: f64,
    /// Where in a time step the contact begins, in [0, 1).
    #[arg(long, default_value_t = 0.5)]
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
    material.dissipation_a_s = args.damping_a;
    material.validate()?;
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
