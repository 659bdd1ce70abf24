//! The step pipeline: one time step as explicit, timed phases (after rapier's `step_inner`).
//!
//! Phases, in order: kick + drift → (wrap into the periodic box, on its own schedule:
//! [`crate::neighbor::wrap`]) → (neighbour rebuild, when a grain moved more than its half-skin) →
//! pair loads row by row (i side summed on the spot) → gather of the j side + kick (→ every few
//! steps, the sleep check, when grains may sleep: [`crate::sleep`]). [`PhaseTimes`] accumulates
//! the wall time of each, like the Pair/Neigh/Modify table of a LAMMPS log; [`WorkCounts`] the
//! pair evaluations and integrated grain-steps.
//!
//! Determinism: every phase is element-wise over grains or pairs (no shared accumulators), the
//! per-grain sums run over the grain's row and then its j-incidence list in a fixed order, and reductions are either max
//! (order-free) or chunked with a fixed chunk size. Results are bit-identical for any number of
//! threads.
//!
//! One file on purpose: with the row pass and gather moved into a submodule (the same bits), one
//! thread ran 5–9 % slower in each of 3 alternating rounds (results/bench/pipeline-split-2026-12-15.log);
//! too few rounds to prove a cost on this noisy host, enough not to take the risk.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

use crate::contact::{ContactBatch, ContactHistory, ContactLaw, ContactOptions, LANES, PairEnergy, Vec3};
use crate::domain::Domain;
use crate::error::ParamError;
use crate::grains::Grains;
use crate::integrate::{self, MIN_PARALLEL_LEN};
use crate::large_grain::LargeGrain;
use crate::material::Material;
use crate::neighbor::{JLoad, PairList, SkinPolicy, WrapSchedule};
use crate::sleep::{self, Sleep};

/// Grains per block of the row pass: fixed, so the work split never depends on the thread count
/// (the results would not anyway: every block writes only its own slots).
const ROW_BLOCK: usize = 512;

/// Numerical settings of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StepSettings {
    /// Time step Δt (s). [P §2.1]: 50 ps.
    pub dt_s: f64,
    /// Verlet skin (m): the active list holds pairs closer than 2R + skin. physics.md §4
    /// suggests 0.1 R.
    pub skin_m: f64,
    /// Candidate skin (m), ≥ `skin_m`: the cell search lists pairs closer than 2R + this; the
    /// active list is re-filtered from those candidates (a cheap linear pass) until some grain
    /// has moved (candidate skin − skin)/2, and only then is the cell search repeated. Equal to
    /// `skin_m` makes every rebuild a cell search. Default 0.5 R: measured on the 69,000-grain
    /// bench (50-grain impact at 150 m/s), 0.1/0.3/0.5/0.75/1 R gave 6.4/7.3/8.0/8.6/7.5 M
    /// particle-steps/s on one thread (noisy machine; the cell search becomes rare, the filter
    /// pass grows with the candidates).
    pub candidate_skin_m: f64,
    /// Velocity-adaptive skins ([`crate::neighbor::skins`]): a grain's half-skin covers this many
    /// steps of flight at its present speed (never less than `skin_m`/2), so a fast projectile
    /// or ejectum no longer forces the whole list to be rebuilt every few steps; 0 (with
    /// `candidate_reach_steps` 0) is the classic uniform skin. Default 50. On the bench scene
    /// (bench-step, first 1000 steps of N_p = 50 at 150 m/s, one thread) reach 0/25/50/100 steps
    /// (candidate 0/100/100/100) took 173/55/39/35 list builds and 44/15/13/13 cell searches,
    /// 1.06/1.30/1.29/1.35 × 10⁷ particle-steps/s (medians of 3). The skins change only the cost:
    /// positions are wrapped on the classic list's schedule ([`crate::neighbor::wrap`]), so the
    /// trajectory is the classic list's bit for bit. Grains that may sleep keep the classic skin
    /// ([`Simulation::enable_sleep`]).
    pub skin_reach_steps: f64,
    /// The further steps of flight a grain's candidate half-skin covers (never less than
    /// `candidate_skin_m`/2, at most R); 100 with the reach above (200 gave the same cell
    /// searches: the remaining ones come from grains the impact has just accelerated).
    pub candidate_reach_steps: f64,
}

impl Default for StepSettings {
    fn default() -> Self {
        Self { dt_s: 5e-11, skin_m: 0.1 * 0.76e-6, candidate_skin_m: 0.5 * 0.76e-6, skin_reach_steps: 50.0, candidate_reach_steps: 100.0 }
    }
}

impl StepSettings {
    /// These settings with the classic uniform skins (`impact run --classic-skins`): the same
    /// trajectory, at the classic list's cost (for measurements and for sleeping grains).
    pub fn with_classic_skins(self) -> Self {
        Self { skin_reach_steps: 0.0, candidate_reach_steps: 0.0, ..self }
    }

