//! The composed contact law: the families of this module evaluated in a fixed order.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::adhesion::ConstantAdhesion;
use super::damping::ViscoelasticDamping;
use super::geometry::PairKinematics;
use super::history::{ContactHistory, project_onto_tangent_plane};
use super::normal::HertzElastic;
use super::rolling::RollingSpring;
use super::sliding::MindlinSliding;
use super::twisting::TwistingSpring;
use super::{Vec3, faxpy, fcross, fdot};
use crate::error::ParamError;
use crate::material::Material;

/// Model choices where the sources are silent or ambiguous (physics.md §11). The defaults are
/// the recommended reading of the paper; every alternative is a documented option.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactOptions {
    /// Multiplies A in [P Eq. 1]: 1 = Eq. 1 literally (default); 1.5 = Brilliantov's (3/2)A form
    /// (physics.md §2, §11 #5).
    pub damping_factor: f64,
    /// Clamp f_rep ≥ 0 during fast separation (default off, physics.md §2).
    pub clamp_repulsion: bool,
    /// Multiplies f_slide of [P Eq. 3] (default 1; 1/π² would read Eq. 3 as G a²/(2π), §11 #4).
    pub sliding_yield_factor: f64,
    /// Lever arm of the sliding torque (physics.md §3, §11 #6).
    pub sliding_lever_arm: LeverArm,
    /// Turn off all tangential modes (sliding, rolling, twisting): a purely normal model.
    pub normal_only: bool,
    /// Turn off yielding of all three spring–sliders (elastic springs; conservation tests).
    pub no_yielding: bool,
    /// Correct the misplaced adhesive impulse when a contact forms or breaks inside a step
    /// (default on: removes the first-order energy error of the force step at δ = 0; off
    /// reproduces plain velocity Verlet, i.e. LAMMPS).
    pub adhesion_crossing_correction: bool,
}

impl Default for ContactOptions {
    fn default() -> Self {
        Self {
            damping_factor: 1.0,
            clamp_repulsion: false,
            sliding_yield_factor: 1.0,
            sliding_lever_arm: LeverArm::HalfDistance,
            normal_only: false,
            no_yielding: false,
            adhesion_crossing_correction: true,
        }
    }
}

/// Distance ℓ from each grain centre to the contact point: the lever arm of the sliding torque
/// and of the spin term of the slip velocity u = v_ij − ℓ(ω_i + ω_j) × n.
///
/// physics.md §3 recommends ℓ = R (what RU12's 2012 LAMMPS `gran/hertz/history` most likely did).
/// We default to ℓ = d/2 = R − δ/2 instead (as current LAMMPS `pair granular` does for the
/// torque), for two reasons: both grains then act at the same point, so a contact exerts no net
/// torque and the angular momentum of an isolated cluster is conserved to round-off (with R it
/// changes by δ n × F_s per contact and step); and a rigidly co-rotating pair has exactly zero
/// slip (with R, u_t = −δ Ω × n and its spring creeps). The power of the sliding force then equals
/// the work rate of the spring exactly. ℓ differs between the choices by δ/2: 3e-4 R at the
/// equilibrium overlap, ≤ 7 % at the peak compression of a 200 m/s impact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LeverArm {
    /// R − δ/2: half the centre distance (default; conserves angular momentum exactly).
    HalfDistance,
    /// R: the grain radius (RU12 / `gran/hertz/history`).
    GrainRadius,
}

