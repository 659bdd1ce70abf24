//! Quiescent grains (issue 7): grains at rest leave the force and integration loops and wake the
//! moment something pushes them, after rapier's sleeping bodies (style.md: sleeping as
//! first-class state).
//!
//! Every grain is in one of three states:
//! - [`AWAKE`]: integrated as usual.
//! - [`HALO`]: at rest and not integrated, but every pair it belongs to is evaluated, so its net
//!   force and torque are exact. The halo is the set of resting grains listed as a pair with an
//!   awake grain.
//! - [`ASLEEP`]: at rest and not integrated; its pairs with other resting grains are not
//!   evaluated (their springs cannot change: neither grain moves).
//!
//! A halo grain wakes in the same step in which its net force or torque exceeds the wake
//! threshold, and receives that step's second half kick: its trajectory is then the one it
//! would have had if it had never slept, except that it started from rest. Its resting
//! neighbours join the halo at once. A disturbance can therefore travel one grain per step
//! (1.5 µm per 50 ps, far faster than any wave in the bed), and no contact is ever evaluated
//! against a grain that should move but does not.
//!
//! Every `check_every` steps, an awake grain that has been still for `quiet_checks` checks in a
//! row is put to sleep: its velocity and spin are set to zero. Still means: it moved less than
//! `speed_m_s × check_every × Δt` since the previous check (its mean speed over the interval
//! is below `speed_m_s`) and its net force and torque are below the wake threshold. The mean
//! speed, not the instantaneous one, is the right test: the bed rings after the impact, and a
//! grain vibrating about its place at 0.05 m/s (amplitude ≈ 0.1 nm at the contact frequency
//! ≈ 70 MHz) has not moved in any sense that matters for a crater. The kinetic energy removed that way is recorded in the
//! energy ledger ([`crate::pipeline::EnergyLedger::sleep_removed_j`]), so the budget still
//! closes. The approximation is exactly that: grains slower than the threshold under forces
//! smaller than the threshold are held still. Its effect on the observables is measured
//! against the reference mode by `bench-fast` (results/bench/).

use serde::{Deserialize, Serialize};

use crate::contact::Vec3;
use crate::domain::Domain;
use crate::error::ParamError;
use crate::grains::Grains;
use crate::material::Material;
use crate::neighbor::PairList;

/// Integrated as usual.
pub const AWAKE: u8 = 2;
/// At rest; all its pairs evaluated (exact net force); wakes when pushed.
pub const HALO: u8 = 1;
/// At rest; pairs with other resting grains skipped.
pub const ASLEEP: u8 = 0;

/// When grains may sleep and when they wake.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SleepSettings {
    /// A grain is still when its mean speed between two checks is below this (m/s). The relaxed
    /// target moves at ≤ 2e-3 m/s; the sticking velocity is 0.41 m/s and the detection floor of
    /// an ejected grain ≈ 0.2 m/s (physics.md §7, §9).
    pub speed_m_s: f64,
    /// A grain is still only when its net force is below this fraction of f_adh (and its net
    /// torque below the same fraction of f_adh R); a resting grain wakes when either exceeds it.
    pub wake_force_fraction: f64,
    /// Steps between sleep checks.
    pub check_every: u32,
    /// Consecutive still checks before a grain sleeps.
    pub quiet_checks: u16,
}

impl Default for SleepSettings {
    fn default() -> Self {
        Self { speed_m_s: 0.01, wake_force_fraction: 0.1, check_every: 100, quiet_checks: 5 }
    }
}

impl SleepSettings {
    /// Refuses thresholds that are not positive and finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::material::positive("sleep.speed_m_s", self.speed_m_s)?;
        crate::material::positive("sleep.wake_force_fraction", self.wake_force_fraction)?;
        if self.check_every == 0 {
            return Err(ParamError::new("sleep.check_every", "must be at least 1"));
        }
        if self.quiet_checks == 0 {
            return Err(ParamError::new("sleep.quiet_checks", "must be at least 1"));
        }
        Ok(())
    }
}