    /// Refuses non-physical settings.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::material::positive("dt_s", self.dt_s)?;
        crate::material::positive("skin_m", self.skin_m)?;
        if !(self.candidate_skin_m.is_finite() && self.candidate_skin_m >= self.skin_m) {
            return Err(ParamError::new(
                "candidate_skin_m",
                format!("must be at least the skin {} m, got {}", self.skin_m, self.candidate_skin_m),
            ));
        }
        for (name, steps) in [("skin_reach_steps", self.skin_reach_steps), ("candidate_reach_steps", self.candidate_reach_steps)] {
            if !(steps.is_finite() && (0.0..=1e6).contains(&steps)) {
                return Err(ParamError::new(name, format!("must be a number of steps in [0, 1e6], got {steps}")));
            }
        }
        Ok(())
    }
}

/// Accumulated wall time per phase.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Neighbour-list rebuilds (binning, pair search, history carry-over).
    pub neighbor: Duration,
    /// Pair loads (the contact law).
    pub pair: Duration,
    /// Per-grain gather of loads and the second half kick.
    pub gather: Duration,
    /// First half kick and drift.
    pub integrate: Duration,
    /// Sleep checks (quiescent grains).
    pub sleep: Duration,
}

impl PhaseTimes {
    /// Sum of all phases.
    pub fn total(&self) -> Duration {
        self.neighbor + self.pair + self.gather + self.integrate + self.sleep
    }
}

/// Work counts of a run since this process started it (or resumed it): a measure of cost that,
/// unlike wall time, does not depend on the machine's load.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WorkCounts {
    /// Pair evaluations of the contact law.
    pub pair_evaluations: u64,
    /// Grain-steps integrated (awake grains summed over force evaluations).
    pub integrated_grain_steps: u64,
}

/// A system of grains advancing in time.
pub struct Simulation {
    /// Grain material.
    pub material: Material,
    /// The contact law built from it.
    pub law: ContactLaw,
    /// The periodic box.
    pub domain: Domain,
    /// Numerical settings.
    pub settings: StepSettings,
    /// Grain state.
    pub grains: Grains,
    /// Pair list with contact history.
    pub pairs: PairList,
    /// When positions are wrapped into the box ([`crate::neighbor::wrap`]).
    pub wrap: WrapSchedule,
    /// Steps taken.
    pub step: u64,
    /// Wall time per phase.
    pub times: PhaseTimes,
    /// Work done so far (counts, reproducible where wall times are not).
    pub work: WorkCounts,
    /// Constant external force per grain (N), added in the gather; empty for none (impacts have
    /// no external force [P §1]; tests use it to load single contacts).
    pub external_force: Vec<Vec3>,
    /// Constant external torque per grain (N m); empty for none.
    pub external_torque: Vec<Vec3>,
    /// Global viscous drag time τ_d (s): adds −m v/τ_d and −I ω/τ_d to every grain. Only for
    /// relaxing targets (physics.md §8); impacts have none [P §2.1].
    pub drag_time_s: Option<f64>,
    /// Energy ledger, accumulated every step when present (see [`Simulation::track_energy`]).
    pub ledger: Option<EnergyLedger>,
    /// Quiescent-grain state, when grains may sleep (see [`crate::sleep`]); `None` integrates
    /// every grain (the reference mode).
    pub sleep: Option<Sleep>,
    /// One grain larger than the others, with its own law, contacts and mass (the monomer
    /// projectile of RBU12b, [`crate::large_grain`]); `None` for a bed of equal spheres.
    pub large_grain: Option<LargeGrain>,
    half_dt_over_mass: f64,
    half_dt_over_inertia: f64,
    /// max over grains of d² − h² after the last drift (> 0: the list is due for a rebuild).
    skin_excess_m2: f64,
    /// The same for the wrap schedule (> 0: the classic list would be rebuilt).
    schedule_excess_m2: f64,
}

impl Simulation {
    /// A simulation of `grains`; builds the pair list and evaluates the initial forces (without
    /// advancing any spring: like LAMMPS `setup`, the initial evaluation uses Δt = 0 for history).
    pub fn new(
        material: Material,
        options: ContactOptions,
        domain: Domain,
        grains: Grains,
        settings: StepSettings,
    ) -> Result<Self, ParamError> {
        settings.validate()?;
        let law = ContactLaw::new(&material, &options)?;
        let cutoff = 2.0 * material.grain_radius_m + settings.candidate_skin_m;
        if domain.period_x_m.min(domain.period_y_m) < 3.0 * cutoff {
            return Err(ParamError::new(
                "side",
                format!("the periodic box ({:.3e} m) must be at least 3 list cutoffs ({:.3e} m) wide", domain.period_x_m.min(domain.period_y_m), 3.0 * cutoff),
            ));
        }
        let mut sim = Self::assemble(material, law, domain, grains, settings);
        sim.wrap_positions();
        sim.rebuild_neighbors();
        sim.compute_forces(0.0);
        Ok(sim)
    }