/// All run-constant coefficients of the contact law between two grains of one material.
///
/// Built once from a validated [`Material`] and [`ContactOptions`]; [`Self::evaluate`] is the
/// per-pair kernel of the force loop. Evaluation order (physics.md §2–§3):
/// geometry → normal (Hertz) → damping → adhesion → sliding → rolling → twisting → assembly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Grain radius R (m); of grain i for a law between unequal spheres ([`Self::for_radii`]).
    pub grain_radius_m: f64,
    /// Radius of grain j (m): R for equal spheres.
    pub radius_j_m: f64,
    /// Reduced radius R_red = R/2 (m); R_i R_j/(R_i + R_j) between unequal spheres.
    pub reduced_radius_m: f64,
    /// √R_red (√m): a = √(R_red δ) = √R_red √δ saves a square root per contact.
    pub sqrt_reduced_radius: f64,
    /// Hertz elasticity.
    pub normal: HertzElastic,
    /// Viscoelastic damping.
    pub damping: ViscoelasticDamping,
    /// Constant adhesion.
    pub adhesion: ConstantAdhesion,
    /// Sliding spring–slider.
    pub sliding: MindlinSliding,
    /// Rolling spring–slider.
    pub rolling: RollingSpring,
    /// Twisting spring–slider.
    pub twisting: TwistingSpring,
    /// Tangential modes on.
    pub tangential: bool,
    /// Correct the adhesive impulse at contact formation and breaking (see `crossing_impulse`).
    pub crossing_correction: bool,
    /// Lever arm of the sliding torque.
    pub sliding_lever_arm: LeverArm,
}

/// Loads produced by one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairLoad {
    /// Force on i (N); the force on j is its negative.
    pub force_i: Vec3,
    /// Torque on i (N m).
    pub torque_i: Vec3,
    /// Torque on j (N m).
    pub torque_j: Vec3,
}

/// Energy diagnostics of one contact in one step (energy budget, physics.md §2–§3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairEnergy {
    /// Conservative normal potential (2/5)k_H δ^{5/2} − f_adh δ (J).
    pub normal_potential_j: f64,
    /// Stored tangential spring energy (sliding + rolling + twisting) (J).
    pub spring_potential_j: f64,
    /// Work dissipated by normal damping in this step (J): ½(f_d,prev + f_d) δ̇ Δt, the
    /// trapezoidal rule that velocity Verlet applies to the force's work along the drift.
    pub damping_work_j: f64,
    /// Energy dissipated by yielding in this step: sliding, rolling, twisting (J).
    pub yield_dissipation_j: [f64; 3],
    /// Work done on the springs by the change of their stiffness with a(δ) at fixed spring
    /// displacement (J). The model is not conservative without it (LAMMPS `mindlin` behaviour,
    /// physics.md §3). See [`spring_step_energy`] for the discrete forms of both terms.
    pub stiffness_work_j: f64,
    /// Spring energy lost when the contact breaks and its history is erased (J).
    pub break_loss_j: f64,
}

impl ContactLaw {
    /// Builds the law, refusing non-physical parameters with an error naming the field.
    pub fn new(material: &Material, options: &ContactOptions) -> Result<Self, ParamError> {
        material.validate()?;
        if !(options.damping_factor.is_finite() && options.damping_factor >= 0.0) {
            return Err(ParamError::new("damping_factor", format!("must be ≥ 0, got {}", options.damping_factor)));
        }
        if !(options.sliding_yield_factor.is_finite() && options.sliding_yield_factor > 0.0) {
            return Err(ParamError::new(
                "sliding_yield_factor",
                format!("must be > 0, got {}", options.sliding_yield_factor),
            ));
        }
        let k_h = material.hertz_prefactor_n_m1_5();
        let f_adh = material.adhesion_force_n();
        let g = material.shear_modulus_pa();
        let yielding = !options.no_yielding;
        Ok(Self {
            grain_radius_m: material.grain_radius_m,
            radius_j_m: material.grain_radius_m,
            reduced_radius_m: material.reduced_radius_m(),
            sqrt_reduced_radius: material.reduced_radius_m().sqrt(),
            normal: HertzElastic { prefactor_n_m1_5: k_h },
            damping: ViscoelasticDamping {
                coefficient: k_h * material.dissipation_a_s * options.damping_factor,
                clamp_repulsion: options.clamp_repulsion,
            },
            adhesion: ConstantAdhesion { force_n: f_adh },
            sliding: MindlinSliding {
                stiffness_per_radius_pa: 8.0 * material.pair_shear_modulus_pa(),
                yield_per_area_pa: 0.5 * g * PI * options.sliding_yield_factor,
                yielding,
            },
            rolling: RollingSpring {
                stiffness_n: 2.0 * f_adh,
                yield_torque_n_m: material.rolling_yield_torque_n_m(),
                inv_reduced_radius_m: 1.0 / material.reduced_radius_m(),
                yielding,
            },
            twisting: TwistingSpring {
                stiffness_per_volume_pa: 16.0 / 3.0 * g,
                yield_per_volume_pa: g / (3.0 * PI),
                yielding,
            },
            tangential: !options.normal_only,
            crossing_correction: options.adhesion_crossing_correction,
            sliding_lever_arm: options.sliding_lever_arm,
        })
    }

