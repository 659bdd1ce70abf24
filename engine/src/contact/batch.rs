//! The contact law for a batch of steady contacts at once, written without branches so that the
//! compiler evaluates the lanes in SIMD registers (issue 2: the pair pass is most of a step).
//!
//! A *steady* contact touches now and touched at the last evaluation (history a > 0): no
//! adhesive crossing correction, no history erasure — the common case by far. Every other pair
//! (forming, breaking, not touching) goes through the scalar [`ContactLaw::evaluate`]. With the
//! energy ledger the lanes also return the per-contact energy terms of `evaluate::<true>`.
//!
//! The lane body performs the same IEEE operations in the same order as `evaluate` (the same
//! nalgebra calls; every `if` there is a select here), so a batch gives bit for bit the result
//! of the scalar kernel, on any instruction set: SSE2, AVX2 and AVX-512 differ only in how many
//! lanes one instruction carries (Rust never fuses a multiply and an add on its own). Tested
//! against `evaluate` in `tests`.

use super::Vec3;
use super::history::ContactHistory;
use super::law::{ContactLaw, LeverArm, PairEnergy};

/// Lanes per batch: one AVX-512 register of f64, two of AVX2.
pub const LANES: usize = 8;

/// Inputs, spring state and outputs of [`LANES`] contacts, one array per component.
#[derive(Clone, Debug, Default)]
pub struct ContactBatch {
    /// Number of filled lanes; the others hold whatever an earlier batch left and are computed
    /// and ignored.
    pub len: usize,
    /// r_ij = x_i − x_j (m).
    pub r: [[f64; LANES]; 3],
    /// v_i − v_j (m/s).
    pub v: [[f64; LANES]; 3],
    /// ω_i (rad/s).
    pub omega_i: [[f64; LANES]; 3],
    /// ω_j (rad/s).
    pub omega_j: [[f64; LANES]; 3],
    /// Sliding spring (m), updated in place.
    pub slide: [[f64; LANES]; 3],
    /// Rolling spring (m), updated in place.
    pub roll: [[f64; LANES]; 3],
    /// Twisting angle (rad), updated in place.
    pub twist: [f64; LANES],
    /// Contact radius a (m), updated in place.
    pub radius: [f64; LANES],
    /// Non-conservative part of f_rep (N), updated in place.
    pub damping: [f64; LANES],
    /// Force on i (N).
    pub force_i: [[f64; LANES]; 3],
    /// Torque on i (N m).
    pub torque_i: [[f64; LANES]; 3],
    /// Torque on j (N m).
    pub torque_j: [[f64; LANES]; 3],
    /// Energy terms of each lane (only with the ledger): the fields of [`PairEnergy`].
    pub energy: LaneEnergy,
}

/// Per-lane [`PairEnergy`] of a steady contact (J).
#[derive(Clone, Debug, Default)]
pub struct LaneEnergy {
    /// See [`PairEnergy::normal_potential_j`].
    pub normal_potential_j: [f64; LANES],
    /// See [`PairEnergy::spring_potential_j`].
    pub spring_potential_j: [f64; LANES],
    /// See [`PairEnergy::damping_work_j`].
    pub damping_work_j: [f64; LANES],
    /// See [`PairEnergy::yield_dissipation_j`]: sliding, rolling, twisting.
    pub yield_dissipation_j: [[f64; LANES]; 3],
    /// See [`PairEnergy::stiffness_work_j`].
    pub stiffness_work_j: [f64; LANES],
}

impl LaneEnergy {
    /// The terms of lane `l` as a [`PairEnergy`].
    #[inline]
    pub fn lane(&self, l: usize) -> PairEnergy {
        PairEnergy {
            normal_potential_j: self.normal_potential_j[l],
            spring_potential_j: self.spring_potential_j[l],
            damping_work_j: self.damping_work_j[l],
            yield_dissipation_j: [self.yield_dissipation_j[0][l], self.yield_dissipation_j[1][l], self.yield_dissipation_j[2][l]],
            stiffness_work_j: self.stiffness_work_j[l],
            break_loss_j: 0.0,
        }
    }
}