    /// The parts without any evaluation (used by checkpoint restore).
    pub(crate) fn assemble(material: Material, law: ContactLaw, domain: Domain, grains: Grains, settings: StepSettings) -> Self {
        let mass = material.grain_mass_kg();
        let inertia = material.moment_of_inertia_kg_m2();
        Self {
            material,
            law,
            domain,
            settings,
            grains,
            pairs: PairList::default(),
            wrap: WrapSchedule::default(),
            step: 0,
            times: PhaseTimes::default(),
            work: WorkCounts::default(),
            external_force: Vec::new(),
            external_torque: Vec::new(),
            drag_time_s: None,
            ledger: None,
            sleep: None,
            large_grain: None,
            half_dt_over_mass: 0.5 * settings.dt_s / mass,
            half_dt_over_inertia: 0.5 * settings.dt_s / inertia,
            skin_excess_m2: f64::NEG_INFINITY,
            schedule_excess_m2: f64::NEG_INFINITY,
        }
    }

    /// How the neighbour list chooses each grain's skins ([`crate::neighbor::skins`]).
    pub fn skin_policy(&self) -> SkinPolicy {
        let (r, dt) = (self.material.grain_radius_m, self.settings.dt_s);
        SkinPolicy {
            contact_distance_m: 2.0 * r,
            min_half_skin_m: 0.5 * self.settings.skin_m,
            min_candidate_half_skin_m: 0.5 * self.settings.candidate_skin_m,
            max_candidate_half_skin_m: r.max(0.5 * self.settings.candidate_skin_m),
            reach_time_s: self.settings.skin_reach_steps * dt,
            candidate_reach_time_s: self.settings.candidate_reach_steps * dt,
        }
    }

    /// Advances one time step Δt.
    ///
    /// Its phases run on the current rayon pool. Call it from inside the pool
    /// (`ThreadPool::install`), as the `impact` binary does: from any other thread each phase is
    /// handed to the pool and that thread sleeps until woken, two thread wake-ups per phase that
    /// cost a sixth of a 70 000-grain step on one thread (results/bench/impact-in-pool-2026-12-15.log).
    pub fn step(&mut self) {
        let t0 = Instant::now();
        let g = &mut self.grains;
        if let Some(large) = self.large_grain.as_mut() {
            large.save(g);
        }
        (self.skin_excess_m2, self.schedule_excess_m2) = integrate::kick_drift(
            &mut g.pos,
            &mut g.vel,
            &mut g.omega,
            &g.force,
            &g.torque,
            &self.pairs.reference_pos,
            &self.pairs.half_skin_m,
            &self.wrap.build_pos,
            0.5 * self.settings.skin_m,
            self.sleep.as_ref().map(|s| &s.state[..]),
            self.half_dt_over_mass,
            self.half_dt_over_inertia,
            self.settings.dt_s,
        );
        if let Some(large) = self.large_grain.as_mut() {
            // Its own mass for its kick and drift, and its own rebuild checks after them.
            let dt = self.settings.dt_s;
            large.redo_kick(g, dt, Some(dt));
            let k = large.index;
            let (h, s) = (self.pairs.half_skin_m[k], 0.5 * self.settings.skin_m);
            let x = g.pos[k];
            self.skin_excess_m2 = self.skin_excess_m2.max((x - self.pairs.reference_pos[k]).norm_squared() - h * h);
            self.schedule_excess_m2 = self.schedule_excess_m2.max((x - self.wrap.build_pos[k]).norm_squared() - s * s);
        }
        self.times.integrate += t0.elapsed();
        if self.schedule_excess_m2 > 0.0 {
            let t1 = Instant::now();
            if self.wrap.wrap_due(&self.grains.pos, 0.5 * self.settings.skin_m, 0.5 * self.settings.candidate_skin_m) {
                self.wrap_positions();
            }
            self.times.neighbor += t1.elapsed();
        }
        if self.skin_excess_m2 > 0.0 {
            self.rebuild_neighbors();
        }
        self.compute_forces(self.settings.dt_s);
        self.step += 1;
        if let Some(every) = self.sleep.as_ref().map(|s| s.settings.check_every as u64) {
            if self.step % every == 0 {
                let t0 = Instant::now();
                self.sleep_check();
                self.times.sleep += t0.elapsed();
            }
        }
    }

