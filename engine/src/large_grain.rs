//! One grain larger than the others: the monomer projectile of radius 3R of the earlier study
//! the paper compares with (RBU12b; [P §3.3, §4.2]; physics.md §10 #40).
//!
//! The bed's kernels assume equal spheres (the SIMD batch, the cell grid sized for 2R, one mass
//! for the kick), and they stay as they are: the large grain also sits in the pair list as an
//! ordinary grain, where it never touches anyone (its centre is R_L + R > 2R from any grain it
//! touches, so the equal-sphere law sees no overlap), while its real contacts are kept here:
//! - its pair list: every grain j within R_L + R + h_L + h_j, searched over all grains whenever
//!   the main list is updated (the main list's skins h bound every grain's motion until the next
//!   update, so the list stays complete in between); histories carried over by j;
//! - its loads, from the law between unequal spheres ([`ContactLaw::for_radii`]), added after the
//!   row pass in j order (fixed, so results do not depend on the thread count);
//! - its mass and moment of inertia: the kicks use the bed grain's, and the large grain's
//!   velocity, spin and position are redone from the saved ones with its own
//!   ([`LargeGrain::save`], [`LargeGrain::redo_kick`]).

use serde::{Deserialize, Serialize};

use crate::contact::{ContactHistory, ContactLaw, ContactOptions, PairEnergy, Vec3};
use crate::domain::Domain;
use crate::error::ParamError;
use crate::grains::Grains;
use crate::material::Material;

/// A contact candidate of the large grain: grain j and the contact's history.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LargePair {
    /// The other grain.
    pub j: u32,
    /// Its contact history (zeros while not touching).
    pub history: ContactHistory,
}

/// The large grain, its law and its contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct LargeGrain {
    /// Its index among the grains.
    pub index: usize,
    /// Its radius R_L (m).
    pub radius_m: f64,
    /// Its mass (4/3)π R_L³ ρ (kg).
    pub mass_kg: f64,
    /// Its moment of inertia (2/5) m_L R_L² (kg m²).
    pub inertia_kg_m2: f64,
    /// The law between it (i) and a bed grain (j).
    pub law: ContactLaw,
    /// Its candidates, sorted by j.
    pub pairs: Vec<LargePair>,
    /// Its velocity, spin and position before the last kick (see [`Self::redo_kick`]).
    saved: Option<(Vec3, Vec3, Vec3)>,
}

impl LargeGrain {
    /// Grain `index` made a sphere of `radius_m` of the bed's material.
    pub fn new(index: usize, radius_m: f64, material: &Material, options: &ContactOptions) -> Result<Self, ParamError> {
        if !(radius_m.is_finite() && radius_m > material.grain_radius_m) {
            return Err(ParamError::new("large_grain_radius_m", format!("must exceed the grain radius {:e} m, got {radius_m:e}", material.grain_radius_m)));
        }
        let mass_kg = 4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3) * material.density_kg_m3;
        Ok(Self {
            index,
            radius_m,
            mass_kg,
            inertia_kg_m2: 0.4 * mass_kg * radius_m * radius_m,
            law: ContactLaw::for_radii(material, options, radius_m, material.grain_radius_m)?,
            pairs: Vec::new(),
            saved: None,
        })
    }

    /// Lists every grain within R_L + R + h_L + h_j of the large grain (`half_skin_m`: the main
    /// list's half-skins of this update), keeping the histories of those already listed.
    pub fn rebuild_pairs(&mut self, pos: &[Vec3], half_skin_m: &[f64], domain: &Domain) {
        let (me, x) = (self.index, pos[self.index]);
        let reach = self.law.contact_distance_m() + half_skin_m[me];
        let old = std::mem::take(&mut self.pairs);
        let mut old = old.into_iter().peekable();
        for (j, (p, h)) in pos.iter().zip(half_skin_m).enumerate() {
            if j == me {
                continue;
            }
            let cutoff = reach + h;
            if domain.separation(&x, p).norm_squared() >= cutoff * cutoff {
                continue;
            }
            while old.peek().is_some_and(|o| (o.j as usize) < j) {
                old.next();
            }
            let history = match old.peek() {
                Some(o) if o.j as usize == j => o.history,
                _ => ContactHistory::ZERO,
            };
            self.pairs.push(LargePair { j: j as u32, history });
        }
    }

    /// Adds the loads of its contacts onto both grains of each (in j order), advancing the
    /// springs over `dt_s`; with `TRACK`, hands each pair's energy terms to `energy`, in that order.
    pub fn add_loads<const TRACK: bool>(&mut self, grains: &mut Grains, domain: &Domain, dt_s: f64, mut energy: impl FnMut(&PairEnergy)) {
        let Grains { pos, vel, omega, force, torque, .. } = grains;
        let me = self.index;
        for pair in &mut self.pairs {
            let j = pair.j as usize;
            let r = domain.separation(&pos[me], &pos[j]);
            let mut e = PairEnergy::default();
            if let Some(load) = self.law.evaluate::<TRACK>(r, vel[me] - vel[j], omega[me], omega[j], dt_s, &mut pair.history, &mut e) {
                force[me] += load.force_i;
                torque[me] += load.torque_i;
                force[j] -= load.force_i;
                torque[j] += load.torque_j;
            }
            if TRACK {
                energy(&e);
            }
        }
    }

    /// Remembers its velocity, spin and position before a kick by the bed's mass.
    pub fn save(&mut self, grains: &Grains) {
        let k = self.index;
        self.saved = Some((grains.vel[k], grains.omega[k], grains.pos[k]));
    }

    /// Redoes the half kick (and, with `drift_dt_s`, the drift) since [`Self::save`] with its own
    /// mass and moment of inertia: v = v₀ + F Δt/2m_L, ω = ω₀ + τ Δt/2I_L, x = x₀ + v Δt
    /// (velocity Verlet, LAMMPS `nve/sphere`, as [`crate::integrate`]).
    pub fn redo_kick(&mut self, grains: &mut Grains, dt_s: f64, drift_dt_s: Option<f64>) {
        let Some((v0, w0, x0)) = self.saved.take() else { return };
        let (k, g) = (self.index, grains);
        g.vel[k] = v0 + g.force[k] * (0.5 * dt_s / self.mass_kg);
        g.omega[k] = w0 + g.torque[k] * (0.5 * dt_s / self.inertia_kg_m2);
        if let Some(drift) = drift_dt_s {
            g.pos[k] = x0 + g.vel[k] * drift;
        }
    }

    /// Kinetic energy it has beyond what the bed grain's mass and inertia count for it (J).
    pub fn extra_kinetic_j(&self, vel: &[Vec3], omega: &[Vec3], grain_mass_kg: f64, grain_inertia_kg_m2: f64) -> (f64, f64) {
        let k = self.index;
        (0.5 * (self.mass_kg - grain_mass_kg) * vel[k].norm_squared(), 0.5 * (self.inertia_kg_m2 - grain_inertia_kg_m2) * omega[k].norm_squared())
    }
}
