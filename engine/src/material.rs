//! Material parameters of the grains and the constants derived from them.
//!
//! Every input is from Planes et al. 2017 §2.1–2.2 ([P]); derived constants follow physics.md §1.
//! Inputs are plain fields with SI units in their names; everything derived is a method, so a
//! changed input can never leave a stale derived value behind.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::error::ParamError;

/// Which formula gives the constant adhesive force `f_adh` (physics.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AdhesionPreset {
    /// [P Eq. 2] as printed: `f_adh = 8 π γ R_red` (2.388e-7 N for silica). Default.
    #[default]
    Eq2,
    /// DMT pull-off `f_adh = 4 π γ R_red` (1.194e-7 N). Reproduces the paper's quoted equilibrium
    /// overlap δ_equ = 3.0 Å, which Eq. 2 does not (physics.md §6, finding 2).
    DmtReduced,
}

impl AdhesionPreset {
    /// The factor `c` in `f_adh = c π γ R_red`.
    pub fn pi_gamma_r_factor(self) -> f64 {
        match self {
            AdhesionPreset::Eq2 => 8.0,
            AdhesionPreset::DmtReduced => 4.0,
        }
    }

    /// Parses the CLI spelling (`eq2`, `dmt-reduced`).
    pub fn parse(s: &str) -> Result<Self, ParamError> {
        match s {
            "eq2" => Ok(Self::Eq2),
            "dmt-reduced" | "dmt_reduced" => Ok(Self::DmtReduced),
            other => Err(ParamError::new("adhesion", format!("unknown preset '{other}' (expected eq2 or dmt-reduced)"))),
        }
    }
}

/// Monodisperse grain material. All grains of a simulation share one material.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Grain radius R (m). [P §2.1]: 0.76 µm.
    pub grain_radius_m: f64,
    /// Young's modulus Y (Pa). [P §2.2]: 54 GPa.
    pub youngs_modulus_pa: f64,
    /// Poisson ratio ν (dimensionless). [P §2.2]: 0.17.
    pub poisson_ratio: f64,
    /// Specific surface energy γ (J/m²). [P §2.2]: 25 mJ/m².
    pub surface_energy_j_m2: f64,
    /// Mass density ρ (kg/m³). [P §2.2]: 2000 kg/m³.
    pub density_kg_m3: f64,
    /// Viscoelastic dissipation constant A (s) of [P Eq. 1]: 0.5 ns.
    pub dissipation_a_s: f64,
    /// Rolling yield distance ξ_yield (m) of [P Eq. 4]: 1 Å.
    pub rolling_yield_distance_m: f64,
    /// Which formula gives the adhesive force.
    pub adhesion: AdhesionPreset,
}

impl Default for Material {
    fn default() -> Self {
        Self::silica()
    }
}

impl Material {
    /// The silica grains of Planes et al. 2017 §2.2, with adhesion by Eq. 2 as printed.
    pub fn silica() -> Self {
        Self {
            grain_radius_m: 0.76e-6,
            youngs_modulus_pa: 54e9,
            poisson_ratio: 0.17,
            surface_energy_j_m2: 25e-3,
            density_kg_m3: 2000.0,
            dissipation_a_s: 0.5e-9,
            rolling_yield_distance_m: 1e-10,
            adhesion: AdhesionPreset::Eq2,
        }
    }

    /// The same material with another adhesion preset.
    pub fn with_adhesion(mut self, adhesion: AdhesionPreset) -> Self {
        self.adhesion = adhesion;
        self
    }