    /// The law between a sphere of radius `radius_i_m` and one of `radius_j_m` of the same
    /// material (a monomer projectile of a few grain radii, physics.md §10 #40): every
    /// coefficient of [P Eqs. 1–5] depends on the radii only through R_red = R_i R_j/(R_i + R_j)
    /// (k_H = (4/3) M √R_red, f_adh = 8πγR_red or its preset, k_r = 2 f_adh, a = √(R_red δ)), so
    /// it is the equal-sphere law of a grain of radius 2R_red, with the contact distance R_i + R_j
    /// and one lever arm per side ([`PairKinematics::of_radii`]).
    pub fn for_radii(material: &Material, options: &ContactOptions, radius_i_m: f64, radius_j_m: f64) -> Result<Self, ParamError> {
        crate::material::positive("radius_i_m", radius_i_m)?;
        crate::material::positive("radius_j_m", radius_j_m)?;
        let reduced_radius_m = radius_i_m * radius_j_m / (radius_i_m + radius_j_m);
        let effective = Material { grain_radius_m: 2.0 * reduced_radius_m, ..*material };
        let mut law = Self::new(&effective, options)?;
        law.grain_radius_m = radius_i_m;
        law.radius_j_m = radius_j_m;
        Ok(law)
    }

    /// Whether both grains have the same radius (the SIMD batch and [`PairKinematics::of`]
    /// assume it).
    #[inline]
    pub fn equal_radii(&self) -> bool {
        self.radius_j_m == self.grain_radius_m
    }

    /// Centre distance R_i + R_j below which two grains touch (m): 2R for equal spheres.
    #[inline]
    pub fn contact_distance_m(&self) -> f64 {
        self.grain_radius_m + self.radius_j_m
    }

    /// The pair's kinematics ([`PairKinematics::of`], or [`PairKinematics::of_radii`] between
    /// unequal spheres), or `None` when the grains do not overlap (δ ≤ 0).
    #[inline]
    pub fn kinematics(&self, r_ij: Vec3, v_ij: Vec3, omega_i: Vec3, omega_j: Vec3) -> Option<PairKinematics> {
        if fdot(&r_ij, &r_ij) >= self.contact_distance_sq_m2() {
            return None;
        }
        Some(if self.equal_radii() {
            PairKinematics::of(r_ij, v_ij, omega_i, omega_j, self.grain_radius_m, self.sliding_lever_arm)
        } else {
            PairKinematics::of_radii(r_ij, v_ij, omega_i, omega_j, self.grain_radius_m, self.radius_j_m, self.sliding_lever_arm)
        })
    }

    /// (R_i + R_j)², the squared centre distance below which two grains touch (m²).
    #[inline]
    pub fn contact_distance_sq_m2(&self) -> f64 {
        let contact = self.contact_distance_m();
        contact * contact
    }

