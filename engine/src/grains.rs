//! Struct-of-arrays grain store. All grains share one [`crate::Material`] (monodisperse).

use serde::{Deserialize, Serialize};

use crate::contact::Vec3;

/// Kind of a grain, the `type` column of the dumps (interfaces.md).
pub mod kind {
    /// A target grain.
    pub const TARGET: u8 = 1;
    /// A projectile grain.
    pub const PROJECTILE: u8 = 2;
}

/// Per-grain state. Index order is the storage order (chosen for memory locality); `id` is the
/// stable identity written to dumps.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Grains {
    /// Stable identity (1-based in dumps).
    pub id: Vec<u64>,
    /// [`kind::TARGET`] or [`kind::PROJECTILE`].
    pub kind: Vec<u8>,
    /// Centre position (m).
    pub pos: Vec<Vec3>,
    /// Velocity (m/s).
    pub vel: Vec<Vec3>,
    /// Angular velocity (rad/s).
    pub omega: Vec<Vec3>,
    /// Force of the last evaluation (N).
    pub force: Vec<Vec3>,
    /// Torque of the last evaluation (N m).
    pub torque: Vec<Vec3>,
}

impl Grains {
    /// Number of grains.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no grains.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Appends a grain at rest-force.
    pub fn push(&mut self, id: u64, kind: u8, pos: Vec3, vel: Vec3, omega: Vec3) {
        self.id.push(id);
        self.kind.push(kind);
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(omega);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
    }

    /// Reorders all arrays: new index k holds old index `order[k]`.
    pub fn permute(&mut self, order: &[usize]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            let old = std::mem::take(v);
            *v = order.iter().map(|&k| old[k]).collect();
        }
        apply(&mut self.id, order);
        apply(&mut self.kind, order);
        apply(&mut self.pos, order);
        apply(&mut self.vel, order);
        apply(&mut self.omega, order);
        apply(&mut self.force, order);
        apply(&mut self.torque, order);
    }

    /// Σ v (m/s); times the grain mass gives the linear momentum.
    pub fn velocity_sum(&self) -> Vec3 {
        self.vel.iter().fold(Vec3::zeros(), |a, v| a + v)
    }

    /// Σ (x × v) + (I/m) Σ ω (m²/s); times the grain mass gives the angular momentum about the
    /// origin (use unwrapped positions for periodic systems).
    pub fn angular_momentum_per_mass(&self, inertia_per_mass_m2: f64) -> Vec3 {
        let orbital = self.pos.iter().zip(&self.vel).fold(Vec3::zeros(), |a, (x, v)| a + x.cross(v));
        let spin = self.omega.iter().fold(Vec3::zeros(), |a, w| a + w);
        orbital + spin * inertia_per_mass_m2
    }

    /// Translational kinetic energy (J).
    pub fn translational_energy_j(&self, mass_kg: f64) -> f64 {
        0.5 * mass_kg * self.vel.iter().map(|v| v.norm_squared()).sum::<f64>()
    }

    /// Rotational kinetic energy (J).
    pub fn rotational_energy_j(&self, inertia_kg_m2: f64) -> f64 {
        0.5 * inertia_kg_m2 * self.omega.iter().map(|w| w.norm_squared()).sum::<f64>()
    }
}
