//! Early termination (issue 7): the run may end before its last step once the crater and the
//! ejecta have settled, with the free-flying ejecta carried ballistically to the end time.
//!
//! Why this is allowed: there is no gravity and no gas in the model [P §1], so a cluster of
//! grains that touches nothing moves in a straight line at constant velocity for ever, and its
//! kinetic energy (the ejecta spectrum, physics.md §9) never changes. Once (1) the bed has come
//! to rest — its kinetic energy in its own centre-of-mass frame, plus that of the free clusters
//! heading back towards it, is a small fraction of the impact energy — and (2) crater volume,
//! depth, radius and yield, measured on the state with the free clusters carried to the end
//! time, agree with those of the previous check (or of each of the `stable_checks` previous
//! checks), the rest of the run can only change the
//! observables by the ringing of a bed at rest.
//!
//! The centre-of-mass frame matters: the bottom of the bed is free [P §2.1], so the bed takes up
//! the projectile's momentum and drifts as a whole (N_p v / N ≈ 0.1 m/s for N_p = 50 at
//! 150 m/s into 69,000 grains); that drift is not crater formation, but it does move the bed
//! against the fixed original surface of the analysis (≈ 1 µm over 10 µs), so the settled bed
//! is carried to the end time with its drift velocity, as the free clusters with theirs.
//!
//! The check runs every `check_every` steps from `min_steps` on. The cheap test (1) comes
//! first; the full analysis (≈ 3 s on the paper's target) only when it passes. Every check is
//! recorded ([`SettleProbe`]) and reported in result.json, with the reason of the stop.

use serde::{Deserialize, Serialize};

use crate::analysis::{AnalysisOptions, analyze};
use crate::contact::Vec3;
use crate::error::{EngineError, ParamError};
use crate::grains::Grains;
use crate::io::dump::Snapshot;
use crate::pipeline::Simulation;
use crate::scenes::snapshot::to_snapshot;
use crate::scenes::target::connected_components;

/// When a run may stop early.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EarlyStopSettings {
    /// Simulated time between checks (s; default 1 µs), rounded to whole steps.
    pub check_every_s: f64,
    /// No stop before this time from launch (s; default 5 µs: in the paper's exemplary impact
    /// "the crater formation ... is only finished at around 5 µs" [P §3.1, Fig. 1d]).
    pub min_time_s: f64,
    /// Test (1): kinetic energy (translational in the bed's centre-of-mass frame, and rotational)
    /// of the bed — the largest connected cluster — plus that of the returning free clusters,
    /// below this fraction of the impact energy.
    pub bed_kinetic_fraction: f64,
    /// Test (2): largest relative change of crater volume, depth and radius between two checks.
    pub crater_tolerance: f64,
    /// Test (2): largest relative change of the yield between two checks (an absolute change of
    /// one grain is always accepted when the yield is below 1 / this).
    pub yield_tolerance: f64,
    /// Test (2) compares the check with each of this many checks before it (all analysed, i.e.
    /// past test (1)); default 1, the check before. Why more: the crater creeps for µs after the
    /// bed's energy has fallen, at a rate that decays, so one check interval can pass below the
    /// tolerance while the creep still adds up to more than it by 20 µs; a window of k checks
    /// bounds the change over k intervals instead. Measured in the paper grid's model (sliding
    /// limit G a²/(2π)): with 1 the exemplary impact stops at 8 µs with V 3.5 % below its
    /// reference (results/bench/stop-time-error-2026-12-22.log). Left out of the run identity
    /// at 1, so runs made before the field existed keep their run keys.
    #[serde(skip_serializing_if = "is_one")]
    pub stable_checks: u32,
}

fn is_one(k: &u32) -> bool {
    *k == 1
}

impl Default for EarlyStopSettings {
    fn default() -> Self {
        Self { check_every_s: 1e-6, min_time_s: 5e-6, bed_kinetic_fraction: 2e-3, crater_tolerance: 0.02, yield_tolerance: 0.03, stable_checks: 1 }
    }
}