    /// Refuses non-physical values, naming the offending field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("grain_radius_m", self.grain_radius_m)?;
        positive("youngs_modulus_pa", self.youngs_modulus_pa)?;
        positive("density_kg_m3", self.density_kg_m3)?;
        non_negative("surface_energy_j_m2", self.surface_energy_j_m2)?;
        non_negative("dissipation_a_s", self.dissipation_a_s)?;
        positive("rolling_yield_distance_m", self.rolling_yield_distance_m)?;
        // Thermodynamic stability of an isotropic elastic solid: -1 < ν < 1/2.
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(ParamError::new(
                "poisson_ratio",
                format!("{} is outside the physical range (-1, 0.5)", self.poisson_ratio),
            ));
        }
        Ok(())
    }

    /// Reduced radius R_red = R/2 of two equal spheres ([P Eq. 1]).
    pub fn reduced_radius_m(&self) -> f64 {
        0.5 * self.grain_radius_m
    }

    /// Reduced modulus M = Y / [2(1 − ν²)] ([P Eq. 1]).
    pub fn reduced_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 - self.poisson_ratio * self.poisson_ratio))
    }

    /// Shear modulus G = Y / [2(1 + ν)] ([P Eq. 3]).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Mindlin pair shear modulus G* = G / [2(2 − ν)] (physics.md §1; sliding stiffness, §3).
    pub fn pair_shear_modulus_pa(&self) -> f64 {
        self.shear_modulus_pa() / (2.0 * (2.0 - self.poisson_ratio))
    }

    /// Grain volume (4/3)πR³ (m³).
    pub fn grain_volume_m3(&self) -> f64 {
        4.0 / 3.0 * PI * self.grain_radius_m.powi(3)
    }

    /// Grain mass m = (4/3)πR³ρ (kg); 3.68e-15 kg for silica ([P §2.2]).
    pub fn grain_mass_kg(&self) -> f64 {
        self.grain_volume_m3() * self.density_kg_m3
    }

    /// Moment of inertia of a solid sphere, (2/5)mR² (kg m²).
    pub fn moment_of_inertia_kg_m2(&self) -> f64 {
        0.4 * self.grain_mass_kg() * self.grain_radius_m * self.grain_radius_m
    }

    /// Hertz prefactor k_H = (4/3) M √R_red (N m^-3/2), so that f_el = k_H δ^{3/2} ([P Eq. 1]).
    pub fn hertz_prefactor_n_m1_5(&self) -> f64 {
        4.0 / 3.0 * self.reduced_modulus_pa() * self.reduced_radius_m().sqrt()
    }

    /// Constant adhesive force f_adh (N): [P Eq. 2] or the DMT-reduced preset (physics.md §6).
    pub fn adhesion_force_n(&self) -> f64 {
        self.adhesion.pi_gamma_r_factor() * PI * self.surface_energy_j_m2 * self.reduced_radius_m()
    }

    /// Equilibrium overlap δ_eq where k_H δ^{3/2} = f_adh (m); 4.78 Å for Eq. 2 (physics.md §6).
    pub fn equilibrium_overlap_m(&self) -> f64 {
        (self.adhesion_force_n() / self.hertz_prefactor_n_m1_5()).powf(2.0 / 3.0)
    }

    /// Contact radius a = √(R_red δ) (m) at overlap δ ([P §2.2], below Eq. 3).
    pub fn contact_radius_m(&self, overlap_m: f64) -> f64 {
        (self.reduced_radius_m() * overlap_m.max(0.0)).sqrt()
    }

    /// Well depth E_well = f_adh δ_eq − (2/5) k_H δ_eq^{5/2} = (3/5) f_adh δ_eq (J): the work
    /// needed to pull a resting contact apart (physics.md §1, §6). 6.85e-17 J for Eq. 2.
    pub fn well_depth_j(&self) -> f64 {
        0.6 * self.adhesion_force_n() * self.equilibrium_overlap_m()
    }

    /// The paper's E_break = f_adh δ_eq of [P Eq. 6], evaluated self-consistently (J).
    pub fn paper_break_energy_j(&self) -> f64 {
        self.adhesion_force_n() * self.equilibrium_overlap_m()
    }

    /// Rolling yield torque D_r = 2 f_adh ξ_yield (N m) ([P Eq. 4]).
    pub fn rolling_yield_torque_n_m(&self) -> f64 {
        2.0 * self.adhesion_force_n() * self.rolling_yield_distance_m
    }

    /// Sliding yield force f_slide = ½ G π a² (N) ([P Eq. 3]) at contact radius a.
    pub fn sliding_yield_force_n(&self, contact_radius_m: f64) -> f64 {
        0.5 * self.shear_modulus_pa() * PI * contact_radius_m * contact_radius_m
    }

    /// Twisting yield torque D_t = G a³ / (3π) (N m) ([P Eq. 5]) at contact radius a.
    pub fn twisting_yield_torque_n_m(&self, contact_radius_m: f64) -> f64 {
        self.shear_modulus_pa() * contact_radius_m.powi(3) / (3.0 * PI)
    }

    /// Elastic (A = 0) Hertz contact time of a head-on grain–grain collision at relative speed v:
    /// 3.2145 (m_eff/k_H)^{2/5} v^{-1/5} (s), physics.md §4 (Landau–Lifshitz).
    pub fn hertz_contact_time_s(&self, speed_m_s: f64) -> f64 {
        let m_eff = 0.5 * self.grain_mass_kg();
        3.2145 * (m_eff / self.hertz_prefactor_n_m1_5()).powf(0.4) * speed_m_s.abs().max(1e-12).powf(-0.2)
    }

    /// Maximum overlap of an elastic head-on collision at relative speed v:
    /// (5 m_eff v² / 4 k_H)^{2/5} (m), physics.md §4.
    pub fn hertz_max_overlap_m(&self, speed_m_s: f64) -> f64 {
        let m_eff = 0.5 * self.grain_mass_kg();
        (5.0 * m_eff * speed_m_s * speed_m_s / (4.0 * self.hertz_prefactor_n_m1_5())).powf(0.4)
    }

    /// The relative head-on speed at which the elastic Hertz overlap reaches `overlap_m`: the
    /// inverse of [`Self::hertz_max_overlap_m`], v = √(4 k_H δ^{5/2} / (5 m_eff)) (m/s). At the run
    /// guard's 0.3 R this is ≈ 497 m/s for silica (physics.md §4: 0.145 R at 200 m/s).
    pub fn speed_for_hertz_overlap_m_s(&self, overlap_m: f64) -> f64 {
        let m_eff = 0.5 * self.grain_mass_kg();
        (4.0 * self.hertz_prefactor_n_m1_5() * overlap_m.max(0.0).powf(2.5) / (5.0 * m_eff)).sqrt()
    }
}

