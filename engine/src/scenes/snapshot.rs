//! Conversions between the grain store ([`Grains`] + [`Domain`]) and dump snapshots.

use crate::contact::Vec3;
use crate::domain::Domain;
use crate::error::EngineError;
use crate::grains::Grains;
use crate::io::dump::Snapshot;
use crate::pipeline::Simulation;

/// A snapshot of the grains at `timestep` (box z bounds from the grain extent ± R).
pub fn to_snapshot(grains: &Grains, domain: &Domain, grain_radius_m: f64, timestep: u64) -> Snapshot {
    let (mut z_lo, mut z_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &grains.pos {
        z_lo = z_lo.min(p.z - grain_radius_m);
        z_hi = z_hi.max(p.z + grain_radius_m);
    }
    if grains.is_empty() {
        (z_lo, z_hi) = (0.0, 0.0);
    }
    let arr = |v: &[Vec3]| v.iter().map(|x| [x.x, x.y, x.z]).collect();
    Snapshot {
        timestep,
        box_lo: [0.0, 0.0, z_lo],
        box_hi: [domain.period_x_m, domain.period_y_m, z_hi],
        boundary: ["pp".into(), "pp".into(), "ff".into()],
        id: grains.id.clone(),
        kind: grains.kind.clone(),
        pos: arr(&grains.pos),
        vel: arr(&grains.vel),
        omega: arr(&grains.omega),
        radius: vec![grain_radius_m; grains.len()],
    }
}

/// A snapshot of `grains` (the simulation's own, or a projection of them) that gives the large
/// grain its radius ([`crate::large_grain`]).
pub fn sim_snapshot(sim: &Simulation, grains: &Grains, timestep: u64) -> Snapshot {
    let mut s = to_snapshot(grains, &sim.domain, sim.material.grain_radius_m, timestep);
    if let Some(large) = &sim.large_grain {
        let (k, r) = (large.index, large.radius_m);
        s.radius[k] = r;
        s.box_lo[2] = s.box_lo[2].min(s.pos[k][2] - r);
        s.box_hi[2] = s.box_hi[2].max(s.pos[k][2] + r);
    }
    s
}

/// Grains and box from a snapshot. The box must be periodic in x and y and start at 0 there;
/// all radii must equal the material's (the engine is monodisperse).
pub fn from_snapshot(s: &Snapshot, grain_radius_m: f64, path: &str) -> Result<(Grains, Domain), EngineError> {
    let bad = |reason: String| EngineError::Input { path: path.to_string(), reason };
    if s.id.is_empty() {
        return Err(bad("the snapshot holds no grains".into()));
    }
    if s.box_lo[0] != 0.0 || s.box_lo[1] != 0.0 {
        return Err(bad(format!("box must start at x = y = 0, got ({}, {})", s.box_lo[0], s.box_lo[1])));
    }
    let domain = Domain::square(s.box_hi[0] - s.box_lo[0]).map_err(|e| bad(e.to_string()))?;
    let domain = Domain { period_y_m: s.box_hi[1] - s.box_lo[1], ..domain };
    if let Some(r) = s.radius.iter().find(|&&r| (r / grain_radius_m - 1.0).abs() > 1e-9) {
        return Err(bad(format!("grain radius {r} m differs from the material's {grain_radius_m} m")));
    }
    let mut g = Grains::default();
    let v = |a: &[f64; 3]| Vec3::new(a[0], a[1], a[2]);
    for k in 0..s.id.len() {
        g.push(s.id[k], s.kind[k], v(&s.pos[k]), v(&s.vel[k]), v(&s.omega[k]));
    }
    let mut ids = g.id.clone();
    ids.sort_unstable();
    if ids.windows(2).any(|w| w[0] == w[1]) {
        return Err(bad("duplicate grain ids".into()));
    }
    Ok((g, domain))
}
