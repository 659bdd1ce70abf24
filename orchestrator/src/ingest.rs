//! `result.json` (interfaces.md) → the observables stored per job.
//!
//! The whole file is kept in the database as text (new keys of the engine are never lost);
//! the observables the fits and tables use are also stored as columns. Ingesting the same
//! result twice changes nothing but a counter (see `store`), so ingestion is idempotent.

use crate::identity::JobParams;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Why a `result.json` cannot be ingested.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// Not JSON, or not an object.
    #[error("result.json is not a JSON object: {0}")]
    NotJson(String),
    /// A required observable is missing or not a number.
    #[error("result.json lacks the number {0}")]
    Missing(&'static str),
    /// The result is for other parameters than the job's (a stale or foreign run directory).
    #[error("result.json is for another job: {0}")]
    Mismatch(String),
}

/// The observables of one impact (physics.md §9), SI units.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Observables {
    /// Total impact energy ½ N_p m v² (J).
    pub impact_energy_j: f64,
    /// Crater volume V (m³).
    pub volume_m3: f64,
    /// Crater depth d (m).
    pub depth_m: f64,
    /// Crater radius r (m).
    pub radius_m: f64,
    /// d / r.
    pub aspect_ratio: Option<f64>,
    /// (2π/3) r² d (m³).
    pub ellipsoid_volume_m3: Option<f64>,
    /// Ejection yield Y (grains).
    pub ejecta_yield: f64,
    /// Ejected projectile grains.
    pub from_projectile: Option<f64>,
    /// Ejected target grains.
    pub from_target: Option<f64>,
    /// Fitted U of the ejecta energy spectrum of this run (J).
    pub spectrum_u_j: Option<f64>,
    /// Mean depth of origin of ejected target grains (m).
    pub mean_origin_depth_m: Option<f64>,
    /// Σ ejecta energy / impact energy.
    pub energy_fraction: Option<f64>,
    /// Grains in the target.
    pub target_grains: Option<f64>,
    /// Filling factor of the target.
    pub target_filling_factor: Option<f64>,
    /// Mean coordination of the target.
    pub target_mean_coordination: Option<f64>,
    /// Original surface height z_s (m).
    pub surface_z_m: Option<f64>,
    /// Steps simulated.
    pub steps: Option<f64>,
    /// Wall-clock time of the run (s).
    pub wall_s: Option<f64>,
    /// Throughput (particle-steps per second).
    pub particle_steps_per_s: Option<f64>,
    /// Engine version that produced the result.
    pub engine_version: Option<String>,
}

fn num(v: &Value, pointer: &str) -> Option<f64> {
    v.pointer(pointer).and_then(Value::as_f64).filter(|x| x.is_finite())
}

fn required(v: &Value, pointer: &'static str) -> Result<f64, IngestError> {
    num(v, pointer).ok_or(IngestError::Missing(pointer))
}

/// Parses a `result.json`, checks that it belongs to `job`, and extracts the observables.
pub fn parse_result(text: &str, job: &JobParams) -> Result<(Observables, Value), IngestError> {
    let v: Value = serde_json::from_str(text).map_err(|e| IngestError::NotJson(e.to_string()))?;
    if !v.is_object() {
        return Err(IngestError::NotJson("top level is not an object".into()));
    }
    if let Some(np) = v.get("np").and_then(Value::as_u64) {
        if np != u64::from(job.np) {
            return Err(IngestError::Mismatch(format!("np = {np}, the job has {}", job.np)));
        }
    }
    if let Some(speed) = num(&v, "/v_m_s") {
        if (speed - job.v_m_s).abs() > 1e-9 * job.v_m_s.abs().max(1.0) {
            return Err(IngestError::Mismatch(format!("v_m_s = {speed}, the job has {}", job.v_m_s)));
        }
    }
    let volume_m3 = required(&v, "/crater/volume_m3")?;
    let depth_m = required(&v, "/crater/depth_m")?;
    let radius_m = required(&v, "/crater/radius_m")?;
    let ejecta_yield = required(&v, "/ejecta/yield")?;
    let aspect_ratio = num(&v, "/crater/aspect_ratio").or_else(|| (radius_m > 0.0).then(|| depth_m / radius_m));
    let obs = Observables {
        impact_energy_j: num(&v, "/impact_energy_j").unwrap_or_else(|| job.nominal_energy_j()),
        volume_m3,
        depth_m,
        radius_m,
        aspect_ratio,
        ellipsoid_volume_m3: num(&v, "/crater/ellipsoid_volume_m3"),
        ejecta_yield,
        from_projectile: num(&v, "/ejecta/from_projectile"),
        from_target: num(&v, "/ejecta/from_target"),
        spectrum_u_j: num(&v, "/ejecta/spectrum_u_j"),
        mean_origin_depth_m: num(&v, "/ejecta/mean_origin_depth_m"),
        energy_fraction: num(&v, "/ejecta/energy_fraction"),
        target_grains: num(&v, "/target/grains"),
        target_filling_factor: num(&v, "/target/filling_factor"),
        target_mean_coordination: num(&v, "/target/mean_coordination"),
        surface_z_m: num(&v, "/target/surface_z_m"),
        steps: num(&v, "/run/steps"),
        wall_s: num(&v, "/run/wall_s"),
        particle_steps_per_s: num(&v, "/run/particle_steps_per_s"),
        engine_version: v.pointer("/run/engine_version").and_then(Value::as_str).map(str::to_string),
    };
    Ok((obs, v))
}
