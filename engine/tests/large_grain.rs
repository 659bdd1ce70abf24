//! One grain larger than the others (the monomer projectile of radius 3R of RBU12b, physics.md
//! §10 #40; engine::large_grain): it collides as a sphere of its own radius and mass, conserves
//! momentum in a bed, and resumes from a checkpoint and on any thread count bit for bit.

use crate::common;
use engine::contact::{ContactOptions, Vec3};
use engine::domain::Domain;
use engine::grains::{Grains, kind};
use engine::io::checkpoint::{read_checkpoint, write_checkpoint};
use engine::material::Material;
use engine::pipeline::{Simulation, StepSettings};

/// An elastic head-on collision of a 3R grain with a resting R grain (no adhesion, no damping):
/// the contact lasts the Hertz time of R_red = 3R/4 and m_eff = 27m/28 (Landau–Lifshitz,
/// physics.md §4; 0.5 % at 600 steps per contact), the grains part with all their energy (COR 1
/// within 1e-3) and momentum 27 m v (1e-12). The equal-sphere list alone would never see this
/// contact (centres 4R apart).
#[test]
fn a_large_grain_collides_as_a_sphere_of_its_radius_and_mass() {
    let elastic = Material { surface_energy_j_m2: 0.0, dissipation_a_s: 0.0, ..Material::silica() };
    let r = elastic.grain_radius_m;
    let speed = 10.0;
    let c = Vec3::new(25e-6, 25e-6, 25e-6);
    let mut g = Grains::default();
    g.push(1, kind::PROJECTILE, c + Vec3::new(0.0, 0.0, 4.0 * r + 2e-9), Vec3::new(0.0, 0.0, -speed), Vec3::zeros());
    g.push(2, kind::TARGET, c, Vec3::zeros(), Vec3::zeros());
    let options = ContactOptions::default();
    let dt_s = 5e-12;
    let mut sim = Simulation::new(elastic, options, Domain::square(50e-6).unwrap(), g, StepSettings { dt_s, ..StepSettings::default() }).unwrap();
    sim.add_large_grain(0, 3.0 * r, &options).unwrap();
    let large = sim.large_grain.as_ref().unwrap();
    let (mass_l, mass) = (large.mass_kg, elastic.grain_mass_kg());
    assert!((mass_l / (27.0 * mass) - 1.0).abs() < 1e-12);
    let k_h = large.law.normal.prefactor_n_m1_5;
    let m_eff = mass_l * mass / (mass_l + mass);
    let hertz_s = 3.2145 * (m_eff / k_h).powf(0.4) * speed.powf(-0.2);
    let energy_before = sim.energy().total_j();
    let (mut touched, mut steps_in_contact) = (false, 0u32);
    for _ in 0..100_000 {
        sim.step();
        let touching = sim.large_grain.as_ref().unwrap().pairs.iter().any(|p| p.history.contact_radius_m > 0.0);
        if touching {
            touched = true;
            steps_in_contact += 1;
        } else if touched {
            break;
        }
    }
    assert_eq!(sim.pairs.contacts(), 0, "the equal-sphere list took the contact");
    let contact_s = steps_in_contact as f64 * dt_s;
    assert!((contact_s / hertz_s - 1.0).abs() < 5e-3, "contact {contact_s:e} s, Hertz {hertz_s:e} s");
    let (v_l, v) = (sim.grains.vel[0], sim.grains.vel[1]);
    let cor = (v_l.z - v.z) / speed;
    assert!((cor - 1.0).abs() < 1e-3, "COR {cor}");
    let momentum = mass_l * v_l.z + mass * v.z;
    assert!((momentum / (-mass_l * speed) - 1.0).abs() < 1e-12, "momentum {momentum:e}");
    // Elastic: the one-ball-on-another speeds of a 27:1 collision, v_L' = 13/14 v, v' = −27/14 v.
    assert!((v_l.z / (-speed * 26.0 / 28.0) - 1.0).abs() < 2e-3 && (v.z / (-speed * 54.0 / 28.0) - 1.0).abs() < 2e-3);
    let energy_after = sim.energy().total_j();
    assert!((energy_after / energy_before - 1.0).abs() < 1e-3, "energy {energy_before:e} J -> {energy_after:e} J");
}

/// A 3R grain at 20 m/s into an adhesive aggregate of 150 grains (full law): momentum, with its
/// own mass, is conserved to round-off; a run checkpointed half-way and restored ends bit for bit
/// where the uninterrupted one ends, on one thread and on two.
#[test]
fn a_large_grain_in_a_bed_conserves_momentum_and_resumes_bit_for_bit() {
    let m = Material::silica();
    let r = m.grain_radius_m;
    let options = ContactOptions::default();
    let build = || {
        let mut g = common::aggregate(150, 7, 0.0, 0.0);
        // Above the highest grain, a little off its axis.
        let top = *g.pos.iter().max_by(|a, b| a.z.total_cmp(&b.z)).unwrap();
        g.push(1000, kind::PROJECTILE, top + Vec3::new(0.3 * r, -0.2 * r, 4.0 * r + 5e-9), Vec3::new(0.3, -0.2, -20.0), Vec3::zeros());
        let mut sim = common::simulation(g, options, 5e-11);
        let index = sim.grains.len() - 1;
        sim.add_large_grain(index, 3.0 * r, &options).unwrap();
        sim
    };
    let momentum = |sim: &Simulation| {
        let large = sim.large_grain.as_ref().unwrap();
        let all = sim.grains.velocity_sum() * m.grain_mass_kg();
        all + sim.grains.vel[large.index] * (large.mass_kg - m.grain_mass_kg())
    };
    let steps = 3000;
    let dir = tempfile::tempdir().unwrap();
    let mut finals = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = build();
            let p0 = momentum(&sim);
            let mut touched = std::collections::BTreeSet::new();
            for _ in 0..steps / 10 {
                sim.run(10);
                touched.extend(sim.large_grain.as_ref().unwrap().pairs.iter().filter(|p| p.history.contact_radius_m > 0.0).map(|p| p.j));
            }
            let p1 = momentum(&sim);
            assert!((p1 - p0).norm() <= 1e-12 * p0.norm(), "momentum {p0:?} -> {p1:?}");
            assert!(touched.len() >= 2, "the large grain should plough into the aggregate (touched {touched:?})");
            let large = sim.large_grain.as_ref().unwrap();
            let mut resumed = build();
            resumed.run(steps / 2);
            let path = dir.path().join(format!("ck-{threads}.bin"));
            write_checkpoint(&path, &resumed, &options, "key").unwrap();
            let mut resumed = read_checkpoint(&path, "key").unwrap().0;
            resumed.run(steps - steps / 2);
            assert_eq!(resumed.grains, sim.grains, "resumed run differs ({threads} threads)");
            assert_eq!(resumed.large_grain.as_ref().unwrap().pairs, large.pairs);
            finals.push(sim.grains.clone());
        });
    }
    assert_eq!(finals[0], finals[1], "1 and 2 threads differ");
}
