//! The contact law for a batch of steady contacts at once, written without branches so that the
//! compiler evaluates the lanes in SIMD registers (issue 2: the pair pass is most of a step).
//!
//! A *steady* contact touches now and touched at the last evaluation (history a > 0): no
//! adhesive crossing correction, no history erasure — the common case by far. Every other pair
//! (forming, breaking, not touching) goes through the scalar [`ContactLaw::evaluate`]. With the
//! energy ledger the lanes also return the per-contact energy terms of `evaluate::<true>`.
//!
//! The lane body *is* the scalar kernel: [`ContactLaw::steady`], written without branches and
//! inlined into the lane loop, so a batch gives bit for bit the result of `evaluate` on any
//! instruction set: SSE2, AVX2 and AVX-512 differ only in how many lanes one instruction carries,
//! and the kernel's fused multiply-adds are explicit (`mul_add`, exactly rounded everywhere; Rust
//! never fuses on its own). Tested against `evaluate` in `tests`.

use super::Vec3;
use super::history::ContactHistory;
use super::geometry::PairKinematics;
use super::law::{ContactLaw, PairEnergy};

/// Lanes per batch: two AVX-512 registers of f64 (four of AVX2), so that two independent streams
/// of the kernel's long dependency chains (square roots, divisions, the caps) are in flight at
/// once. Measured against 8 lanes on bench-step (results/bench/lanes-2026-12-14.log, alternating,
/// bit-identical): ×1.04 (median of 8 rounds; 1.00–1.07), unchanged with the energy ledger
/// (median of 4 rounds ×1.00); 32 lanes gave no more (×1.06, ×1.02).
pub const LANES: usize = 16;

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

/// [`ContactLaw::batch_lanes`] compiled for AVX-512F, AVX2 and the baseline; the fastest the
/// processor has is chosen at run time (all give the same bits: see the module comment).
#[multiversion::multiversion(targets("x86_64+avx512f", "x86_64+avx2+fma"))]
fn lanes_dispatched(law: &ContactLaw, b: &mut ContactBatch, dt_s: f64) {
    law.batch_lanes::<false>(b, dt_s)
}

/// As [`lanes_dispatched`], with the energy terms of the ledger.
#[multiversion::multiversion(targets("x86_64+avx512f", "x86_64+avx2+fma"))]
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

    /// The lane loop: per lane [`PairKinematics::of`] and [`ContactLaw::steady`], the scalar
    /// kernel itself (inlined, branch-free, so the lanes run in SIMD registers).
    #[inline(always)]
    pub(crate) fn batch_lanes<const TRACK_ENERGY: bool>(&self, b: &mut ContactBatch, dt_s: f64) {
        for l in 0..LANES {
            let k = PairKinematics::of(get(&b.r, l), get(&b.v, l), get(&b.omega_i, l), get(&b.omega_j, l), self.grain_radius_m, self.sliding_lever_arm);
            let mut h = b.history(l);
            let mut e = PairEnergy::default();
            let load = self.steady::<TRACK_ENERGY>(&k, dt_s, &mut h, &mut e);
            put(&mut b.slide, l, h.slide_m);
            put(&mut b.roll, l, h.roll_m);
            b.twist[l] = h.twist_rad;
            b.radius[l] = h.contact_radius_m;
            b.damping[l] = h.damping_force_n;
            put(&mut b.force_i, l, load.force_i);
            put(&mut b.torque_i, l, load.torque_i);
            put(&mut b.torque_j, l, load.torque_j);
            if TRACK_ENERGY {
                b.energy.normal_potential_j[l] = e.normal_potential_j;
                b.energy.spring_potential_j[l] = e.spring_potential_j;
                b.energy.damping_work_j[l] = e.damping_work_j;
                b.energy.stiffness_work_j[l] = e.stiffness_work_j;
                for m in 0..3 {
                    b.energy.yield_dissipation_j[m][l] = e.yield_dissipation_j[m];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactHistory, ContactOptions, LeverArm, PairEnergy};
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
