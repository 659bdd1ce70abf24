//! Head-on collision of two free grains: coefficient of restitution, sticking, contact time
//! (physics.md §7; `impact collide` in interfaces.md).

use serde::{Deserialize, Serialize};

use crate::contact::{ContactOptions, Vec3};
use crate::domain::Domain;
use crate::error::ParamError;
use crate::grains::{Grains, kind};
use crate::material::Material;
use crate::pipeline::{Simulation, StepSettings};

/// A head-on collision experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Relative approach speed (m/s).
    pub speed_m_s: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Where in a time step the contact begins, in [0, 1): the initial gap is
    /// (k + phase) v Δt. At 50 ps the result depends on it slightly (reference band file).
    pub contact_phase: f64,
    /// Grain material.
    pub material: Material,
    /// Contact-law options.
    pub options: ContactOptions,
}

/// Outcome of a collision, with the keys of interfaces.md.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollisionOutcome {
    /// Incoming relative speed (m/s).
    pub v_in_m_s: f64,
    /// Outgoing relative normal speed (m/s); 0 when stuck.
    pub v_out_m_s: f64,
    /// Coefficient of restitution v_out/v_in; 0 when stuck.
    pub cor: f64,
    /// True when the grains stay bound.
    pub stuck: bool,
    /// Duration of the contact (s); for a stuck pair, the observation time.
    pub contact_time_s: f64,
}

impl Collision {
    /// The paper's silica, Eq. 2 adhesion, 50 ps, a mid-step contact phase.
    pub fn new(speed_m_s: f64) -> Self {
        Self { speed_m_s, dt_s: 5e-11, contact_phase: 0.5, material: Material::silica(), options: ContactOptions::default() }
    }

    /// Runs the collision until the grains separate, or until a bound pair has had time to ring
    /// down (then it is stuck: with no force beyond contact, a pair that does not escape on its
    /// first rebound never does).
    pub fn run(&self) -> Result<CollisionOutcome, ParamError> {
        crate::material::positive("v", self.speed_m_s)?;
        crate::material::positive("dt", self.dt_s)?;
        if !(0.0..1.0).contains(&self.contact_phase) {
            return Err(ParamError::new("contact_phase", format!("must be in [0, 1), got {}", self.contact_phase)));
        }
        let r = self.material.grain_radius_m;
        let v = self.speed_m_s;
        let gap = (2.0 + self.contact_phase) * v * self.dt_s;
        let centre = Vec3::new(5e-6, 5e-6, 5e-6);
        let mut grains = Grains::default();
        grains.push(1, kind::TARGET, centre, Vec3::new(0.0, 0.0, 0.5 * v), Vec3::zeros());
        grains.push(2, kind::TARGET, centre + Vec3::new(0.0, 0.0, 2.0 * r + gap), Vec3::new(0.0, 0.0, -0.5 * v), Vec3::zeros());
        let settings = StepSettings { dt_s: self.dt_s, ..StepSettings::default() };
        let mut sim = Simulation::new(self.material, self.options, Domain::square(10e-6)?, grains, settings)?;

        // Observation window: ample for approach + contact + ring-down (contact ≈ 2–5 ns,
        // ring-down ≈ 15 ns, physics.md §4).
        let max_time_s = 4.0 * gap / v + 300e-9;
        let mut contact_start: Option<u64> = None;
        while sim.time_s() < max_time_s {
            sim.step();
            let sep = sim.grains.pos[1] - sim.grains.pos[0];
            let overlap = 2.0 * r - sep.norm();
            match contact_start {
                None if overlap > 0.0 => contact_start = Some(sim.step),
                Some(start) if overlap <= 0.0 => {
                    // One more step: the last contact force (and any crossing correction) acts
                    // half in this step and half in the next; after that the flight is free.
                    sim.step();
                    let sep = sim.grains.pos[1] - sim.grains.pos[0];
                    let n = sep.normalize();
                    let v_out = (sim.grains.vel[1] - sim.grains.vel[0]).dot(&n);
                    if v_out > 0.0 {
                        return Ok(CollisionOutcome {
                            v_in_m_s: v,
                            v_out_m_s: v_out,
                            cor: v_out / v,
                            stuck: false,
                            contact_time_s: (sim.step - 1 - start) as f64 * self.dt_s,
                        });
                    }
                }
                _ => {}
            }
        }
        let start = contact_start.unwrap_or(sim.step);
        Ok(CollisionOutcome {
            v_in_m_s: v,
            v_out_m_s: 0.0,
            cor: 0.0,
            stuck: true,
            contact_time_s: (sim.step - start) as f64 * self.dt_s,
        })
    }

    /// Sticking velocity (m/s): the largest approach speed below which the pair stays bound,
    /// by bisection to a relative width `tolerance` between `lo` (stuck) and `hi` (bounces).
    pub fn sticking_velocity(&self, lo: f64, hi: f64, tolerance: f64) -> Result<f64, ParamError> {
        let (mut lo, mut hi) = (lo, hi);
        let at = |v: f64| Collision { speed_m_s: v, ..*self }.run().map(|o| o.stuck);
        if !at(lo)? || at(hi)? {
            return Err(ParamError::new("sticking_velocity", format!("[{lo}, {hi}] does not bracket sticking")));
        }
        while (hi - lo) > tolerance * lo {
            let mid = 0.5 * (lo + hi);
            if at(mid)? { lo = mid } else { hi = mid }
        }
        Ok(0.5 * (lo + hi))
    }
}
