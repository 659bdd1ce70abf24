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

/// Step 1 and 2 fused: half kick then drift. Returns the largest d_k² − h_k² over the grains,
/// d_k the displacement from `reference` (the positions at the last neighbour-list build) and
/// h_k the grain's half-skin: the list is due for a rebuild when it is positive
/// ([`crate::neighbor::skins`]). With `state` (the sleep state of [`crate::sleep`]), only awake
/// grains move.
#[allow(clippy::too_many_arguments)]
pub fn kick_drift(
    pos: &mut [Vec3],
    vel: &mut [Vec3],
    omega: &mut [Vec3],
    force: &[Vec3],
    torque: &[Vec3],
    reference: &[Vec3],
    half_skin_m: &[f64],
    state: Option<&[u8]>,
    half_dt_over_mass: f64,
    half_dt_over_inertia: f64,
    dt_s: f64,
) -> f64 {
    // A shorter list would silently skip grains in the zip below (and their rebuild checks).
    assert!(reference.len() == pos.len() && half_skin_m.len() == pos.len(), "neighbour list not built for these grains");
    let grains = pos
        .par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(omega.par_iter_mut())
        .zip(force.par_iter().zip(torque.par_iter()).zip(reference.par_iter().zip(half_skin_m.par_iter())));
    if let Some(state) = state {
        return grains
            .zip(state.par_iter())
            .with_min_len(MIN_PARALLEL_LEN)
            .map(|((((x, v), w), ((f, t), (x0, h))), &s)| {
                if s != crate::sleep::AWAKE {
                    return f64::NEG_INFINITY;
                }
                *v += f * half_dt_over_mass;
                *w += t * half_dt_over_inertia;
                *x += *v * dt_s;
                (*x - x0).norm_squared() - h * h
            })
            .reduce(|| f64::NEG_INFINITY, f64::max);
    }
    grains
        .with_min_len(MIN_PARALLEL_LEN)
        .map(|(((x, v), w), ((f, t), (x0, h)))| {
            *v += f * half_dt_over_mass;
            *w += t * half_dt_over_inertia;
            *x += *v * dt_s;
            (*x - x0).norm_squared() - h * h
        })
        .reduce(|| f64::NEG_INFINITY, f64::max)
}

/// Step 4: the second half kick.
#[inline]
pub fn kick(v: &mut Vec3, w: &mut Vec3, f: &Vec3, t: &Vec3, half_dt_over_mass: f64, half_dt_over_inertia: f64) {
    *v += f * half_dt_over_mass;
    *w += t * half_dt_over_inertia;
}