    /// The per-pair kernel. `r_ij = x_i − x_j` (minimum image), `v_ij = v_i − v_j`, half-step
    /// velocities and spins. Updates the contact's `history` and returns its loads, or `None` (and
    /// erases the history) when the grains do not overlap (physics.md §5).
    ///
    /// With `TRACK_ENERGY` the energy diagnostics are written to `energy` (compiled out otherwise).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn evaluate<const TRACK_ENERGY: bool>(
        &self,
        r_ij: Vec3,
        v_ij: Vec3,
        omega_i: Vec3,
        omega_j: Vec3,
        dt_s: f64,
        history: &mut ContactHistory,
        energy: &mut PairEnergy,
    ) -> Option<PairLoad> {
        let Some(k) = self.kinematics(r_ij, v_ij, omega_i, omega_j) else {
            // Only a contact that existed has history (a > 0 while δ > 0); skip the write otherwise:
            // most listed pairs are not touching.
            if history.contact_radius_m == 0.0 {
                return None;
            }
            if TRACK_ENERGY {
                // The damping force of the last contact step still does work along this drift.
                let d = r_ij.norm();
                let approach = -v_ij.dot(&r_ij) / d;
                *energy = PairEnergy {
                    break_loss_j: self.spring_energy_j(history, history.contact_radius_m),
                    damping_work_j: 0.5 * history.damping_force_n * approach * dt_s,
                    ..PairEnergy::default()
                };
            }
            *history = ContactHistory::ZERO;
            // The contact broke during the last drift: correct the adhesive impulse.
            return self.crossing_impulse(r_ij, v_ij, dt_s, false).map(|f| PairLoad { force_i: f, ..PairLoad::default() });
        };
        let forming = history.contact_radius_m == 0.0;
        let mut load = if self.tangential { self.steady::<TRACK_ENERGY>(&k, dt_s, history, energy) } else { self.normal_only::<TRACK_ENERGY>(&k, dt_s, history, energy) };
        if forming {
            // A contact that formed during the last drift: correct the adhesive impulse.
            if let Some(f) = self.crossing_impulse(r_ij, v_ij, dt_s, true) {
                load.force_i += f;
            }
        }
        Some(load)
    }

    /// The normal loads [P Eqs. 1–2] of a touching pair: f_rep = k_H √δ (δ + A δ̇), F_n = (f_rep −
    /// f_adh) n, with the damping force and contact radius a = √(R_red δ) ([P §2.2]) recorded in
    /// `history`. (F_n along n, f_rep, f_rep − elastic part, a.)
    #[inline(always)]
    fn normal_step<const TRACK_ENERGY: bool>(&self, k: &PairKinematics, dt_s: f64, history: &mut ContactHistory, energy: &mut PairEnergy) -> f64 {
        let sqrt_overlap = k.overlap_m.sqrt();
        let elastic_n = self.normal.force_n(k.overlap_m, sqrt_overlap);
        let damping_n = self.damping.force_n(sqrt_overlap, k.approach_rate_m_s);
        let repulsion_n = self.damping.repulsion_n(elastic_n, damping_n);
        // The non-conservative part of f_rep (with the clamp, whatever it removed).
        let damping_force = repulsion_n - elastic_n;
        if TRACK_ENERGY {
            energy.normal_potential_j = self.normal.energy_j(k.overlap_m, sqrt_overlap) + self.adhesion.energy_j(k.overlap_m);
            energy.damping_work_j = 0.5 * (history.damping_force_n + damping_force) * k.approach_rate_m_s * dt_s;
        }
        history.damping_force_n = damping_force;
        history.contact_radius_m = self.sqrt_reduced_radius * sqrt_overlap;
        repulsion_n - self.adhesion.force_n
    }

    /// The purely normal model (`normal_only`): [`Self::normal_step`] alone.
    #[inline(always)]
    fn normal_only<const TRACK_ENERGY: bool>(&self, k: &PairKinematics, dt_s: f64, history: &mut ContactHistory, energy: &mut PairEnergy) -> PairLoad {
        let force_n = self.normal_step::<TRACK_ENERGY>(k, dt_s, history, energy);
        PairLoad { force_i: k.n * force_n, ..PairLoad::default() }
    }

    /// The whole law for a touching pair, given its last history (zeros for a contact that formed
    /// during the last drift): normal [P Eqs. 1–2], then the tangential springs rotated into the
    /// tangent plane, integrated and capped (physics.md §3, steps 1–5; [P Eqs. 3–5]), then the
    /// loads on both grains. Without branches: this one source is the scalar kernel and, lane by
    /// lane, the SIMD batch ([`super::batch`]), so both give the same bits by construction.
    #[inline(always)]
    pub(crate) fn steady<const TRACK_ENERGY: bool>(&self, k: &PairKinematics, dt_s: f64, history: &mut ContactHistory, energy: &mut PairEnergy) -> PairLoad {
        let a_prev = history.contact_radius_m;
        let force_n = self.normal_step::<TRACK_ENERGY>(k, dt_s, history, energy);
        let a = history.contact_radius_m;
        let slide_old = project_onto_tangent_plane(history.slide_m, &k.n);
        let roll_old = project_onto_tangent_plane(history.roll_m, &k.n);
        let twist_old = history.twist_rad;
        history.slide_m = slide_old;
        history.roll_m = roll_old;
        let slide = self.sliding.update(&mut history.slide_m, &k.slip_m_s, dt_s, a);
        let roll = self.rolling.update(&mut history.roll_m, &k.rolling_m_s, dt_s);
        let twist = self.twisting.update(&mut history.twist_rad, k.twist_rate_rad_s, dt_s, a);
        if TRACK_ENERGY {
            let k_slide = |a: f64| self.sliding.stiffness_per_radius_pa * a;
            let k_twist = |a: f64| self.twisting.stiffness_per_volume_pa * a * a * a;
            let k_roll = self.rolling.stiffness_n * self.rolling.inv_reduced_radius_m;
            let s = spring_step_energy(k_slide(a_prev), k_slide(a), slide_old, faxpy(&k.slip_m_s, dt_s, &slide_old), slide.lambda, slide.yielded);
            let r = spring_step_energy(k_roll, k_roll, roll_old, faxpy(&k.rolling_m_s, dt_s, &roll_old), roll.lambda, roll.yielded);
            let t = twist_step_energy(k_twist(a_prev), k_twist(a), twist_old, k.twist_rate_rad_s.mul_add(dt_s, twist_old), twist.lambda, twist.yielded);
            energy.stiffness_work_j = s.0 + t.0;
            energy.yield_dissipation_j = [s.1, r.1, t.1];
            energy.spring_potential_j = self.spring_energy_j(history, a);
        }
        // The sliding force acts at the contact point: −ℓ_i n × F_s on i, −ℓ_j n × F_s on j (the
        // same for equal spheres).
        let n_cross_slide = fcross(&k.n, &slide.load);
        let sliding_torque_i = n_cross_slide * (-k.lever_m);
        let sliding_torque_j = n_cross_slide * (-k.lever_j_m);
        let rolling_torque = fcross(&k.n, &roll.load);
        PairLoad {
            force_i: faxpy(&k.n, force_n, &slide.load),
            torque_i: faxpy(&k.n, twist.load, &(sliding_torque_i + rolling_torque)),
            torque_j: faxpy(&k.n, -twist.load, &(sliding_torque_j - rolling_torque)),
        }
    }
}