    /// Lets grains sleep from now on (issue 7, [`crate::sleep`]): all start awake; still ones
    /// fall asleep at the following checks. Call it before the first step. The list is kept with
    /// the classic skin from now on (searched anew if it was not): the halo is made of *listed*
    /// neighbours, so the adaptive skins' extra pairs would change which grains wake.
    pub fn enable_sleep(&mut self, settings: sleep::SleepSettings) -> Result<(), ParamError> {
        if self.large_grain.is_some() {
            return Err(ParamError::new("sleep", "not with a large grain (crate::large_grain)".to_string()));
        }
        self.sleep = Some(Sleep::new(settings, &self.material, &self.grains.pos)?);
        if self.skin_policy().adaptive() {
            self.settings = self.settings.with_classic_skins();
            let policy = self.skin_policy();
            self.pairs.rebuild(&self.grains.pos, &self.grains.vel, &self.domain, &policy);
        }
        Ok(())
    }

    /// The periodic sleep check ([`Sleep::check`]); the kinetic energy removed goes to the ledger.
    fn sleep_check(&mut self) {
        let Some(sl) = self.sleep.as_mut() else { return };
        let removed_j = sl.check(&mut self.grains, &self.pairs, &self.domain, &self.material, self.settings.dt_s);
        if let Some(ledger) = self.ledger.as_mut() {
            ledger.sleep_removed_j += removed_j;
        }
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Wraps the positions into the box ([`crate::neighbor::wrap`]); the pair list follows the
    /// grains that moved by a period.
    fn wrap_positions(&mut self) {
        let images = self.wrap.wrap(&mut self.grains.pos, &self.domain);
        self.pairs.shift_images(images, &self.domain);
    }

    /// Rebuilds the active pair list (history carried over): by re-filtering the candidates
    /// while they still cover every grain, after a local search around the few grains that
    /// outran them, or after a cell search of all grains ([`PairList::update`]). Positions are
    /// not wrapped here ([`Self::wrap_positions`]).
    pub fn rebuild_neighbors(&mut self) {
        let t0 = Instant::now();
        let policy = self.skin_policy();
        self.pairs.update(&self.grains.pos, &self.grains.vel, &self.domain, &policy);
        if let Some(large) = self.large_grain.as_mut() {
            large.rebuild_pairs(&self.grains.pos, &self.pairs.half_skin_m, &self.domain);
        }
        if let Some(sl) = self.sleep.as_mut() {
            // New pairs may link an awake grain with a resting one.
            sl.rebuild_halo(&self.pairs);
        }
        self.skin_excess_m2 = f64::NEG_INFINITY;
        self.times.neighbor += t0.elapsed();
    }

    /// Pair loads with spring increments over `history_dt_s`, then the per-grain gather and
    /// (when `history_dt_s > 0`) the second half kick.
    fn compute_forces(&mut self, history_dt_s: f64) {
        let t0 = Instant::now();
        let evaluated = if self.ledger.is_some() && history_dt_s > 0.0 {
            let step = self.all_pairs::<true>(history_dt_s, false);
            if let Some(ledger) = self.ledger.as_mut() {
                ledger.add(&step.ledger);
            }
            step.evaluated_pairs
        } else {
            self.all_pairs::<false>(history_dt_s, false).evaluated_pairs
        };
        self.work.pair_evaluations += evaluated;
        self.work.integrated_grain_steps += match &self.sleep {
            Some(sl) => sl.state.iter().filter(|&&s| s == sleep::AWAKE).count() as u64,
            None => self.grains.len() as u64,
        };
        let t1 = Instant::now();
        self.times.pair += t1 - t0;
        let kick = history_dt_s > 0.0;
        if let (Some(large), true) = (self.large_grain.as_mut(), kick) {
            large.save(&self.grains);
        }
        self.gather_j(kick);
        if let (Some(large), true) = (self.large_grain.as_mut(), kick) {
            large.redo_kick(&mut self.grains, self.settings.dt_s, None);
        }
        self.times.gather += t1.elapsed();
    }

    /// [`Self::row_pass`], then the large grain's contacts (after every row, in j order).
    fn all_pairs<const TRACK: bool>(&mut self, dt_s: f64, all: bool) -> StepEnergy {
        let mut sum = self.row_pass::<TRACK>(dt_s, all);
        if let Some(large) = self.large_grain.as_mut() {
            large.add_loads::<TRACK>(&mut self.grains, &self.domain, dt_s, |e| sum.add_pair(e));
            sum.evaluated_pairs += large.pairs.len() as u64;
        }
        sum
    }

    /// Makes grain `index` a sphere of `radius_m` of the bed's material ([`crate::large_grain`]),
    /// with `options` (those the simulation was built with) for its law, and re-evaluates the
    /// forces. Not with sleeping grains (their halo is made of the main list's pairs).
    pub fn add_large_grain(&mut self, index: usize, radius_m: f64, options: &ContactOptions) -> Result<(), ParamError> {
        if index >= self.grains.len() {
            return Err(ParamError::new("large_grain", format!("grain {index} does not exist ({} grains)", self.grains.len())));
        }
        if self.sleep.is_some() {
            return Err(ParamError::new("large_grain", "not with sleeping grains".to_string()));
        }
        if ContactLaw::new(&self.material, options)? != self.law {
            return Err(ParamError::new("large_grain", "its contact options differ from the simulation's".to_string()));
        }
        let mut large = LargeGrain::new(index, radius_m, &self.material, options)?;
        large.rebuild_pairs(&self.grains.pos, &self.pairs.half_skin_m, &self.domain);
        self.large_grain = Some(large);
        self.compute_forces(0.0);
        Ok(())
    }

    /// Evaluates the contact law for every listed pair, row by row: a grain's row holds the pairs
    /// where it is i, so its side of each load is summed on the spot (in row order) into
    /// `force`/`torque`, and the j side is stored per pair for [`Self::gather_j`]. Rows are
    /// processed in fixed blocks of grains in parallel; each block writes only its own grains and
    /// pair slots. With sleeping grains, pairs of two resting grains are skipped (their stored j
    /// loads stay as they were; no awake or halo grain reads them) unless `all` is set.
    fn row_pass<const TRACK: bool>(&mut self, dt_s: f64, all: bool) -> StepEnergy {
        let law = &self.law;
        let domain = &self.domain;
        let state: Option<&[u8]> = if all { None } else { self.sleep.as_ref().map(|s| &s.state[..]) };
        let g = &mut self.grains;
        let (pos, vel, omega) = (&g.pos, &g.vel, &g.omega);
        let PairList { pairs, history, load_j, row_start, .. } = &mut self.pairs;
        let n = pos.len();
        // Split the per-pair arrays at block boundaries of the rows.
        let mut blocks = Vec::with_capacity(n.div_ceil(ROW_BLOCK));
        let (mut h_rest, mut l_rest) = (&mut history[..], &mut load_j[..]);
        let mut forces = g.force.chunks_mut(ROW_BLOCK).zip(g.torque.chunks_mut(ROW_BLOCK));
        for b in 0..n.div_ceil(ROW_BLOCK) {
            let (lo, hi) = (b * ROW_BLOCK, ((b + 1) * ROW_BLOCK).min(n));
            let len = (row_start[hi] - row_start[lo]) as usize;
            let (h, hr) = std::mem::take(&mut h_rest).split_at_mut(len);
            let (l, lr) = std::mem::take(&mut l_rest).split_at_mut(len);
            (h_rest, l_rest) = (hr, lr);
            let (f, t) = forces.next().expect("one force chunk per block");
            blocks.push((lo, h, l, f, t));
        }
        let pairs = &pairs[..];
        let row_start = &row_start[..];
        // Each block sums its pairs' energies in row order; blocks are then summed in order, so
        // the totals do not depend on the thread count.
        let per_block: Vec<StepEnergy> = blocks
            .into_par_iter()
            .map(|(lo, h, l, f, t)| {
                let base = row_start[lo] as usize;
                let block_pairs = &pairs[base..base + h.len()];
                let mut sum = StepEnergy::default();
                // One flat loop over the block's pairs (rows are 0–6 pairs long: a loop per row
                // mispredicts its exit about once per grain). The i side is summed into the
                // block's own force slots in row order, exactly as a per-row sum would be.
                // Zeroed as plain f64 memory: a memset, where filling with Vec3::zeros() compiled
                // to one scalar store per component (~3 % of a step, perf 2026-12-14).
                bytemuck::cast_slice_mut::<Vec3, f64>(f).fill(0.0);
                bytemuck::cast_slice_mut::<Vec3, f64>(t).fill(0.0);
                let contact_sq = law.contact_distance_sq_m2();
                // Steady contacts (touching now and at the last evaluation) go through the SIMD
                // batch kernel, bit-identical to `evaluate` (contact::batch); the batch is flushed
                // before any other pair adds a load, so every grain's sum keeps its row order.
                let batched = law.tangential;
                let mut batch = Batched::default();
                for (slot, pair) in block_pairs.iter().enumerate() {
                    let (i, j) = (pair.i as usize, pair.j as usize);
                    if let Some(s) = state {
                        if s[i] == sleep::ASLEEP && s[j] == sleep::ASLEEP {
                            continue;
                        }
                    }
                    sum.evaluated_pairs += 1;
                    let r = PairList::separation(pos, pair, domain);
                    let touching = r.norm_squared() < contact_sq;
                    // Most listed pairs do not touch and had no contact: nothing to evaluate
                    // (the same test `evaluate` starts with, made before the velocities load).
                    if !touching && h[slot].contact_radius_m == 0.0 {
                        l[slot] = JLoad::default();
                        continue;
                    }
                    if batched && touching && h[slot].contact_radius_m != 0.0 {
                        batch.push(slot, i - lo, r, vel[i] - vel[j], omega[i], omega[j], &h[slot]);
                        if batch.full() {
                            batch.flush::<TRACK>(law, dt_s, f, t, l, h, &mut sum);
                        }
                        continue;
                    }
                    batch.flush::<TRACK>(law, dt_s, f, t, l, h, &mut sum);
                    let mut e = PairEnergy::default();
                    match law.evaluate::<TRACK>(r, vel[i] - vel[j], omega[i], omega[j], dt_s, &mut h[slot], &mut e) {
                        Some(load) => {
                            f[i - lo] += load.force_i;
                            t[i - lo] += load.torque_i;
                            l[slot] = JLoad { force_n: -load.force_i, torque_n_m: load.torque_j };
                        }
                        None => l[slot] = JLoad::default(),
                    }
                    if TRACK {
                        sum.add_pair(&e);
                    }
                }
                batch.flush::<TRACK>(law, dt_s, f, t, l, h, &mut sum);
                sum
            })
            .collect();
        let mut total = StepEnergy::default();
        for b in &per_block {
            total.add(b);
        }
        total
    }

    /// Adds the j side of every pair onto its grain (in j-incidence order), the external loads
    /// and drag; optionally applies the second half kick in the same pass. With sleeping grains,
    /// resting grains are skipped, and a halo grain whose net load exceeds the wake threshold
    /// wakes here and receives this step's half kick (see [`crate::sleep`]).
    fn gather_j(&mut self, kick: bool) {
        /// Marks a halo grain that woke in this pass, until [`Self::gather_j`] spreads the halo.
        const WOKEN: u8 = 3;
        let PairList { load_j, j_start, j_pairs, .. } = &self.pairs;
        let (hm, hi) = (self.half_dt_over_mass, self.half_dt_over_inertia);
        let (ext_f, ext_t) = (&self.external_force, &self.external_torque);
        // Drag coefficients m/τ_d and I/τ_d (zero without drag).
        let (drag_f, drag_t) = match self.drag_time_s {
            Some(tau) => (self.material.grain_mass_kg() / tau, self.material.moment_of_inertia_kg_m2() / tau),
            None => (0.0, 0.0),
        };
        let g = &mut self.grains;
        // External loads and drag, after the contact loads.
        let extra = |k: usize, f: &mut Vec3, t: &mut Vec3, v: &Vec3, w: &Vec3| {
            if !ext_f.is_empty() {
                *f += ext_f[k];
            }
            if !ext_t.is_empty() {
                *t += ext_t[k];
            }
            if drag_f != 0.0 {
                *f -= *v * drag_f;
                *t -= *w * drag_t;
            }
        };
        let sum = |k: usize, f: &mut Vec3, t: &mut Vec3, v: &Vec3, w: &Vec3| {
            for &p in &j_pairs[j_start[k] as usize..j_start[k + 1] as usize] {
                let l: &JLoad = &load_j[p as usize];
                *f += l.force_n;
                *t += l.torque_n_m;
            }
            extra(k, f, t, v, w);
        };
        let Some(sl) = self.sleep.as_mut() else {
            // Every grain awake: per block of grains, one flat pass over the block's j-incidence
            // entries (sorted by grain, so each grain's loads are added in the same order as a
            // per-grain loop would, without its mispredicted exit), then the external loads,
            // drag and kick per grain.
            let j_of = &self.pairs.j_of;
            let blocks = g.force.par_chunks_mut(ROW_BLOCK).zip(g.torque.par_chunks_mut(ROW_BLOCK));
            let blocks = blocks.zip(g.vel.par_chunks_mut(ROW_BLOCK).zip(g.omega.par_chunks_mut(ROW_BLOCK)));
            blocks.enumerate().for_each(|(b, ((f, t), (v, w)))| {
                let lo = b * ROW_BLOCK;
                let entries = j_start[lo] as usize..j_start[lo + f.len()] as usize;
                for (&p, &j) in j_pairs[entries.clone()].iter().zip(&j_of[entries]) {
                    let (k, l) = (j as usize - lo, &load_j[p as usize]);
                    f[k] += l.force_n;
                    t[k] += l.torque_n_m;
                }
                for (local, ((f, t), (v, w))) in f.iter_mut().zip(t.iter_mut()).zip(v.iter_mut().zip(w.iter_mut())).enumerate() {
                    extra(lo + local, f, t, v, w);
                    if kick {
                        integrate::kick(v, w, f, t, hm, hi);
                    }
                }
            });
            return;
        };
        let grains = g.force.par_iter_mut().zip(g.torque.par_iter_mut()).zip(g.vel.par_iter_mut().zip(g.omega.par_iter_mut()));
        let (wake_f_sq, wake_t_sq) = (sl.wake_force_n * sl.wake_force_n, sl.wake_torque_n_m * sl.wake_torque_n_m);
        let woke = grains
            .zip(sl.state.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_PARALLEL_LEN)
            .map(|(k, (((f, t), (v, w)), s))| {
                if *s == sleep::ASLEEP {
                    return 0usize;
                }
                sum(k, f, t, v, w);
                if *s == sleep::HALO {
                    if !(kick && (f.norm_squared() > wake_f_sq || t.norm_squared() > wake_t_sq)) {
                        return 0;
                    }
                    *s = WOKEN;
                }
                if kick {
                    integrate::kick(v, w, f, t, hm, hi);
                }
                (*s == WOKEN) as usize
            })
            .sum::<usize>();
        if woke > 0 {
            for k in 0..sl.state.len() {
                if sl.state[k] == WOKEN {
                    sl.state[k] = sleep::AWAKE;
                    sl.quiet[k] = 0;
                    sl.wakes += 1;
                    sl.spread_halo(k, &self.pairs);
                }
            }
        }
    }

    /// Starts accumulating the energy ledger (dissipation and non-conservative work) from now on.
    /// Costs about one extra pass over the pairs per step.
    pub fn track_energy(&mut self) {
        if self.ledger.is_none() {
            self.ledger = Some(EnergyLedger::default());
        }
    }

    /// Re-evaluates the current forces without advancing the springs (after external loads or
    /// state were changed by hand).
    pub fn refresh_forces(&mut self) {
        self.compute_forces(0.0);
    }

    /// Heap memory of the simulation state (bytes): grains, pair list with its buffers, sleep
    /// state, external loads. Issue 7's goal is under 1 KiB per grain.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let g = &self.grains;
        let grains = g.id.capacity() * size_of::<u64>()
            + g.kind.capacity()
            + (g.pos.capacity() + g.vel.capacity() + g.omega.capacity() + g.force.capacity() + g.torque.capacity()) * size_of::<Vec3>();
        let sleep = self.sleep.as_ref().map_or(0, |s| s.state.capacity() + s.quiet.capacity() * 2 + s.check_pos.capacity() * size_of::<Vec3>());
        grains + self.pairs.heap_bytes() + self.wrap.heap_bytes() + sleep + (self.external_force.capacity() + self.external_torque.capacity()) * size_of::<Vec3>()
    }

