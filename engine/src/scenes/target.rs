//! The target: a porous granular bed, periodic in x and y with free top and bottom ([P §2.1]).
//!
//! Construction (physics.md §8, algorithm S, measured there with LAMMPS): random sticky insertion
//! ([`super::placement`]) at the exact filling factor, periodic in z as well, so the material is
//! homogeneous; then the z faces are opened (bonds across them cut), the bed is relaxed with the
//! full contact model under a global viscous drag, and an undamped run checks quiescence. Grains
//! no longer connected to the main network (isolated grains, and small clusters that hung on
//! bonds across the opened faces) are removed and counted. Every step is seeded and
//! deterministic.
//!
//! Why periodic placement in z: placement between two walls leaves the layers next to them
//! looser (new grains can only attach from one side), so the interior becomes denser than the
//! nominal φ (measured: 0.375 in a 25 µm box at a total of 0.36). Cutting a periodic piece gives a
//! flat φ(z) = 0.36 up to the faces.
//!
//! Why S by default and not algorithm T (homogeneous placement, de-overlap, adhesive aggregation):
//! T's tuning knob was untested and its aggregation runs for microseconds of the full model, while
//! S reaches φ = 0.36 exactly and ⟨C⟩ = 2.75 by construction (p₂ tunes it) in seconds. The
//! network S makes is grown (physics.md §8); the paper's target method (RBU12b) is unknown, so T
//! is built too ([`Construction::Aggregation`], [`super::aggregation`]) to measure whether the
//! network's history matters for the crater. T here is periodic in z like S (no temporary walls):
//! the de-overlapped piece is opened at its z faces and aggregates there, at random velocities of
//! rms v₀ for a time t_agg, before the same drag relaxation and undamped settle as S.

use serde::{Deserialize, Serialize};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::aggregation::Deoverlap;
use super::placement::Placement;
use crate::contact::{ContactOptions, Vec3};
use crate::domain::Domain;
use crate::error::ParamError;
use crate::grains::{Grains, kind};
use crate::material::Material;
use crate::pipeline::{Simulation, StepSettings};

/// Most grains a target may hold: 10 million, 145 × the paper's 69 188 (a 300 µm cube at
/// φ = 0.36, several GB of state).
pub const MAX_TARGET_GRAINS: usize = 10_000_000;

/// How the grains are placed (physics.md §8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Construction {
    /// Algorithm S: random sticky insertion ([`super::placement`]); `p_double` tunes ⟨C⟩.
    #[default]
    Insertion,
    /// Algorithm T: homogeneous placement, geometric de-overlap ([`super::aggregation`]), then
    /// adhesive aggregation of the full model at random velocities; v₀ and t_agg tune ⟨C⟩.
    Aggregation {
        /// rms speed v₀ of the isotropic Gaussian velocities (m/s); physics.md §8: 0.05–0.4.
        speed_m_s: f64,
        /// Undamped aggregation steps (of `dt_s`) before the drag; physics.md §8: 2 µs.
        steps: u64,
        /// Extra grains placed, as a fraction of N, to make up for those still unattached to the
        /// network at the end, which are removed (a de-overlapped random packing leaves 7 % of
        /// its grains isolated, physics.md §8); it tunes the final filling factor.
        surplus: f64,
    },
}

impl Construction {
    fn is_insertion(&self) -> bool {
        *self == Construction::Insertion
    }
}

/// What target to build.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Placement algorithm; absent (and not written) for insertion, so that the statistics of
    /// targets built before T existed read and write as they did.
    #[serde(default, skip_serializing_if = "Construction::is_insertion")]
    pub construction: Construction,
    /// Lateral side L of the periodic box (m). [P §2.1]: 70.7 µm.
    pub side_m: f64,
    /// Height H of the bed (m); the paper's box is cubic (H = L).
    pub height_m: f64,
    /// Filling factor φ. [P §2.1]: 0.36.
    pub filling: f64,
    /// RNG seed.
    pub seed: u64,
    /// Probability of a double-contact insertion; tunes the mean coordination (2.75 [P §3.1]).
    pub p_double: f64,
    /// Relaxation under drag: steps (of `dt_s`).
    pub relax_steps: u64,
    /// Drag time τ_d of the relaxation (s).
    pub drag_time_s: f64,
    /// Undamped steps after the relaxation.
    pub settle_steps: u64,
    /// Time step (s).
    pub dt_s: f64,
}