/// Energy terms of one spring step in the form that makes the discrete budget close: (stiffness
/// work W, yield dissipation D), in J.
///
/// Velocity Verlet moves the grains along the drift with the trapezoidal average of the old
/// and new spring forces, so the grains gain −½(k₀ s₀ + k₁ s₁)·Δs while the spring goes from
/// ½k₀|s₀|² to ½k₁|s₁|², where Δs = s_t − s₀ is the kinematic increment and s₁ = λ s_t the spring
/// after the yield cap (λ ≤ 1). The sum of both changes is exactly
/// W − D with W = ½(k₁ − k₀) s₀·s_t (the stiffness change) and D = ½k₁(1 − λ) s_t·(s₀ + λ s_t)
/// (yielding; → ½k(1 − λ²)|s_t|² for small steps). The continuous forms ½Δk|s|² and
/// ½k(|s_t|² − |s₁|²) differ from these by O(Δt²) per step — a first-order error in the budget.
/// `k` here is the energy stiffness (for rolling k_r/R_red). λ is the cap's own ratio
/// ([`super::sliding::SpringStep::lambda`]), `yielded` whether it acted; without it D = 0.
#[inline(always)]
pub fn spring_step_energy(k_old: f64, k_new: f64, s_old: Vec3, s_trial: Vec3, lambda: f64, yielded: bool) -> (f64, f64) {
    let work = 0.5 * (k_new - k_old) * fdot(&s_old, &s_trial);
    let lost = 0.5 * k_new * (1.0 - lambda) * fdot(&s_trial, &faxpy(&s_trial, lambda, &s_old));
    (work, if yielded && lambda < 1.0 { lost } else { 0.0 })
}