    /// Simulated time since step 0 (s).
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.settings.dt_s
    }

    /// Total energy split into its parts, evaluated at the current (integer-step) state.
    /// Costs one extra pass over the pairs; for diagnostics, not for every step.
    pub fn energy(&mut self) -> EnergyParts {
        // Re-evaluate the loads with Δt = 0 so the springs do not advance; restore what the
        // evaluation overwrites.
        let saved = (self.pairs.history.clone(), self.pairs.load_j.clone(), self.grains.force.clone(), self.grains.torque.clone());
        let saved_large = self.large_grain.as_ref().map(|l| l.pairs.clone());
        let sums = self.all_pairs::<true>(0.0, true);
        (self.pairs.history, self.pairs.load_j, self.grains.force, self.grains.torque) = saved;
        if let (Some(large), Some(pairs)) = (self.large_grain.as_mut(), saved_large) {
            large.pairs = pairs;
        }
        let mass = self.material.grain_mass_kg();
        let inertia = self.material.moment_of_inertia_kg_m2();
        let (extra_t, extra_r) = self.large_grain.as_ref().map_or((0.0, 0.0), |l| l.extra_kinetic_j(&self.grains.vel, &self.grains.omega, mass, inertia));
        EnergyParts {
            translational_j: self.grains.translational_energy_j(mass) + extra_t,
            rotational_j: self.grains.rotational_energy_j(inertia) + extra_r,
            normal_potential_j: sums.normal_potential_j,
            spring_potential_j: sums.spring_potential_j,
        }
    }
}