impl TargetSpec {
    /// A cube of side L at the paper's filling factor, with the default construction knobs.
    pub fn cube(side_m: f64, seed: u64) -> Self {
        Self {
            construction: Construction::Insertion,
            side_m,
            height_m: side_m,
            filling: 0.36,
            seed,
            p_double: 0.295,
            relax_steps: 3000,
            drag_time_s: 2e-8,
            settle_steps: 1000,
            dt_s: 5e-11,
        }
    }

    /// Refuses non-physical parameters.
    pub fn validate(&self, material: &Material) -> Result<(), ParamError> {
        crate::material::positive("side", self.side_m)?;
        crate::material::positive("height", self.height_m)?;
        crate::material::positive("dt", self.dt_s)?;
        crate::material::positive("drag_time_s", self.drag_time_s)?;
        let r = material.grain_radius_m;
        if self.side_m < 8.0 * r {
            return Err(ParamError::new("side", format!("{} m is below 8 grain radii ({} m)", self.side_m, 8.0 * r)));
        }
        if self.height_m < 8.0 * r {
            return Err(ParamError::new("height", format!("{} m is below 8 grain radii ({} m)", self.height_m, 8.0 * r)));
        }
        // Random sticky insertion cannot approach the random-close-packing range.
        if !(self.filling > 0.0 && self.filling <= 0.5) {
            return Err(ParamError::new("filling", format!("{} is outside (0, 0.5]", self.filling)));
        }
        if !(0.0..=1.0).contains(&self.p_double) {
            return Err(ParamError::new("p_double", format!("{} is outside [0, 1]", self.p_double)));
        }
        if let Construction::Aggregation { speed_m_s, surplus, .. } = self.construction {
            if !(0.0..=0.5).contains(&surplus) {
                return Err(ParamError::new("aggregation_surplus", format!("{surplus} is outside [0, 0.5]")));
            }
            // Above ~1 m/s the grains' collisions bounce (v_stick ≈ 0.4 m/s, physics.md §7) and
            // break contacts (E_well): the bed would evaporate rather than aggregate.
            if !(0.0..=1.0).contains(&speed_m_s) {
                return Err(ParamError::new("aggregation_speed", format!("{speed_m_s} m/s is outside [0, 1] m/s")));
            }
        }
        // A box that holds more grains than any machine this runs on could store (the paper's
        // has 69 188) is a mistyped length: refuse it before the placement tries to allocate it.
        let n = self.filling * self.side_m * self.side_m * self.height_m / material.grain_volume_m3();
        if n > MAX_TARGET_GRAINS as f64 {
            let field = if self.height_m > self.side_m { "height" } else { "side" };
            return Err(ParamError::new(
                field,
                format!("a {:e} × {:e} × {:e} m box at φ = {} holds {n:.2e} grains, more than {MAX_TARGET_GRAINS:e}", self.side_m, self.side_m, self.height_m, self.filling),
            ));
        }
        Ok(())
    }

    /// N = round(φ L² H / v_g) (physics.md §1: 69 188 for the paper's box).
    pub fn grain_count(&self, material: &Material) -> usize {
        (self.filling * self.side_m * self.side_m * self.height_m / material.grain_volume_m3()).round() as usize
    }
}

