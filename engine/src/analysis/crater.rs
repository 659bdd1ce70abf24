//! Crater observables from the initial and final exteriors (physics.md §9, "Crater volume V",
//! "Depth d", "Radius r"; [P §3.2, §3.3]).

use serde::Serialize;

use super::exterior::Exterior;
use super::geometry::Lateral;

/// The `crater` object of result.json (interfaces.md), plus diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Crater {
    /// V = V_solid(t₀) − V_solid(t_end) in the slab `slab_z_m` over the full periodic
    /// cross-section, ejecta removed (m³) [P §3.2]. Solid = the alpha-shape of the grain centres
    /// with the probe radius (OVITO's ConstructSurfaceMesh, reimplemented in [`super::alpha`]).
    pub volume_m3: f64,
    /// d = z_s − min z of the surface grains within a lateral distance max(r, 2R) of the impact
    /// axis, in the final snapshot (m) [P §3.3].
    pub depth_m: f64,
    /// r = (D_x + D_y)/4, the widths of the exterior region containing the axis at height
    /// z_s − 2R (or `AnalysisOptions::radius_depth_m` below z_s) in the planes y = y₀ and x = x₀ (m) [P §3.3].
    pub radius_m: f64,
    /// d / r; `null` when r = 0.
    pub aspect_ratio: Option<f64>,
    /// The ellipsoidal estimate (2π/3) r² d (m³) [P §3.3].
    pub ellipsoid_volume_m3: f64,
    /// D_x: exterior width along x in the plane y = y₀ (m).
    pub diameter_x_m: f64,
    /// D_y: exterior width along y in the plane x = x₀ (m).
    pub diameter_y_m: f64,
    /// Height at which D_x and D_y are measured, z_s − 2R by default (m).
    pub radius_height_m: f64,
    /// Lateral search radius used for the depth, max(r, 2R) (m).
    pub depth_search_radius_m: f64,
    /// Id of the deepest surface grain, if any.
    pub deepest_grain_id: Option<u64>,
    /// The voxel union-of-probe-balls estimate of V (physics.md §9 (b)), for comparison (m³).
    pub volume_voxel_m3: f64,
    /// Alpha-shape solid volume of the slab before (m³).
    pub solid_volume_initial_m3: f64,
    /// Alpha-shape solid volume of the slab after (m³).
    pub solid_volume_final_m3: f64,
    /// The slab [z_lo, z_hi] in which the solid volumes are compared (m).
    pub slab_z_m: [f64; 2],
    /// Probe-sphere radius (m).
    pub probe_radius_m: f64,
    /// Voxel edges (m).
    pub voxel_m: [f64; 3],
    /// How V was computed.
    pub method: String,
}

/// Solid volume (m³) of the layers whose centres lie in [z_lo, z_hi).
pub fn slab_solid_volume(ext: &Exterior, solid_per_layer: &[usize], z_lo: f64, z_hi: f64) -> f64 {
    let n: usize = (0..ext.spec.n[2])
        .filter(|&iz| {
            let z = ext.spec.layer_centre_z(iz);
            z >= z_lo && z < z_hi
        })
        .map(|iz| solid_per_layer[iz])
        .sum();
    n as f64 * ext.spec.voxel_volume_m3()
}

/// Width (m) of the run of exterior voxels containing the axis along `axis` (0 = x, 1 = y) at
/// height `z`. When the axis voxel itself is solid, the nearest exterior voxel within
/// `search_m` along the line is used; 0 when there is none. Capped at the box edge.
pub fn opening_width(ext: &Exterior, axis_xy: [f64; 2], z: f64, axis: usize, search_m: f64) -> f64 {
    let Some([ix, iy, iz]) = ext.spec.voxel_of([axis_xy[0], axis_xy[1], z]) else { return 0.0 };
    let n = ext.spec.n[axis];
    let at = |k: i64| {
        let k = k.rem_euclid(n as i64) as usize;
        if axis == 0 { ext.is_exterior(k, iy, iz) } else { ext.is_exterior(ix, k, iz) }
    };
    let start = if axis == 0 { ix } else { iy } as i64;
    let reach = (search_m / ext.spec.h[axis]).round() as i64;
    let Some(seed) = (0..=reach).flat_map(|d| [start - d, start + d]).find(|&k| at(k)) else { return 0.0 };
    let mut count = 1usize;
    let mut k = seed + 1;
    while count < n && at(k) {
        count += 1;
        k += 1;
    }
    let mut k = seed - 1;
    while count < n && at(k) {
        count += 1;
        k -= 1;
    }
    count as f64 * ext.spec.h[axis]
}

/// Deepest surface grain within `search_m` of the axis: (id, z). Surface grains are those whose
/// centre lies on the boundary of the exterior (physics.md §9, "Depth d").
pub fn deepest_surface_grain(
    ext: &Exterior,
    lat: &Lateral,
    ids: &[u64],
    pos: &[[f64; 3]],
    axis_xy: [f64; 2],
    search_m: f64,
) -> Option<(u64, f64)> {
    let r2 = search_m * search_m;
    pos.iter()
        .zip(ids)
        .filter(|(p, _)| lat.axis_dist2(**p, axis_xy) <= r2 && ext.touches_exterior(**p))
        .map(|(p, &id)| (id, p[2]))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
}