/// Kinetic and potential energy of the system (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyParts {
    /// ½ m Σ v².
    pub translational_j: f64,
    /// ½ I Σ ω².
    pub rotational_j: f64,
    /// Σ over contacts of (2/5) k_H δ^{5/2} − f_adh δ.
    pub normal_potential_j: f64,
    /// Σ over contacts of the tangential spring energies.
    pub spring_potential_j: f64,
}

impl EnergyParts {
    /// The sum of all parts.
    pub fn total_j(&self) -> f64 {
        self.translational_j + self.rotational_j + self.normal_potential_j + self.spring_potential_j
    }
}

/// Energy that left (or entered) the mechanical energy since tracking began (J).
///
/// Closure of the budget: `EnergyParts::total_j() + ledger.lost_j()` is constant up to the
/// integrator's error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Dissipated by normal viscoelastic damping ([P Eq. 1]).
    pub damping_j: f64,
    /// Dissipated by sliding yield ([P Eq. 3]).
    pub sliding_yield_j: f64,
    /// Dissipated by rolling yield ([P Eq. 4]).
    pub rolling_yield_j: f64,
    /// Dissipated by twisting yield ([P Eq. 5]).
    pub twisting_yield_j: f64,
    /// Spring energy erased with the history of broken contacts.
    pub break_loss_j: f64,
    /// Work done on the springs by stiffness changes at fixed displacement (enters the springs).
    pub stiffness_work_j: f64,
    /// Kinetic energy of grains put to rest by the sleep checks ([`crate::sleep`]).
    #[serde(default)]
    pub sleep_removed_j: f64,
}