/// Statistics of a built target (keys of `impact target --json`, interfaces.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetStats {
    /// Grains after removing isolated ones.
    pub grains: usize,
    /// Filling factor of the whole bed, N v_g / (L² H).
    pub filling_factor: f64,
    /// Filling factor of the interior (centres more than 4R from both faces).
    pub interior_filling_factor: f64,
    /// Mean coordination (contacts with d ≤ 2R) of the interior grains ([P §3.1]).
    pub mean_coordination: f64,
    /// Histogram of the coordination number of interior grains (index = contacts).
    pub coordination_histogram: Vec<usize>,
    /// Fraction of the placed grains that had no contact after relaxation (before removal).
    pub isolated_fraction: f64,
    /// Grains removed because they were not connected to the main network.
    pub removed_grains: usize,
    /// Mean over 2 × 2 µm² columns of the highest grain-centre z (m), physics.md §9's simple
    /// variant (the analysis uses the probe-exterior definition).
    pub surface_z_m: f64,
    /// Lateral side (m).
    pub side_m: f64,
    /// Slab height: the z period of the placement (m). Centres span [R, H + R).
    pub height_m: f64,
    /// Largest grain speed after the undamped settle (m/s).
    pub max_speed_m_s: f64,
    /// Filling factor in slabs of about 2 µm from the bottom face (z-profile).
    pub filling_profile: Vec<f64>,
    /// The construction parameters.
    pub spec: TargetSpec,
}

/// A built target.
pub struct Target {
    /// The grains (all of kind [`kind::TARGET`]), ids 1..=N.
    pub grains: Grains,
    /// The box.
    pub domain: Domain,
    /// Its statistics.
    pub stats: TargetStats,
}

/// Builds and relaxes a target. `progress` is called with (phase, fraction done).
pub fn build_target(material: &Material, spec: &TargetSpec, progress: &mut dyn FnMut(&str, f64)) -> Result<Target, ParamError> {
    spec.validate(material)?;
    let domain = Domain::square(spec.side_m)?;
    let n = spec.grain_count(material);
    let r = material.grain_radius_m;
    progress("placing", 0.0);
    let placement = Placement {
        grains: n,
        domain,
        height_m: spec.height_m,
        grain_radius_m: r,
        bond_m: 2.0 * r - material.equilibrium_overlap_m(),
        p_double: spec.p_double,
        seed: spec.seed,
    };
    let mut pos = match spec.construction {
        Construction::Insertion => placement.run()?,
        Construction::Aggregation { surplus, .. } => {
            let deoverlap = Deoverlap {
                grains: (n as f64 * (1.0 + surplus)).round() as usize,
                domain,
                height_m: spec.height_m,
                bond_m: placement.bond_m,
                equilibrium_overlap_m: material.equilibrium_overlap_m(),
                seed: spec.seed,
            };
            deoverlap.run()?.0
        }
    };
    let placed = pos.len();
    // Open the z faces: the periodic piece spans z ∈ [0, H); lift it so the lowest centre is at R.
    for p in &mut pos {
        p.z += r;
    }
    sort_by_cells(&mut pos, &domain, 2.0 * r);
    let (speed_m_s, aggregation_steps) = match spec.construction {
        Construction::Insertion => (0.0, 0),
        Construction::Aggregation { speed_m_s, steps, .. } => (speed_m_s, steps),
    };
    let velocities = random_velocities(pos.len(), speed_m_s, spec.seed);
    let mut grains = Grains::default();
    for (k, (p, v)) in pos.iter().zip(&velocities).enumerate() {
        grains.push(k as u64 + 1, kind::TARGET, *p, *v, Vec3::zeros());
    }
    let settings = StepSettings { dt_s: spec.dt_s, ..StepSettings::default() };
    let mut sim = Simulation::new(*material, ContactOptions::default(), domain, grains, settings)?;
    let total = (aggregation_steps + spec.relax_steps + spec.settle_steps) as f64;
    let phases = [("aggregating", aggregation_steps, None), ("relaxing", spec.relax_steps, Some(spec.drag_time_s)), ("settling", spec.settle_steps, None)];
    let mut done = 0u64;
    for (phase, steps, drag) in phases {
        sim.drag_time_s = drag;
        for k in 0..steps {
            sim.step();
            if k % 200 == 0 {
                progress(phase, (done + k) as f64 / total);
            }
        }
        done += steps;
    }
    progress("measuring", 1.0);
    let mut grains = sim.grains;
    let coordination = coordination_numbers(&grains.pos, &domain, r);
    let isolated = coordination.iter().filter(|&&c| c == 0).count();
    let component = connected_components(&grains.pos, &domain, r);
    let mut sizes = vec![0usize; grains.len()];
    for &c in &component {
        sizes[c] += 1;
    }
    let main = (0..sizes.len()).max_by_key(|&c| (sizes[c], std::cmp::Reverse(c))).unwrap_or(0);
    let keep: Vec<usize> = (0..grains.len()).filter(|&k| component[k] == main).collect();
    let removed = grains.len() - keep.len();
    grains.permute(&keep);
    for (k, id) in grains.id.iter_mut().enumerate() {
        *id = k as u64 + 1;
    }
    for f in grains.force.iter_mut().chain(grains.torque.iter_mut()) {
        *f = Vec3::zeros();
    }
    let mut stats = measure(material, spec, &domain, &grains, placed);
    stats.isolated_fraction = isolated as f64 / placed.max(1) as f64;
    stats.removed_grains = removed;
    Ok(Target { grains, domain, stats })
}