pub(crate) fn positive(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(name, format!("must be a positive finite number, got {v}")))
    }
}

pub(crate) fn non_negative(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(name, format!("must be a non-negative finite number, got {v}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Every derived constant against the table of physics.md §1 (printed to 3–5 digits).
    #[test]
    fn silica_constants_match_physics_table() {
        let m = Material::silica();
        assert!(rel(m.reduced_modulus_pa(), 2.7804e10) < 1e-4);
        assert!(rel(m.shear_modulus_pa(), 2.3077e10) < 1e-4);
        assert!(rel(m.pair_shear_modulus_pa(), 6.305e9) < 1e-3);
        assert!(rel(m.grain_mass_kg(), 3.6776e-15) < 1e-4);
        assert!(rel(m.moment_of_inertia_kg_m2(), 8.497e-28) < 1e-3);
        assert!(rel(m.hertz_prefactor_n_m1_5(), 2.2852e7) < 1e-4);
        assert!(rel(m.adhesion_force_n(), 2.3876e-7) < 1e-4);
        assert!(rel(m.equilibrium_overlap_m(), 4.779e-10) < 1e-3);
        assert!(rel(m.contact_radius_m(m.equilibrium_overlap_m()), 13.48e-9) < 1e-3);
        assert!(rel(m.rolling_yield_torque_n_m(), 4.775e-17) < 1e-3);
        let a_eq = m.contact_radius_m(m.equilibrium_overlap_m());
        assert!(rel(m.sliding_yield_force_n(a_eq), 6.58e-6) < 2e-3);
        assert!(rel(m.twisting_yield_torque_n_m(a_eq), 5.99e-15) < 2e-3);
        assert!(rel(m.well_depth_j(), 6.85e-17) < 2e-3);
        assert!(rel(m.hertz_contact_time_s(1.0), 4.67e-9) < 2e-3);
        assert!(rel(m.hertz_max_overlap_m(200.0), 110e-9) < 1e-2);
        assert!(rel(m.speed_for_hertz_overlap_m_s(m.hertz_max_overlap_m(200.0)), 200.0) < 1e-12);
    }

    #[test]
    fn dmt_reduced_reproduces_paper_equilibrium_overlap() {
        let m = Material::silica().with_adhesion(AdhesionPreset::DmtReduced);
        assert!(rel(m.adhesion_force_n(), 1.194e-7) < 1e-3);
        // The paper's δ_equ = 3.0 Å, to 0.4 % (physics.md §6).
        assert!(rel(m.equilibrium_overlap_m(), 3.0e-10) < 5e-3);
    }

    #[test]
    fn validation_names_the_field() {
        let mut m = Material::silica();
        m.poisson_ratio = 0.7;
        assert_eq!(m.validate().unwrap_err().field, "poisson_ratio");
        let mut m = Material::silica();
        m.grain_radius_m = f64::NAN;
        assert_eq!(m.validate().unwrap_err().field, "grain_radius_m");
        let mut m = Material::silica();
        m.dissipation_a_s = -1.0;
        assert_eq!(m.validate().unwrap_err().field, "dissipation_a_s");
        assert!(Material::silica().validate().is_ok());
    }
}
