//! Velocity Verlet for translation and rotation, as LAMMPS `fix nve/sphere` ([P §2.1] used
//! LAMMPS; physics.md §4):
//!
//! 1. half kick: v += (Δt/2m) F, ω += (Δt/2I) τ;
//! 2. drift: x += Δt v;
//! 3. forces and torques from the new x and the half-step v, ω;
//! 4. second half kick with the new F, τ.
//!
//! No gravity, no global damping during impacts [P §1, §2.1]. Spheres are isotropic, so ω needs
//! no orientation bookkeeping. Each function is element-wise, hence bit-identical for any
//! thread count.

use rayon::prelude::*;

use crate::contact::Vec3;

/// Grains per parallel work unit; small systems run as a single unit (no scheduling overhead).
pub const MIN_PARALLEL_LEN: usize = 2048;

/// Step 1 and 2 fused: half kick then drift. Returns the largest d_k² − h_k² over the grains for
/// two criteria: the pair list's (d_k the displacement from `list_reference`, the positions at
/// the list's last build, and h_k the grain's half-skin: the list is due for a rebuild when it is
/// positive, [`crate::neighbor::skins`]) and the wrap schedule's (from `schedule_reference`, with
/// the one half-skin `schedule_half_skin_m`, [`crate::neighbor::wrap`]). With `state` (the sleep
/// state of [`crate::sleep`]), only awake grains move.
#[allow(clippy::too_many_arguments)]
pub fn kick_drift(
    pos: &mut [Vec3],
    vel: &mut [Vec3],
    omega: &mut [Vec3],
    force: &[Vec3],
    torque: &[Vec3],
    list_reference: &[Vec3],
    half_skin_m: &[f64],
    schedule_reference: &[Vec3],
    schedule_half_skin_m: f64,
    state: Option<&[u8]>,
    half_dt_over_mass: f64,
    half_dt_over_inertia: f64,
    dt_s: f64,
) -> (f64, f64) {
    // A shorter list would silently skip grains in the zip below (and their rebuild checks).
    let n = pos.len();
    assert!(list_reference.len() == n && half_skin_m.len() == n && schedule_reference.len() == n, "neighbour list not built for these grains");
    let h2 = schedule_half_skin_m * schedule_half_skin_m;
    let grains = pos
        .par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(omega.par_iter_mut())
        .zip(force.par_iter().zip(torque.par_iter()))
        .zip(list_reference.par_iter().zip(half_skin_m.par_iter()).zip(schedule_reference.par_iter()));
    let none = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let max2 = |a: (f64, f64), b: (f64, f64)| (a.0.max(b.0), a.1.max(b.1));
    let drift = |x: &mut Vec3, v: &mut Vec3, w: &mut Vec3, f: &Vec3, t: &Vec3, x0: &Vec3, h: f64, s0: &Vec3| {
        *v += f * half_dt_over_mass;
        *w += t * half_dt_over_inertia;
        *x += *v * dt_s;
        ((*x - x0).norm_squared() - h * h, (*x - s0).norm_squared() - h2)
    };
    if let Some(state) = state {
        return grains
            .zip(state.par_iter())
            .with_min_len(MIN_PARALLEL_LEN)
            .map(|(((((x, v), w), (f, t)), ((x0, h), s0)), &s)| if s == crate::sleep::AWAKE { drift(x, v, w, f, t, x0, *h, s0) } else { none })
            .reduce(|| none, max2);
    }
    grains.with_min_len(MIN_PARALLEL_LEN).map(|((((x, v), w), (f, t)), ((x0, h), s0))| drift(x, v, w, f, t, x0, *h, s0)).reduce(|| none, max2)
}

/// Step 4: the second half kick.
#[inline]
pub fn kick(v: &mut Vec3, w: &mut Vec3, f: &Vec3, t: &Vec3, half_dt_over_mass: f64, half_dt_over_inertia: f64) {
    *v += f * half_dt_over_mass;
    *w += t * half_dt_over_inertia;
}