/// Isotropic Gaussian velocities of rms speed `speed_m_s` with zero net momentum (physics.md §8,
/// algorithm T step 3); all zero for a zero speed. Seeded apart from the placement.
fn random_velocities(n: usize, speed_m_s: f64, seed: u64) -> Vec<Vec3> {
    if speed_m_s == 0.0 || n == 0 {
        return vec![Vec3::zeros(); n];
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7a66_7265_6761_7465);
    // Each Cartesian component has variance v₀²/3.
    let normal = Normal::new(0.0, speed_m_s / 3f64.sqrt()).expect("finite, non-negative deviation");
    let mut v: Vec<Vec3> = (0..n).map(|_| Vec3::new(normal.sample(&mut rng), normal.sample(&mut rng), normal.sample(&mut rng))).collect();
    let mean = v.iter().fold(Vec3::zeros(), |a, b| a + b) / n as f64;
    for x in &mut v {
        *x -= mean;
    }
    v
}

/// Number of contacts (d ≤ 2R, [P §3.1]) of each grain.
pub fn coordination_numbers(pos: &[Vec3], domain: &Domain, grain_radius_m: f64) -> Vec<usize> {
    let list = PairList::within(pos, domain, 2.0 * grain_radius_m * (1.0 + 1e-12));
    let mut c = vec![0usize; pos.len()];
    for p in &list.pairs {
        if PairList::separation(pos, p, domain).norm() <= 2.0 * grain_radius_m {
            c[p.i as usize] += 1;
            c[p.j as usize] += 1;
        }
    }
    c
}

use crate::neighbor::PairList;

/// Connected component (lowest grain index of the component) of each grain in the contact graph
/// (d ≤ 2R).
pub fn connected_components(pos: &[Vec3], domain: &Domain, grain_radius_m: f64) -> Vec<usize> {
    let list = PairList::within(pos, domain, 2.0 * grain_radius_m * (1.0 + 1e-12));
    let mut sets = crate::union_find::UnionFind::new(pos.len());
    for p in &list.pairs {
        if PairList::separation(pos, p, domain).norm() <= 2.0 * grain_radius_m {
            sets.join(p.i as usize, p.j as usize);
        }
    }
    sets.roots()
}

fn measure(material: &Material, spec: &TargetSpec, domain: &Domain, grains: &Grains, placed: usize) -> TargetStats {
    let r = material.grain_radius_m;
    let vg = material.grain_volume_m3();
    let (l, h) = (spec.side_m, spec.height_m);
    // The bed's centres span [R, H + R): the interior is more than 4R from both faces.
    let (z_lo, z_hi) = (r + 4.0 * r, h + r - 4.0 * r);
    let coordination = coordination_numbers(&grains.pos, domain, r);
    let interior: Vec<usize> = (0..grains.len()).filter(|&k| grains.pos[k].z > z_lo && grains.pos[k].z < z_hi).collect();
    let mut histogram = vec![0usize; 1 + coordination.iter().copied().max().unwrap_or(0)];
    for &k in &interior {
        histogram[coordination[k]] += 1;
    }
    let mean_coordination = interior.iter().map(|&k| coordination[k] as f64).sum::<f64>() / interior.len().max(1) as f64;
    let interior_filling_factor = interior.len() as f64 * vg / (l * l * (h - 8.0 * r));
    // Slabs of ~2 µm of equal width over the period [R, H + R) (centre-based volume fraction).
    let n_slabs = (h / 2e-6).round().max(1.0) as usize;
    let slab = h / n_slabs as f64;
    let mut filling_profile = vec![0.0; n_slabs];
    for p in &grains.pos {
        let k = (((p.z - r) / slab).max(0.0) as usize).min(n_slabs - 1);
        filling_profile[k] += vg / (l * l * slab);
    }
    let max_speed_m_s = grains.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    TargetStats {
        grains: grains.len(),
        filling_factor: grains.len() as f64 * vg / (l * l * h),
        interior_filling_factor,
        mean_coordination,
        coordination_histogram: histogram,
        isolated_fraction: 0.0,
        removed_grains: placed - grains.len(),
        surface_z_m: column_surface(&grains.pos, l, 2e-6),
        side_m: l,
        height_m: h,
        max_speed_m_s,
        filling_profile,
        spec: *spec,
    }
}