/// The sleep state of every grain and its thresholds in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Sleep {
    /// The settings this state follows.
    pub settings: SleepSettings,
    /// [`AWAKE`], [`HALO`] or [`ASLEEP`] per grain.
    pub state: Vec<u8>,
    /// Consecutive still checks per grain.
    pub quiet: Vec<u16>,
    /// Position of each grain at the previous check (m).
    pub check_pos: Vec<Vec3>,
    /// Wake threshold on |F| (N).
    pub wake_force_n: f64,
    /// Wake threshold on |τ| (N m).
    pub wake_torque_n_m: f64,
    /// Grains woken so far (a count, for reports).
    pub wakes: u64,
}

impl Sleep {
    /// All `n` grains awake.
    pub fn new(settings: SleepSettings, material: &Material, pos: &[Vec3]) -> Result<Self, ParamError> {
        let n = pos.len();
        settings.validate()?;
        let f = settings.wake_force_fraction * material.adhesion_force_n();
        Ok(Self {
            settings,
            state: vec![AWAKE; n],
            quiet: vec![0; n],
            check_pos: pos.to_vec(),
            wake_force_n: f,
            wake_torque_n_m: f * material.grain_radius_m,
            wakes: 0,
        })
    }

    /// Number of grains in each state: (awake, halo, asleep).
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = [0usize; 3];
        for &s in &self.state {
            c[s as usize] += 1;
        }
        (c[2], c[1], c[0])
    }

    /// True when a resting grain with net force `f` and torque `t` must wake.
    #[inline]
    pub fn pushed(&self, f: &Vec3, t: &Vec3) -> bool {
        f.norm_squared() > self.wake_force_n * self.wake_force_n || t.norm_squared() > self.wake_torque_n_m * self.wake_torque_n_m
    }

    /// Recomputes the halo from scratch: every resting grain listed with an awake one.
    pub fn rebuild_halo(&mut self, pairs: &PairList) {
        for s in self.state.iter_mut() {
            if *s == HALO {
                *s = ASLEEP;
            }
        }
        for p in &pairs.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            if self.state[i] == AWAKE && self.state[j] == ASLEEP {
                self.state[j] = HALO;
            } else if self.state[j] == AWAKE && self.state[i] == ASLEEP {
                self.state[i] = HALO;
            }
        }
    }

    /// The periodic check: awake grains still for `quiet_checks` checks in a row are put to rest
    /// (velocity and spin set to zero), then the halo is rebuilt. Returns the kinetic energy
    /// removed (J).
    pub fn check(&mut self, g: &mut Grains, pairs: &PairList, domain: &Domain, material: &Material, dt_s: f64) -> f64 {
        let step_m = self.settings.speed_m_s * self.settings.check_every as f64 * dt_s;
        let (mass, inertia) = (material.grain_mass_kg(), material.moment_of_inertia_kg_m2());
        let mut removed_j = 0.0;
        for k in 0..g.len() {
            if self.state[k] != AWAKE {
                continue;
            }
            // Positions are wrapped now and then (neighbor::wrap): measure the displacement as a minimum image.
            let moved = domain.separation(&g.pos[k], &self.check_pos[k]);
            self.check_pos[k] = g.pos[k];
            if moved.norm_squared() >= step_m * step_m || self.pushed(&g.force[k], &g.torque[k]) {
                self.quiet[k] = 0;
                continue;
            }
            self.quiet[k] = self.quiet[k].saturating_add(1);
            if self.quiet[k] >= self.settings.quiet_checks {
                removed_j += 0.5 * (mass * g.vel[k].norm_squared() + inertia * g.omega[k].norm_squared());
                g.vel[k] = Vec3::zeros();
                g.omega[k] = Vec3::zeros();
                self.state[k] = ASLEEP;
                self.quiet[k] = 0;
            }
        }
        self.rebuild_halo(pairs);
        removed_j
    }

    /// Makes the resting neighbours of grain `g` halo grains (after `g` woke).
    pub fn spread_halo(&mut self, g: usize, pairs: &PairList) {
        for k in pairs.row_start[g] as usize..pairs.row_start[g + 1] as usize {
            let j = pairs.pairs[k].j as usize;
            if self.state[j] == ASLEEP {
                self.state[j] = HALO;
            }
        }
        for &k in &pairs.j_pairs[pairs.j_start[g] as usize..pairs.j_start[g + 1] as usize] {
            let i = pairs.pairs[k as usize].i as usize;
            if self.state[i] == ASLEEP {
                self.state[i] = HALO;
            }
        }
    }
}