impl ContactBatch {
    /// Fills lane `l` with one contact: its separation, relative velocity, spins and history.
    #[inline]
    pub fn set_lane(&mut self, l: usize, r_ij: Vec3, v_ij: Vec3, omega_i: Vec3, omega_j: Vec3, h: &ContactHistory) {
        put(&mut self.r, l, r_ij);
        put(&mut self.v, l, v_ij);
        put(&mut self.omega_i, l, omega_i);
        put(&mut self.omega_j, l, omega_j);
        put(&mut self.slide, l, h.slide_m);
        put(&mut self.roll, l, h.roll_m);
        self.twist[l] = h.twist_rad;
        self.radius[l] = h.contact_radius_m;
        self.damping[l] = h.damping_force_n;
    }

    /// The history of lane `l` (after an evaluation: the updated one).
    #[inline]
    pub fn history(&self, l: usize) -> ContactHistory {
        ContactHistory {
            slide_m: get(&self.slide, l),
            roll_m: get(&self.roll, l),
            twist_rad: self.twist[l],
            contact_radius_m: self.radius[l],
            damping_force_n: self.damping[l],
        }
    }

    /// The loads of lane `l`: force on i, torque on i, torque on j.
    #[inline]
    pub fn loads(&self, l: usize) -> (Vec3, Vec3, Vec3) {
        (get(&self.force_i, l), get(&self.torque_i, l), get(&self.torque_j, l))
    }
}

#[inline(always)]
fn get(a: &[[f64; LANES]; 3], l: usize) -> Vec3 {
    Vec3::new(a[0][l], a[1][l], a[2][l])
}

#[inline(always)]
fn put(a: &mut [[f64; LANES]; 3], l: usize, v: Vec3) {
    a[0][l] = v.x;
    a[1][l] = v.y;
    a[2][l] = v.z;
}

#[inline(always)]
fn select(c: bool, a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(if c { a.x } else { b.x }, if c { a.y } else { b.y }, if c { a.z } else { b.z })
}

/// [`super::history::project_onto_tangent_plane`] without branches.
#[inline(always)]
fn project(spring: Vec3, n: &Vec3) -> Vec3 {
    let along = spring.dot(n);
    let old_sq = spring.norm_squared();
    let c_sq = along * along / old_sq;
    let taylor = 1.0 + c_sq * (0.5 + 0.375 * c_sq);
    let exact = (1.0 - c_sq).sqrt().recip();
    let scale = if c_sq < 1e-6 { taylor } else { exact };
    let projected = (spring - n * along) * scale;
    select(along == 0.0, spring, select(c_sq >= 1.0, Vec3::zeros(), projected))
}

/// [`super::sliding::cap_vector`] without branches: (capped spring, yielded). Its dissipation
/// term is not used by `evaluate` (the ledger takes [`step_energy`]'s), so it is not computed.
#[inline(always)]
fn cap(spring: Vec3, k: f64, limit: f64) -> (Vec3, bool) {
    let s_sq = spring.norm_squared();
    let s_max = limit / k;
    let capped = spring * (s_max / s_sq.sqrt());
    let yielded = s_sq > s_max * s_max;
    (select(yielded, capped, spring), yielded)
}

/// [`super::law::spring_step_energy`] without branches.
#[inline(always)]
fn step_energy(k_old: f64, k_new: f64, s_old: Vec3, s_trial: Vec3, s_new: Vec3, yielded: bool) -> (f64, f64) {
    let work = 0.5 * (k_new - k_old) * s_old.dot(&s_trial);
    let trial_sq = s_trial.norm_squared();
    let ratio = (s_new.norm_squared() / trial_sq).sqrt();
    let lambda = if trial_sq > 0.0 { ratio } else { 1.0 };
    let lost = 0.5 * k_new * (1.0 - lambda) * s_trial.dot(&(s_old + s_trial * lambda));
    let dissipation = if lambda < 1.0 { lost } else { 0.0 };
    (work, if yielded { dissipation } else { 0.0 })
}