/// [`spring_step_energy`] of the scalar twisting spring.
#[inline(always)]
pub fn twist_step_energy(k_old: f64, k_new: f64, s_old: f64, s_trial: f64, lambda: f64, yielded: bool) -> (f64, f64) {
    let work = 0.5 * (k_new - k_old) * (s_old * s_trial);
    let lost = 0.5 * k_new * (1.0 - lambda) * (s_trial * s_trial.mul_add(lambda, s_old));
    (work, if yielded && lambda < 1.0 { lost } else { 0.0 })
}

impl ContactLaw {
    /// Correction of the adhesive impulse for a contact that formed (`forming`) or broke during
    /// the last drift: the force on i to add for this one step, or `None`.
    ///
    /// Why: the adhesive force steps from −f_adh to 0 at δ = 0, and velocity Verlet applies each
    /// step's force over a window of Δt centred on the step, wherever inside the step the contact
    /// really began or ended. That misplaces an impulse of up to f_adh Δt/2 per crossing and makes
    /// an O(f_adh v Δt) energy error (physics.md §7): at 50 ps, 1 % of the energy of a 1 m/s
    /// collision, and ≈ 2 % of the impact energy over the thousands of crossings of an impact.
    /// The drift is a straight line, so the crossing time is known: with θ the fraction of the
    /// drift spent in contact, the missing (θ > ½) or excess (θ < ½) impulse is f_adh (θ − ½) Δt,
    /// applied now as a one-step force. The remaining error is second order.
    #[inline]
    fn crossing_impulse(&self, r_ij: Vec3, v_ij: Vec3, dt_s: f64, forming: bool) -> Option<Vec3> {
        if !self.crossing_correction || dt_s == 0.0 {
            return None;
        }
        let contact = self.contact_distance_m();
        let d_now = r_ij.norm();
        let d_before = (r_ij - v_ij * dt_s).norm();
        let (overlap_now, overlap_before) = (contact - d_now, contact - d_before);
        let theta = if forming {
            // In contact now, not before.
            if overlap_before > 0.0 {
                return None;
            }
            overlap_now / (overlap_now - overlap_before)
        } else {
            // In contact before, not now.
            if overlap_before <= 0.0 {
                return None;
            }
            overlap_before / (overlap_before - overlap_now)
        };
        Some(r_ij * (-(self.adhesion.force_n * (theta - 0.5)) / d_now))
    }

