//! One impact run: a projectile launched at a target, integrated for the paper's 20 µs
//! ([P §2.1]: 400 000 steps of 50 ps) or a given duration, with checkpoints that make an
//! interrupted run resumable bit for bit.
//!
//! The run is a loop of [`Simulation::step`] with, between steps: first-contact detection (t₀),
//! optional trajectory frames, periodic checkpoints, a signal check (SIGTERM/SIGUSR1 write a
//! checkpoint and stop), a non-finite/overlap guard every few hundred steps, and progress
//! reports. File output and progress are the caller's (through [`RunHooks`]), so the loop is
//! testable without a file system.

use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use crate::contact::Vec3;
use crate::error::EngineError;
use crate::pipeline::Simulation;

/// How long to run and what to do between steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunPlan {
    /// Total number of steps from launch.
    pub total_steps: u64,
    /// Write a trajectory frame every this many steps (0 = none).
    pub dump_every: u64,
    /// Write a checkpoint every this many steps (0 = only on signals).
    pub checkpoint_every: u64,
    /// Check for non-finite state and excessive overlap every this many steps.
    pub guard_every: u64,
    /// Largest overlap accepted by the guard, as a fraction of R. physics.md §4: the peak overlap
    /// of a 200 m/s head-on collision is 0.145 R; beyond ~0.3 R Hertz theory (and the time step)
    /// no longer hold.
    pub max_overlap_fraction: f64,
}

impl Default for RunPlan {
    fn default() -> Self {
        Self { total_steps: 400_000, dump_every: 0, checkpoint_every: 20_000, guard_every: 200, max_overlap_fraction: 0.3 }
    }
}

/// Callbacks of the run loop.
pub trait RunHooks {
    /// A trajectory frame at the current step.
    fn frame(&mut self, sim: &Simulation) -> Result<(), EngineError>;
    /// A checkpoint of the current state, with the step of first contact so far.
    fn checkpoint(&mut self, sim: &Simulation, first_contact_step: Option<u64>) -> Result<(), EngineError>;
    /// Progress: steps done of the total.
    fn progress(&mut self, sim: &Simulation, total_steps: u64);
    /// Early termination (see [`crate::scenes::settle`]): called after every step; returns true
    /// when the run has settled and may stop here. The default never stops.
    fn settled(&mut self, _sim: &Simulation) -> Result<bool, EngineError> {
        Ok(false)
    }
}

/// How a run loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// All steps done.
    Completed,
    /// A signal asked the run to stop; a checkpoint of the current step was written.
    Interrupted,
    /// [`RunHooks::settled`] ended the run before its last step.
    Settled,
}

/// Set by SIGTERM or SIGUSR1 (the binary registers it with `signal_hook::flag`); read between
/// steps.
pub fn stop_flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Step of the first contact between a projectile and a target grain, if any pair of the list
/// is in contact now.
pub fn projectile_touches_target(sim: &Simulation) -> bool {
    let kinds = &sim.grains.kind;
    let large = sim.large_grain.as_ref().is_some_and(|l| l.pairs.iter().any(|p| kinds[p.j as usize] != kinds[l.index] && p.history.contact_radius_m > 0.0));
    large
        || sim.pairs.pairs.iter().zip(&sim.pairs.load_j).any(|(p, l)| {
            kinds[p.i as usize] != kinds[p.j as usize] && l.force_n != Vec3::zeros()
        })
}

/// Runs `sim` to `plan.total_steps`. `first_contact_step` is updated when the projectile first
/// touches the target (it may already be set when resuming).
pub fn run_loop(
    sim: &mut Simulation,
    plan: &RunPlan,
    first_contact_step: &mut Option<u64>,
    hooks: &mut dyn RunHooks,
) -> Result<RunEnd, EngineError> {
    while sim.step < plan.total_steps {
        sim.step();
        if first_contact_step.is_none() && projectile_touches_target(sim) {
            *first_contact_step = Some(sim.step);
        }
        if plan.guard_every > 0 && sim.step % plan.guard_every == 0 {
            guard(sim, plan.max_overlap_fraction)?;
        }
        if plan.dump_every > 0 && sim.step % plan.dump_every == 0 {
            hooks.frame(sim)?;
        }
        if hooks.settled(sim)? {
            guard(sim, plan.max_overlap_fraction)?;
            return Ok(RunEnd::Settled);
        }
        if stop_flag().load(Ordering::Relaxed) {
            hooks.checkpoint(sim, *first_contact_step)?;
            return Ok(RunEnd::Interrupted);
        }
        if plan.checkpoint_every > 0 && sim.step % plan.checkpoint_every == 0 && sim.step < plan.total_steps {
            hooks.checkpoint(sim, *first_contact_step)?;
        }
        hooks.progress(sim, plan.total_steps);
    }
    guard(sim, plan.max_overlap_fraction)?;
    Ok(RunEnd::Completed)
}

/// Stops the run with a typed error naming grain, step and cause on non-finite state or an
/// overlap beyond `max_overlap_fraction` of R (style.md: NaN quarantine; physics.md §4).
pub fn guard(sim: &Simulation, max_overlap_fraction: f64) -> Result<(), EngineError> {
    let g = &sim.grains;
    for k in 0..g.len() {
        let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
        if !(finite(&g.pos[k]) && finite(&g.vel[k]) && finite(&g.omega[k]) && finite(&g.force[k]) && finite(&g.torque[k])) {
            return Err(EngineError::Unstable { step: sim.step, grain: g.id[k], cause: "non-finite position, velocity or force".into() });
        }
    }
    let r = sim.material.grain_radius_m;
    let min_distance = 2.0 * r - max_overlap_fraction * r;
    for p in &sim.pairs.pairs {
        let d = crate::neighbor::PairList::separation(&g.pos, p, &sim.domain).norm();
        if d < min_distance {
            return Err(EngineError::Unstable {
                step: sim.step,
                grain: g.id[p.i as usize],
                cause: format!(
                    "overlap {:.3e} m with grain {} exceeds {max_overlap_fraction} R: the time step is too large for this impact speed",
                    2.0 * r - d,
                    g.id[p.j as usize]
                ),
            });
        }
    }
    if let Some(large) = &sim.large_grain {
        let min_distance = large.law.contact_distance_m() - max_overlap_fraction * r;
        for p in &large.pairs {
            let d = sim.domain.separation(&g.pos[large.index], &g.pos[p.j as usize]).norm();
            if d < min_distance {
                return Err(EngineError::Unstable {
                    step: sim.step,
                    grain: g.id[large.index],
                    cause: format!(
                        "overlap {:.3e} m of the large grain with grain {} exceeds {max_overlap_fraction} R: the time step is too large for this impact speed",
                        large.law.contact_distance_m() - d,
                        g.id[p.j as usize]
                    ),
                });
            }
        }
    }
    Ok(())
}