impl EarlyStopSettings {
    /// Refuses settings that cannot work.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::material::positive("early_stop.check_every_s", self.check_every_s)?;
        if !(self.min_time_s.is_finite() && self.min_time_s >= 0.0) {
            return Err(ParamError::new("early_stop.min_time_s", format!("must be a finite time ≥ 0, got {}", self.min_time_s)));
        }
        for (name, v) in [
            ("early_stop.bed_kinetic_fraction", self.bed_kinetic_fraction),
            ("early_stop.crater_tolerance", self.crater_tolerance),
            ("early_stop.yield_tolerance", self.yield_tolerance),
        ] {
            crate::material::positive(name, v)?;
        }
        if self.stable_checks == 0 {
            return Err(ParamError::new("early_stop.stable_checks", "must be at least 1 (the check before)"));
        }
        Ok(())
    }
}

/// What one check measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SettleProbe {
    /// Step of the check.
    pub step: u64,
    /// Kinetic energy of the bed (in its centre-of-mass frame) and of the returning free
    /// clusters, over the impact energy.
    pub bed_kinetic_fraction: f64,
    /// Velocity of the bed's centre of mass along z (m/s).
    pub bed_drift_z_m_s: f64,
    /// Grains in free clusters (not touching the bed).
    pub free_grains: usize,
    /// Grains in free clusters whose centre of mass moves towards the bed (v_z < 0).
    pub returning_grains: usize,
    /// Crater volume (m³), depth (m), radius (m) and yield at the end time, when the cheap tests
    /// passed and the analysis ran.
    pub crater: Option<[f64; 3]>,
    /// Yield (see `crater`).
    pub yield_grains: Option<usize>,
}

/// Why the run stopped early.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopReport {
    /// The step at which the run stopped.
    pub step: u64,
    /// The end time the free clusters were carried to (s).
    pub projected_to_s: f64,
    /// The reason, in words.
    pub reason: String,
    /// Every check made.
    pub probes: Vec<SettleProbe>,
}

/// The early-stop monitor of one run: its settings and the checks made so far (saved with each
/// checkpoint, so that a resumed run takes the same decisions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settle {
    /// The settings.
    pub settings: EarlyStopSettings,
    /// The checks made so far.
    pub probes: Vec<SettleProbe>,
}

/// The state at the end time with every free cluster carried there ballistically, and what test
/// (1) needs.
#[derive(Clone, Debug)]
pub struct Projection {
    /// The grains: the bed and the returning clusters moved with the bed's drift v_bed (t_end − t),
    /// each free cluster moving away from the bed by its own v_cm (t_end − t).
    pub grains: Grains,
    /// Kinetic energy of the bed in its centre-of-mass frame plus that of the returning free
    /// clusters (J).
    pub unsettled_kinetic_j: f64,
    /// Velocity of the bed's centre of mass (m/s).
    pub bed_velocity_m_s: Vec3,
    /// Grains in free clusters.
    pub free_grains: usize,
    /// Grains in free clusters whose centre of mass moves towards the bed (v_z < 0).
    pub returning_grains: usize,
}

/// Carries every free cluster (a connected component of the contact graph other than the
/// largest, the bed) ballistically from `sim`'s time to `end_time_s`.
pub fn project_free_clusters(sim: &Simulation, end_time_s: f64) -> Projection {
    let g = &sim.grains;
    let r = sim.material.grain_radius_m;
    let label = connected_components(&g.pos, &sim.domain, r);
    let n = g.len();
    let mut size = vec![0usize; n];
    let mut vsum = vec![Vec3::zeros(); n];
    for (&c, v) in label.iter().zip(&g.vel) {
        size[c] += 1;
        vsum[c] += v;
    }
    let bed = (0..n).max_by_key(|&c| (size[c], std::cmp::Reverse(c))).unwrap_or(0);
    let bed_v = if n > 0 { vsum[bed] / size[bed].max(1) as f64 } else { Vec3::zeros() };
    let (mass, inertia) = (sim.material.grain_mass_kg(), sim.material.moment_of_inertia_kg_m2());
    let dt = (end_time_s - sim.time_s()).max(0.0);
    let mut out = g.clone();
    let (mut ke, mut free, mut returning) = (0.0, 0usize, 0usize);
    for (k, &c) in label.iter().enumerate() {
        if c == bed {
            ke += 0.5 * (mass * (g.vel[k] - bed_v).norm_squared() + inertia * g.omega[k].norm_squared());
            out.pos[k] += bed_v * dt;
            sim.domain.wrap(&mut out.pos[k]);
            continue;
        }
        free += 1;
        let v_cm = vsum[c] / size[c] as f64;
        if v_cm.z < 0.0 {
            // Heading for the bed: where it lands is not ballistic; it keeps its place relative
            // to the bed, and its energy counts against test (1).
            returning += 1;
            ke += 0.5 * (mass * g.vel[k].norm_squared() + inertia * g.omega[k].norm_squared());
            out.pos[k] += bed_v * dt;
            sim.domain.wrap(&mut out.pos[k]);
            continue;
        }
        out.pos[k] += v_cm * dt;
        sim.domain.wrap(&mut out.pos[k]);
    }
    Projection { grains: out, unsettled_kinetic_j: ke, bed_velocity_m_s: bed_v, free_grains: free, returning_grains: returning }
}