impl EnergyLedger {
    /// Net energy removed from the mechanical energy (J).
    pub fn lost_j(&self) -> f64 {
        self.damping_j + self.sliding_yield_j + self.rolling_yield_j + self.twisting_yield_j + self.break_loss_j
            + self.sleep_removed_j
            - self.stiffness_work_j
    }

    fn add(&mut self, o: &EnergyLedger) {
        self.damping_j += o.damping_j;
        self.sliding_yield_j += o.sliding_yield_j;
        self.rolling_yield_j += o.rolling_yield_j;
        self.twisting_yield_j += o.twisting_yield_j;
        self.break_loss_j += o.break_loss_j;
        self.stiffness_work_j += o.stiffness_work_j;
        self.sleep_removed_j += o.sleep_removed_j;
    }
}

/// A [`ContactBatch`] being filled with the steady contacts of one block, with the pair slot
/// and the block-local grain i of each lane.
#[derive(Default)]
struct Batched {
    lanes: ContactBatch,
    slot: [usize; LANES],
    local_i: [usize; LANES],
}

impl Batched {
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn push(&mut self, slot: usize, local_i: usize, r: Vec3, v: Vec3, omega_i: Vec3, omega_j: Vec3, h: &ContactHistory) {
        let k = self.lanes.len;
        self.lanes.set_lane(k, r, v, omega_i, omega_j, h);
        self.slot[k] = slot;
        self.local_i[k] = local_i;
        self.lanes.len += 1;
    }