/// [`ContactLaw::batch_lanes`] compiled for AVX-512F, AVX2 and the baseline; the fastest the
/// processor has is chosen at run time (all give the same bits: see the module comment).
#[multiversion::multiversion(targets("x86_64+avx512f", "x86_64+avx2"))]
fn lanes_dispatched(law: &ContactLaw, b: &mut ContactBatch, dt_s: f64) {
    law.batch_lanes::<false>(b, dt_s)
}

/// As [`lanes_dispatched`], with the energy terms of the ledger.
#[multiversion::multiversion(targets("x86_64+avx512f", "x86_64+avx2"))]
fn lanes_dispatched_energy(law: &ContactLaw, b: &mut ContactBatch, dt_s: f64) {
    law.batch_lanes::<true>(b, dt_s)
}

impl ContactLaw {
    /// Evaluates every lane of `b` as [`ContactLaw::evaluate::<TRACK_ENERGY>`] would for a
    /// steady contact, with the widest SIMD instruction set of this processor.
    #[inline]
    pub fn evaluate_batch<const TRACK_ENERGY: bool>(&self, b: &mut ContactBatch, dt_s: f64) {
        if TRACK_ENERGY { lanes_dispatched_energy(self, b, dt_s) } else { lanes_dispatched(self, b, dt_s) }
    }

