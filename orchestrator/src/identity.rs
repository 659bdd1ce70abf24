//! Job and target identities: SHA-256 of canonical parameters and the engine's compat version.
//!
//! The canonical form is compact JSON with a fixed key order (struct declaration order), floats
//! printed by serde_json's shortest round-trip formatting and `-0.0` folded into `0.0`, so equal
//! parameters give equal bytes on every machine and in every run. Everything that can change a
//! trajectory or an observable is in it (target, N_p, v, shift, seed, steps, dt, extra engine
//! arguments, compat version); what cannot (checkpoint interval, thread count — the engine is
//! thread-count deterministic — paths, the study name) is not, so a job done for one study is
//! reused by every other study that contains it.

use crate::spec::{Impact, Spec, TargetSpec};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Canonical parameters of a target (`impact target`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetParams {
    /// Box side (m).
    pub side_m: f64,
    /// Box height (m).
    pub height_m: f64,
    /// Filling factor.
    pub filling: f64,
    /// Construction seed.
    pub seed: u64,
    /// Extra `impact target` arguments.
    pub extra_args: Vec<String>,
}

/// Canonical parameters of one impact (`impact run`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobParams {
    /// The target it runs on.
    pub target: TargetParams,
    /// Projectile size (grains).
    pub np: u32,
    /// Impact speed (m/s).
    pub v_m_s: f64,
    /// Impact-point offset in x (m).
    pub shift_x_m: f64,
    /// Impact-point offset in y (m).
    pub shift_y_m: f64,
    /// Seed of the run.
    pub seed: u64,
    /// Number of steps.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// Extra `impact run` arguments.
    pub extra_args: Vec<String>,
}

#[derive(Serialize)]
struct Canonical<'a, T: Serialize> {
    kind: &'static str,
    compat_version: u32,
    params: &'a T,
}

/// Folds `-0.0` into `0.0` (they print differently but mean the same impact point).
fn fold(x: f64) -> f64 {
    if x == 0.0 { 0.0 } else { x }
}

/// Lower-case hex SHA-256 of `bytes` (the identities, and the spec digest of a sweep).
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

impl TargetParams {
    /// From the study's target section.
    pub fn from_spec(t: &TargetSpec) -> TargetParams {
        TargetParams {
            side_m: fold(t.side_m),
            height_m: fold(t.height_m),
            filling: fold(t.filling),
            seed: t.seed,
            extra_args: t.extra_args.clone(),
        }
    }

    /// The canonical JSON that is hashed.
    pub fn canonical_json(&self, compat_version: u32) -> String {
        let c = Canonical { kind: "impact-target", compat_version, params: self };
        serde_json::to_string(&c).expect("plain data serializes")
    }

    /// The target's identity (64 hex digits).
    pub fn hash(&self, compat_version: u32) -> String {
        sha256_hex(self.canonical_json(compat_version).as_bytes())
    }
}

impl JobParams {
    /// The parameters of one impact of a study.
    pub fn from_impact(spec: &Spec, impact: &Impact) -> JobParams {
        JobParams {
            target: TargetParams::from_spec(&spec.target),
            np: impact.np,
            v_m_s: fold(impact.v_m_s),
            shift_x_m: fold(impact.shift_m[0]),
            shift_y_m: fold(impact.shift_m[1]),
            seed: impact.seed,
            steps: impact.steps,
            dt_s: fold(spec.run.dt_s),
            extra_args: impact.extra_args.clone(),
        }
    }

    /// The canonical JSON that is hashed (also stored in the database).
    pub fn canonical_json(&self, compat_version: u32) -> String {
        let mut p = self.clone();
        for x in [&mut p.v_m_s, &mut p.shift_x_m, &mut p.shift_y_m, &mut p.dt_s] {
            *x = fold(*x);
        }
        let c = Canonical { kind: "impact-run", compat_version, params: &p };
        serde_json::to_string(&c).expect("plain data serializes")
    }

    /// The job's identity (64 hex digits).
    pub fn hash(&self, compat_version: u32) -> String {
        sha256_hex(self.canonical_json(compat_version).as_bytes())
    }

    /// Impact energy ½ N_p m v² (J) with the paper's grain mass 3.68e-15 kg [P §2.2], used
    /// only when a result lacks `impact_energy_j`.
    pub fn nominal_energy_j(&self) -> f64 {
        0.5 * f64::from(self.np) * GRAIN_MASS_KG * self.v_m_s * self.v_m_s
    }
}

/// Mass of one silica grain (kg), R = 0.76 µm, ρ = 2000 kg/m³ [P §2.2; physics.md §10 #3].
pub const GRAIN_MASS_KG: f64 = 3.68e-15;
/// Radius of one grain (m) [P §2.1].
pub const GRAIN_RADIUS_M: f64 = 0.76e-6;

#[derive(Deserialize)]
struct CanonicalOwned<T> {
    compat_version: u32,
    params: T,
}

/// Reads back the canonical JSON of a job (as stored in the database): (compat version, params).
pub fn parse_job_json(json: &str) -> Result<(u32, JobParams), serde_json::Error> {
    let c: CanonicalOwned<JobParams> = serde_json::from_str(json)?;
    Ok((c.compat_version, c.params))
}

/// Reads back the canonical JSON of a target: (compat version, params).
pub fn parse_target_json(json: &str) -> Result<(u32, TargetParams), serde_json::Error> {
    let c: CanonicalOwned<TargetParams> = serde_json::from_str(json)?;
    Ok((c.compat_version, c.params))
}