    #[inline]
    fn full(&self) -> bool {
        self.lanes.len == LANES
    }

    /// Evaluates the filled lanes and adds their loads (and energy terms) in lane (= row) order.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn flush<const TRACK: bool>(
        &mut self,
        law: &ContactLaw,
        dt_s: f64,
        f: &mut [Vec3],
        t: &mut [Vec3],
        l: &mut [JLoad],
        h: &mut [ContactHistory],
        sum: &mut StepEnergy,
    ) {
        let n = self.lanes.len;
        if n == 0 {
            return;
        }
        law.evaluate_batch::<TRACK>(&mut self.lanes, dt_s);
        for k in 0..n {
            let (slot, i) = (self.slot[k], self.local_i[k]);
            let (force_i, torque_i, torque_j) = self.lanes.loads(k);
            f[i] += force_i;
            t[i] += torque_i;
            l[slot] = JLoad { force_n: -force_i, torque_n_m: torque_j };
            h[slot] = self.lanes.history(k);
            if TRACK {
                sum.add_pair(&self.lanes.energy.lane(k));
            }
        }
        self.lanes.len = 0;
    }
}

/// Energy sums of one pass over the pairs: the step's ledger terms and the potentials.
#[derive(Clone, Copy, Debug, Default)]
struct StepEnergy {
    ledger: EnergyLedger,
    normal_potential_j: f64,
    spring_potential_j: f64,
    /// Pairs evaluated (a work count, not an energy).
    evaluated_pairs: u64,
}

impl StepEnergy {
    #[inline]
    fn add_pair(&mut self, e: &PairEnergy) {
        self.ledger.damping_j += e.damping_work_j;
        self.ledger.sliding_yield_j += e.yield_dissipation_j[0];
        self.ledger.rolling_yield_j += e.yield_dissipation_j[1];
        self.ledger.twisting_yield_j += e.yield_dissipation_j[2];
        self.ledger.break_loss_j += e.break_loss_j;
        self.ledger.stiffness_work_j += e.stiffness_work_j;
        self.normal_potential_j += e.normal_potential_j;
        self.spring_potential_j += e.spring_potential_j;
    }

    fn add(&mut self, o: &StepEnergy) {
        self.ledger.add(&o.ledger);
        self.normal_potential_j += o.normal_potential_j;
        self.spring_potential_j += o.spring_potential_j;
        self.evaluated_pairs += o.evaluated_pairs;
    }
}