    /// The lane loop; every line mirrors `PairKinematics::new` and `evaluate` (physics.md §2–§3,
    /// [P Eqs. 1–5]; see those for the physics of each step).
    #[inline(always)]
    pub(crate) fn batch_lanes<const TRACK_ENERGY: bool>(&self, b: &mut ContactBatch, dt_s: f64) {
        let contact_distance = 2.0 * self.grain_radius_m;
        let half_distance = self.sliding_lever_arm == LeverArm::HalfDistance;
        let yielding = self.sliding.yielding;
        for l in 0..LANES {
            let r_ij = get(&b.r, l);
            let v_ij = get(&b.v, l);
            let (omega_i, omega_j) = (get(&b.omega_i, l), get(&b.omega_j, l));
            // Geometry (PairKinematics::new).
            let d = r_ij.norm_squared().sqrt();
            let n = r_ij / d;
            let overlap_m = contact_distance - d;
            let lever_m = if half_distance { 0.5 * d } else { self.grain_radius_m };
            let v_n = v_ij.dot(&n);
            let u = v_ij - (omega_i + omega_j).cross(&n) * lever_m;
            let slip_m_s = u - n * u.dot(&n);
            let rel_spin = omega_i - omega_j;
            let rolling_m_s = rel_spin.cross(&n) * (0.5 * self.grain_radius_m);
            let twist_rate_rad_s = rel_spin.dot(&n);
            let approach_rate_m_s = -v_n;
            // Normal: Hertz, damping, adhesion [P Eqs. 1–2].
            let sqrt_overlap = overlap_m.sqrt();
            let elastic_n = self.normal.force_n(overlap_m, sqrt_overlap);
            let damping_n = self.damping.force_n(sqrt_overlap, approach_rate_m_s);
            let repulsion_n = self.damping.repulsion_n(elastic_n, damping_n);
            let mut force_i = n * (repulsion_n - self.adhesion.force_n);
            let a = self.sqrt_reduced_radius * sqrt_overlap;
            let damping_force = repulsion_n - elastic_n;
            let a_prev = b.radius[l];
            if TRACK_ENERGY {
                b.energy.normal_potential_j[l] =
                    self.normal.energy_j(overlap_m, sqrt_overlap) + self.adhesion.energy_j(overlap_m);
                b.energy.damping_work_j[l] = 0.5 * (b.damping[l] + damping_force) * approach_rate_m_s * dt_s;
            }
            b.damping[l] = damping_force;
            b.radius[l] = a;
            // Tangential springs: rotate into the tangent plane, integrate, cap [P Eqs. 3–5].
            let slide_old = project(get(&b.slide, l), &n);
            let roll_old = project(get(&b.roll, l), &n);
            let twist_old = b.twist[l];
            let mut slide = slide_old;
            slide += slip_m_s * dt_s;
            let k_slide = self.sliding.stiffness_per_radius_pa * a;
            let mut slide_yielded = false;
            if yielding {
                (slide, slide_yielded) = cap(slide, k_slide, self.sliding.yield_per_area_pa * a * a);
            }
            let slide_load = -slide * k_slide;
            let mut roll = roll_old;
            roll += rolling_m_s * dt_s;
            let mut roll_yielded = false;
            if self.rolling.yielding {
                (roll, roll_yielded) = cap(roll, self.rolling.stiffness_n, self.rolling.yield_torque_n_m);
            }
            let roll_load = -roll * self.rolling.stiffness_n;
            let mut twist = twist_old + twist_rate_rad_s * dt_s;
            let a3 = a * a * a;
            let k_twist = self.twisting.stiffness_per_volume_pa * a3;
            let limit = self.twisting.yield_per_volume_pa * a3;
            let mut twist_yielded = false;
            if self.twisting.yielding {
                let capped = (limit / k_twist).copysign(twist);
                twist_yielded = k_twist * twist.abs() > limit;
                twist = if twist_yielded { capped } else { twist };
            }
            let twist_load = -k_twist * twist;
            if TRACK_ENERGY {
                let k_slide_of = |a: f64| self.sliding.stiffness_per_radius_pa * a;
                let k_twist_of = |a: f64| self.twisting.stiffness_per_volume_pa * a * a * a;
                let k_roll = self.rolling.stiffness_n * self.rolling.inv_reduced_radius_m;
                let (s_work, s_lost) =
                    step_energy(k_slide_of(a_prev), k_slide_of(a), slide_old, slide_old + slip_m_s * dt_s, slide, slide_yielded);
                let (_, r_lost) = step_energy(k_roll, k_roll, roll_old, roll_old + rolling_m_s * dt_s, roll, roll_yielded);
                let (t_work, t_lost) = step_energy(
                    k_twist_of(a_prev),
                    k_twist_of(a),
                    Vec3::new(twist_old, 0.0, 0.0),
                    Vec3::new(twist_old + twist_rate_rad_s * dt_s, 0.0, 0.0),
                    Vec3::new(twist, 0.0, 0.0),
                    twist_yielded,
                );
                b.energy.stiffness_work_j[l] = s_work + t_work;
                b.energy.yield_dissipation_j[0][l] = s_lost;
                b.energy.yield_dissipation_j[1][l] = r_lost;
                b.energy.yield_dissipation_j[2][l] = t_lost;
                let h = ContactHistory { slide_m: slide, roll_m: roll, twist_rad: twist, contact_radius_m: a, damping_force_n: damping_force };
                b.energy.spring_potential_j[l] = self.spring_energy_j(&h, a);
            }
            // Assembly.
            let sliding_torque = -n.cross(&slide_load) * lever_m;
            let rolling_torque = n.cross(&roll_load);
            let twisting_torque = n * twist_load;
            force_i += slide_load;
            put(&mut b.slide, l, slide);
            put(&mut b.roll, l, roll);
            b.twist[l] = twist;
            put(&mut b.force_i, l, force_i);
            put(&mut b.torque_i, l, sliding_torque + rolling_torque + twisting_torque);
            put(&mut b.torque_j, l, sliding_torque - rolling_torque - twisting_torque);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactHistory, ContactOptions, PairEnergy};
    use crate::material::Material;
    use rand::{Rng, SeedableRng};

    /// Every lane equals the scalar kernel bit for bit, over random steady contacts that
    /// include yielding springs, zero springs and springs with a normal component.
    #[test]
    fn a_batch_is_the_scalar_kernel_bit_for_bit() {
        let m = Material::silica();
        let r = m.grain_radius_m;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for options in [ContactOptions::default(), ContactOptions { sliding_lever_arm: LeverArm::GrainRadius, clamp_repulsion: true, ..ContactOptions::default() }] {
            let law = ContactLaw::new(&m, &options).unwrap();
            for round in 0..200 {
                let mut b = ContactBatch::default();
                let mut scalar = Vec::new();
                fn unit(rng: &mut impl Rng) -> Vec3 {
                    Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5)
                }
                for l in 0..LANES {
                    let dir = unit(&mut rng).normalize();
                    let overlap = 10f64.powf(-10.0 - 2.0 * rng.random::<f64>()) * (1.0 + 40.0 * (round % 3) as f64);
                    let r_ij = dir * (2.0 * r - overlap);
                    let v = unit(&mut rng) * 10f64.powi(rng.random_range(-3..3));
                    let (wi, wj) = (unit(&mut rng) * 1e6, unit(&mut rng) * 1e6);
                    let spring_scale = [0.0, 1e-10, 1e-8][(l + round) % 3];
                    let h = ContactHistory {
                        slide_m: unit(&mut rng) * spring_scale,
                        roll_m: if l % 4 == 0 { Vec3::zeros() } else { unit(&mut rng) * spring_scale },
                        twist_rad: (rng.random::<f64>() - 0.5) * 0.05,
                        contact_radius_m: 1e-8,
                        damping_force_n: (rng.random::<f64>() - 0.5) * 1e-7,
                    };
                    b.set_lane(l, r_ij, v, wi, wj, &h);
                    let mut hs = h;
                    let mut e = PairEnergy::default();
                    let load = law.evaluate::<true>(r_ij, v, wi, wj, 5e-11, &mut hs, &mut e).unwrap();
                    scalar.push((load, hs, e));
                }
                b.len = LANES;
                let (mut plain, mut quiet) = (b.clone(), b.clone());
                law.evaluate_batch::<true>(&mut b, 5e-11);
                law.batch_lanes::<true>(&mut plain, 5e-11);
                law.evaluate_batch::<false>(&mut quiet, 5e-11);
                for (l, (load, hs, e)) in scalar.iter().enumerate() {
                    let bits = |v: Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
                    assert_eq!(bits(get(&b.force_i, l)), bits(load.force_i), "force, lane {l}, round {round}");
                    assert_eq!(bits(get(&b.torque_i, l)), bits(load.torque_i), "torque i, lane {l}");
                    assert_eq!(bits(get(&b.torque_j, l)), bits(load.torque_j), "torque j, lane {l}");
                    assert_eq!(bits(get(&b.slide, l)), bits(hs.slide_m), "slide, lane {l}");
                    assert_eq!(bits(get(&b.roll, l)), bits(hs.roll_m), "roll, lane {l}");
                    assert_eq!(b.twist[l].to_bits(), hs.twist_rad.to_bits());
                    assert_eq!(b.radius[l].to_bits(), hs.contact_radius_m.to_bits());
                    assert_eq!(b.damping[l].to_bits(), hs.damping_force_n.to_bits());
                    // The energy terms, field by field.
                    let eb = b.energy.lane(l);
                    assert_eq!(eb.normal_potential_j.to_bits(), e.normal_potential_j.to_bits(), "normal potential, lane {l}");
                    assert_eq!(eb.spring_potential_j.to_bits(), e.spring_potential_j.to_bits(), "spring potential, lane {l}");
                    assert_eq!(eb.damping_work_j.to_bits(), e.damping_work_j.to_bits(), "damping work, lane {l}");
                    assert_eq!(eb.stiffness_work_j.to_bits(), e.stiffness_work_j.to_bits(), "stiffness work, lane {l}");
                    for m in 0..3 {
                        assert_eq!(eb.yield_dissipation_j[m].to_bits(), e.yield_dissipation_j[m].to_bits(), "yield {m}, lane {l}");
                    }
                    // The dispatched SIMD path equals the portable one; the ledger does not
                    // change the loads.
                    assert_eq!(bits(get(&plain.force_i, l)), bits(get(&b.force_i, l)));
                    assert_eq!(plain.energy.lane(l), eb);
                    assert_eq!(bits(get(&quiet.force_i, l)), bits(get(&b.force_i, l)));
                    assert_eq!(bits(get(&quiet.torque_j, l)), bits(get(&b.torque_j, l)));
                }
            }
        }
    }
}