/// Mean over square columns of side `column_m` of the highest grain-centre z (m).
pub fn column_surface(pos: &[Vec3], side_m: f64, column_m: f64) -> f64 {
    let n = (side_m / column_m).floor().max(1.0) as usize;
    let mut top = vec![f64::NEG_INFINITY; n * n];
    for p in pos {
        let cx = ((p.x / side_m * n as f64) as usize).min(n - 1);
        let cy = ((p.y / side_m * n as f64) as usize).min(n - 1);
        top[cy * n + cx] = top[cy * n + cx].max(p.z);
    }
    let filled: Vec<f64> = top.into_iter().filter(|z| z.is_finite()).collect();
    filled.iter().sum::<f64>() / filled.len().max(1) as f64
}

/// Orders positions by cell (z-major), so that grains near in space are near in memory.
pub fn sort_by_cells(pos: &mut [Vec3], domain: &Domain, cell_m: f64) {
    let nx = (domain.period_x_m / cell_m).floor().max(1.0) as usize;
    let ny = (domain.period_y_m / cell_m).floor().max(1.0) as usize;
    let key = |p: &Vec3| {
        let cx = ((p.x / domain.period_x_m * nx as f64) as usize).min(nx - 1);
        let cy = ((p.y / domain.period_y_m * ny as f64) as usize).min(ny - 1);
        let cz = (p.z / cell_m).floor().max(0.0) as usize;
        (cz * ny + cy) * nx + cx
    };
    pos.sort_by(|a, b| key(a).cmp(&key(b)).then(a.z.total_cmp(&b.z)).then(a.x.total_cmp(&b.x)).then(a.y.total_cmp(&b.y)));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Algorithm T's velocities (physics.md §8, step 3): zero net momentum, rms speed v₀ (within
    /// 2 % for 20 000 grains: the sample rms of 60 000 Gaussian components scatters by ≈ 0.3 %),
    /// isotropic (each axis carries a third of ⟨v²⟩ within 3 %), the same for the same seed, and
    /// all zero for v₀ = 0 (S's and T's zero-speed start alike).
    #[test]
    fn random_velocities_have_zero_momentum_and_the_requested_rms_speed() {
        let n = 20_000;
        let v = random_velocities(n, 0.2, 9);
        let total = v.iter().fold(Vec3::zeros(), |a, b| a + b);
        assert!(total.norm() < 1e-12, "net velocity sum {total:?}");
        let mean_sq = v.iter().map(|x| x.norm_squared()).sum::<f64>() / n as f64;
        assert!((mean_sq.sqrt() / 0.2 - 1.0).abs() < 0.02, "rms {}", mean_sq.sqrt());
        for axis in 0..3 {
            let share = v.iter().map(|x| x[axis] * x[axis]).sum::<f64>() / n as f64 / mean_sq;
            assert!((share - 1.0 / 3.0).abs() < 0.01, "axis {axis}: {share}");
        }
        assert_eq!(v, random_velocities(n, 0.2, 9));
        assert_ne!(v, random_velocities(n, 0.2, 10));
        assert!(random_velocities(5, 0.0, 9).iter().all(|x| *x == Vec3::zeros()));
    }
}