    /// Stored energy of the three springs at contact radius a (J).
    #[inline]
    pub fn spring_energy_j(&self, history: &ContactHistory, contact_radius_m: f64) -> f64 {
        self.sliding.energy_j(&history.slide_m, contact_radius_m)
            + self.rolling.energy_j(&history.roll_m)
            + self.twisting.energy_j(history.twist_rad, contact_radius_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ContactLaw {
        ContactLaw::new(&Material::silica(), &ContactOptions::default()).unwrap()
    }

    fn eval(law: &ContactLaw, r: Vec3, v: Vec3, wi: Vec3, wj: Vec3, h: &mut ContactHistory) -> Option<PairLoad> {
        law.evaluate::<false>(r, v, wi, wj, 5e-11, h, &mut PairEnergy::default())
    }

    #[test]
    fn resting_contact_at_equilibrium_overlap_is_force_free() {
        let m = Material::silica();
        let l = law();
        let r = Vec3::new(0.0, 0.0, 2.0 * m.grain_radius_m - m.equilibrium_overlap_m());
        let load = eval(&l, r, Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), &mut ContactHistory::ZERO.clone()).unwrap();
        assert!(load.force_i.norm() < 1e-12 * m.adhesion_force_n());
    }

    #[test]
    fn separated_pair_is_not_in_contact() {
        let l = law();
        assert!(l.kinematics(Vec3::new(2.0 * l.grain_radius_m, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), Vec3::zeros()).is_none());
    }

    #[test]
    fn zero_beyond_contact_and_history_erased() {
        let l = ContactLaw { crossing_correction: false, ..law() };
        let mut h = ContactHistory { twist_rad: 1e-3, contact_radius_m: 1e-8, ..ContactHistory::ZERO };
        let r = Vec3::new(2.0 * l.grain_radius_m + 1e-12, 0.0, 0.0);
        assert!(eval(&l, r, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), &mut h).is_none());
        assert!(h.springs_relaxed() && h.contact_radius_m == 0.0);
        // With the crossing correction, a contact that just broke gets one step of corrective
        // force along n, at most f_adh/2, and no torque.
        let mut h = ContactHistory { twist_rad: 1e-3, contact_radius_m: 1e-8, ..ContactHistory::ZERO };
        let load = eval(&law(), r, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), &mut h).unwrap();
        assert!(load.force_i.y == 0.0 && load.force_i.z == 0.0 && load.torque_i == Vec3::zeros());
        assert!(load.force_i.x.abs() <= 0.5 * l.adhesion.force_n);
        assert!(h.springs_relaxed());
    }

    /// A law between spheres of radii 3R and R (physics.md §10 #40): with R_i = R_j it is the
    /// equal-sphere law; an oblique contact with spins conserves angular momentum (one contact
    /// point, ℓ_i + ℓ_j = d); an elastic head-on collision lasts the Hertz time of its R_red and
    /// m_eff (Landau–Lifshitz, physics.md §4) and returns all its energy.
    #[test]
    fn unequal_spheres_meet_at_one_contact_point_and_collide_as_hertz_says() {
        let m = Material::silica();
        let r = m.grain_radius_m;
        let options = ContactOptions::default();
        let equal = ContactLaw::for_radii(&m, &options, r, r).unwrap();
        assert!(equal.equal_radii());
        let (wi, wj, v) = (Vec3::new(1e5, 2e5, -1e5), Vec3::new(-3e5, 0.0, 1e5), Vec3::new(0.3, -0.1, 0.2));
        let dir = Vec3::new(1.2, 0.5, 0.6).normalize();
        let history = ContactHistory { slide_m: Vec3::new(1e-9, -2e-9, 0.5e-9), roll_m: Vec3::new(3e-11, 1e-11, 0.0), twist_rad: 1e-3, contact_radius_m: 1e-8, damping_force_n: 0.0 };
        let a = eval(&law(), dir * (2.0 * r - 3e-9), v, wi, wj, &mut history.clone()).unwrap();
        let b = eval(&equal, dir * (2.0 * r - 3e-9), v, wi, wj, &mut history.clone()).unwrap();
        assert!((a.force_i - b.force_i).norm() <= 1e-12 * a.force_i.norm() && (a.torque_j - b.torque_j).norm() <= 1e-12 * a.torque_j.norm());
        // 3R against R: the total torque about j's centre vanishes to round-off.
        let big = ContactLaw::for_radii(&m, &options, 3.0 * r, r).unwrap();
        assert!(!big.equal_radii() && (big.reduced_radius_m / (0.75 * r) - 1.0).abs() < 1e-15);
        let r_ij = dir * (4.0 * r - 3e-9);
        let load = eval(&big, r_ij, v, wi, wj, &mut history.clone()).unwrap();
        let total = load.torque_i + load.torque_j + r_ij.cross(&load.force_i);
        let scale = load.torque_i.norm() + load.torque_j.norm() + r_ij.norm() * load.force_i.norm();
        assert!(total.norm() <= 1e-14 * scale, "{} vs {}", total.norm(), scale);
        // An elastic head-on collision (no adhesion, no damping) of masses 27m and m.
        let elastic = Material { surface_energy_j_m2: 0.0, dissipation_a_s: 0.0, ..m };
        let law = ContactLaw::for_radii(&elastic, &ContactOptions { normal_only: true, ..options }, 3.0 * r, r).unwrap();
        let (mass_i, mass_j) = (27.0 * elastic.grain_mass_kg(), elastic.grain_mass_kg());
        let m_eff = mass_i * mass_j / (mass_i + mass_j);
        let speed: f64 = 10.0;
        let expected_s = 3.2145 * (m_eff / law.normal.prefactor_n_m1_5).powf(0.4) * speed.powf(-0.2);
        let dt = expected_s / 4000.0;
        let (mut x_i, mut x_j) = (Vec3::new(0.0, 0.0, 4.0 * r), Vec3::zeros());
        let (mut v_i, mut v_j) = (Vec3::new(0.0, 0.0, -speed), Vec3::zeros());
        let mut f = Vec3::zeros();
        let (mut touched, mut steps_in_contact) = (false, 0u32);
        for _ in 0..20_000 {
            v_i += f * (0.5 * dt / mass_i);
            v_j -= f * (0.5 * dt / mass_j);
            x_i += v_i * dt;
            x_j += v_j * dt;
            let mut h = ContactHistory::ZERO;
            f = eval(&law, x_i - x_j, v_i - v_j, Vec3::zeros(), Vec3::zeros(), &mut h).map_or(Vec3::zeros(), |l| l.force_i);
            v_i += f * (0.5 * dt / mass_i);
            v_j -= f * (0.5 * dt / mass_j);
            if f != Vec3::zeros() {
                touched = true;
                steps_in_contact += 1;
            } else if touched {
                break;
            }
        }
        let contact_s = steps_in_contact as f64 * dt;
        assert!((contact_s / expected_s - 1.0).abs() < 2e-3, "contact time {contact_s:e} s, Hertz {expected_s:e} s");
        let cor = (v_i.z - v_j.z) / speed;
        assert!((cor - 1.0).abs() < 1e-4, "elastic COR {cor}");
        let momentum = mass_i * v_i.z + mass_j * v_j.z;
        assert!((momentum / (-mass_i * speed) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn newton_third_law_and_angular_momentum_about_contact() {
        // Arbitrary oblique contact with spins: total torque about the origin must vanish,
        // i.e. τ_i + τ_j + x_i × F_i + x_j × F_j = 0 with x_i − x_j = r.
        let l = law();
        let r = Vec3::new(1.2e-6, 0.5e-6, 0.6e-6);
        let r = r * ((2.0 * l.grain_radius_m - 3e-9) / r.norm());
        let mut h = ContactHistory { slide_m: Vec3::new(1e-9, -2e-9, 0.5e-9), roll_m: Vec3::new(3e-11, 1e-11, 0.0), twist_rad: 1e-3, contact_radius_m: 1e-8, damping_force_n: 0.0 };
        let load =
            eval(&l, r, Vec3::new(0.3, -0.1, 0.2), Vec3::new(1e5, 2e5, -1e5), Vec3::new(-3e5, 0.0, 1e5), &mut h).unwrap();
        let x_i = r * 0.5;
        let x_j = -r * 0.5;
        let total = load.torque_i + load.torque_j + x_i.cross(&load.force_i) + x_j.cross(&(-load.force_i));
        // With the default lever arm d/2 both contact points coincide: zero to round-off.
        let scale = load.torque_i.norm() + load.torque_j.norm() + r.norm() * load.force_i.norm();
        assert!(total.norm() <= 1e-14 * scale, "{} vs {}", total.norm(), scale);
        // With lever arm R a net torque −δ n × F_s of relative size δ/R remains.
        let lr = ContactLaw { sliding_lever_arm: LeverArm::GrainRadius, ..l };
        let load =
            eval(&lr, r, Vec3::new(0.3, -0.1, 0.2), Vec3::new(1e5, 2e5, -1e5), Vec3::new(-3e5, 0.0, 1e5), &mut h).unwrap();
        let total = load.torque_i + load.torque_j + x_i.cross(&load.force_i) + x_j.cross(&(-load.force_i));
        assert!(total.norm() > 1e-6 * scale);
    }
}