impl Settle {
    /// A monitor with no checks yet.
    pub fn new(settings: EarlyStopSettings) -> Result<Self, ParamError> {
        settings.validate()?;
        Ok(Self { settings, probes: Vec::new() })
    }

    /// True when `step` (of `dt_s` each) is a check step.
    pub fn due(&self, step: u64, dt_s: f64) -> bool {
        let every = (self.settings.check_every_s / dt_s).round().max(1.0) as u64;
        step as f64 * dt_s >= self.settings.min_time_s * (1.0 - 1e-9) && step % every == 0
    }

    /// One check at the current step: measures, records the probe, and returns the report when
    /// the run may stop. `initial` is the snapshot at launch, `opts` the analysis options of the
    /// run, `impact_energy_j` E_tot and `total_steps` the planned length.
    pub fn check(
        &mut self,
        sim: &Simulation,
        initial: &Snapshot,
        opts: &AnalysisOptions,
        impact_energy_j: f64,
        total_steps: u64,
    ) -> Result<Option<StopReport>, EngineError> {
        let end_s = total_steps as f64 * sim.settings.dt_s;
        let p = project_free_clusters(sim, end_s);
        let fraction = p.unsettled_kinetic_j / impact_energy_j;
        let mut probe = SettleProbe {
            step: sim.step,
            bed_kinetic_fraction: fraction,
            bed_drift_z_m_s: p.bed_velocity_m_s.z,
            free_grains: p.free_grains,
            returning_grains: p.returning_grains,
            crater: None,
            yield_grains: None,
        };
        if fraction < self.settings.bed_kinetic_fraction {
            let snapshot = to_snapshot(&p.grains, &sim.domain, sim.material.grain_radius_m, total_steps);
            // Only the main values are compared: no second frame.
            let a = analyze(initial, &snapshot, &AnalysisOptions { other_frame: false, ..opts.clone() })?;
            probe.crater = Some([a.crater.volume_m3, a.crater.depth_m, a.crater.radius_m]);
            probe.yield_grains = Some(a.ejecta.yield_count);
        }
        let (crater, yield_grains) = (probe.crater, probe.yield_grains);
        self.probes.push(probe);
        let (Some(now), Some(y)) = (crater, yield_grains) else { return Ok(None) };
        // The window: the `stable_checks` checks before this one.
        let (k, n) = (self.settings.stable_checks as usize, self.probes.len() - 1);
        if n < k {
            return Ok(None);
        }
        let (tol, y) = (self.settings.crater_tolerance, y as f64);
        for before in &self.probes[n - k..n] {
            let (Some(prev), Some(y0)) = (before.crater, before.yield_grains) else { return Ok(None) };
            let crater_stable = now.iter().zip(prev.iter()).all(|(a, b)| (a - b).abs() <= tol * a.abs().max(b.abs()));
            let y0 = y0 as f64;
            let yield_stable = (y - y0).abs() <= (self.settings.yield_tolerance * y.max(y0)).max(1.0);
            if !(crater_stable && yield_stable) {
                return Ok(None);
            }
        }
        let before = match self.settings.stable_checks {
            1 => format!("the check {:e} s before", self.settings.check_every_s),
            k => format!("each of the {k} checks over the {:e} s before", k as f64 * self.settings.check_every_s),
        };
        Ok(Some(StopReport {
            step: sim.step,
            projected_to_s: end_s,
            reason: format!(
                "settled: kinetic energy of the bed (own frame) and returning clusters {fraction:.2e} of E_tot (< {:e}), crater V/d/r within {:.0} % and yield within {:.0} % of {before}",
                self.settings.bed_kinetic_fraction,
                100.0 * tol,
                100.0 * self.settings.yield_tolerance,
            ),
            probes: self.probes.clone(),
        }))
    }
}
