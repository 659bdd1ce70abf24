//! Property tests (proptest, issue 8): the contact kernel on random pair geometries, velocities,
//! spins and histories within the physical ranges of the paper's grid; and the file parsers
//! (LAMMPS dumps, checkpoints) on arbitrary and mutated bytes.
//!
//! Ranges (physics.md §1–§4): overlaps from 1e-9 R to 0.3 R (the run guard's limit), relative
//! velocities up to 400 m/s per component (two grains at the grid's 200 m/s), spins up to
//! 200 m/s / R = 2.6e8 rad/s, springs up to a few times their yield displacement (s_c ≈ 10 nm,
//! ξ_y = 1 Å, θ_c = 1/(16π) rad), steps of 1–100 ps.

use engine::contact::{ContactHistory, ContactLaw, ContactOptions, LeverArm, PairEnergy, PairLoad, Vec3};
use engine::io::checkpoint::{read_checkpoint, write_checkpoint};
use engine::io::dump::{Snapshot, read_dump, read_dump_frames, write_dump};
use engine::material::Material;
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const R: f64 = 0.76e-6;

fn vec3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn unit() -> impl Strategy<Value = Vec3> {
    vec3(1.0).prop_filter("non-degenerate direction", |v| v.norm() > 1e-3).prop_map(|v| v.normalize())
}

/// A contact history: fresh (all zero, as every contact starts) or an existing contact with
/// springs up to ~3 × their yield displacements and a previous contact radius up to that of 0.3 R.
fn history() -> impl Strategy<Value = ContactHistory> {
    let existing = (vec3(3e-8), vec3(3e-10), -0.06..0.06f64, 1e-10..2.7e-7f64, -1e-4..1e-4f64).prop_map(|(slide_m, roll_m, twist_rad, contact_radius_m, damping_force_n)| {
        ContactHistory { slide_m, roll_m, twist_rad, contact_radius_m, damping_force_n }
    });
    prop_oneof![1 => Just(ContactHistory::ZERO), 4 => existing]
}

fn options() -> impl Strategy<Value = ContactOptions> {
    (any::<bool>(), any::<bool>(), any::<bool>()).prop_map(|(radius_lever, crossing, clamp)| ContactOptions {
        sliding_lever_arm: if radius_lever { LeverArm::GrainRadius } else { LeverArm::HalfDistance },
        adhesion_crossing_correction: crossing,
        clamp_repulsion: clamp,
        ..ContactOptions::default()
    })
}

/// One random pair: separation r_ij = n (2R − δ), velocities, spins, history, step.
#[derive(Clone, Debug)]
struct PairCase {
    r_ij: Vec3,
    v_ij: Vec3,
    omega_i: Vec3,
    omega_j: Vec3,
    history: ContactHistory,
    dt_s: f64,
}

fn touching() -> impl Strategy<Value = PairCase> {
    (unit(), -9.0..(0.3f64).log10(), vec3(400.0), vec3(2.6e8), vec3(2.6e8), history(), 1e-12..1e-10f64).prop_map(|(n, log_overlap, v_ij, omega_i, omega_j, history, dt_s)| {
        let overlap = R * 10f64.powf(log_overlap);
        PairCase { r_ij: n * (2.0 * R - overlap), v_ij, omega_i, omega_j, history, dt_s }
    })
}

fn evaluate(law: &ContactLaw, c: &PairCase, history: &mut ContactHistory) -> (Option<PairLoad>, PairEnergy) {
    let mut energy = PairEnergy::default();
    let load = law.evaluate::<true>(c.r_ij, c.v_ij, c.omega_i, c.omega_j, c.dt_s, history, &mut energy);
    (load, energy)
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn close(a: &Vec3, b: &Vec3, scale: f64) -> bool {
    (a - b).norm() <= 1e-12 * scale
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// For touching pairs: loads, history and energy diagnostics are finite; the swapped
    /// evaluation (j as i: r → −r, v → −v, spins exchanged, sliding spring negated, rolling and
    /// twisting springs unchanged) gives the force −F_i on j and exchanges the torques, and leaves
    /// the mirrored history (Newton's third law, and the pair law's objectivity); with the lever
    /// arm d/2 the total torque about the origin, τ_i + τ_j + x_i × F_i + x_j × (−F_i), is zero to
    /// round-off, and with lever arm R it is −δ n × F_s (the documented δ/R defect); every load is
    /// within its yield limit, |F_s| ≤ f_slide(a), |q| ≤ D_r, |M_t| ≤ D_t(a) with a = √(R_red δ),
    /// to 1e-12 relative.
    #[test]
    fn contact_kernel_is_finite_symmetric_and_within_its_yield_limits(c in touching(), opts in options()) {
        let m = Material::silica();
        let law = ContactLaw::new(&m, &opts).unwrap();
        let mut h = c.history;
        let (load, energy) = evaluate(&law, &c, &mut h);
        let load = load.expect("overlapping pair has a load");
        prop_assert!(finite(&load.force_i) && finite(&load.torque_i) && finite(&load.torque_j), "{load:?}");
        prop_assert!(finite(&h.slide_m) && finite(&h.roll_m) && h.twist_rad.is_finite() && h.contact_radius_m > 0.0, "{h:?}");
        let e = [energy.normal_potential_j, energy.spring_potential_j, energy.damping_work_j, energy.stiffness_work_j, energy.break_loss_j];
        prop_assert!(e.iter().chain(&energy.yield_dissipation_j).all(|x| x.is_finite()), "{energy:?}");

        let d = c.r_ij.norm();
        let n = c.r_ij / d;
        let overlap = 2.0 * R - d;
        let scale = load.force_i.norm() * R + load.torque_i.norm() + load.torque_j.norm();

        // Swapped evaluation.
        let mut hs = ContactHistory { slide_m: -c.history.slide_m, ..c.history };
        let swapped = PairCase { r_ij: -c.r_ij, v_ij: -c.v_ij, omega_i: c.omega_j, omega_j: c.omega_i, ..c.clone() };
        let (ls, _) = evaluate(&law, &swapped, &mut hs);
        let ls = ls.expect("swapped pair has a load");
        prop_assert!(close(&ls.force_i, &(-load.force_i), scale / R), "force on j {:?} vs −F_i {:?}", ls.force_i, -load.force_i);
        prop_assert!(close(&ls.torque_i, &load.torque_j, scale) && close(&ls.torque_j, &load.torque_i, scale), "torques {ls:?} vs {load:?}");
        let spring_scale = h.slide_m.norm() + 1e-30;
        prop_assert!((hs.slide_m + h.slide_m).norm() <= 1e-12 * spring_scale, "sliding spring {:?} vs {:?}", hs.slide_m, h.slide_m);
        prop_assert!((hs.roll_m - h.roll_m).norm() <= 1e-12 * (h.roll_m.norm() + 1e-30) && (hs.twist_rad - h.twist_rad).abs() <= 1e-12 * (h.twist_rad.abs() + 1e-30));

        // Angular momentum of the pair: x_i = r/2, x_j = −r/2.
        let total = load.torque_i + load.torque_j + c.r_ij.cross(&load.force_i);
        let f_t = load.force_i - n * n.dot(&load.force_i);
        match opts.sliding_lever_arm {
            LeverArm::HalfDistance => prop_assert!(total.norm() <= 1e-12 * scale, "net torque {total:?} (scale {scale})"),
            LeverArm::GrainRadius => {
                let defect = -n.cross(&f_t) * overlap;
                prop_assert!((total - defect).norm() <= 1e-12 * scale, "net torque {total:?} vs −δ n × F_s {defect:?}");
            }
        }

        // Yield limits, from the loads and (exactly) from the stored springs, at the contact radius
        // the kernel used. That a is this test's √(R_red δ) up to the round-off of δ = 2R − d,
        // which a tiny overlap magnifies by 2R/δ (one ulp of d² in the kernel's fused |r|²).
        let a = h.contact_radius_m;
        let a_here = m.contact_radius_m(overlap);
        prop_assert!((a / a_here - 1.0).abs() <= 1e-15 * (1.0 + 2.0 * R / overlap), "a {a} vs √(R_red δ) {a_here}");
        let (f_slide, d_r, d_t) = (m.sliding_yield_force_n(a), m.rolling_yield_torque_n_m(), m.twisting_yield_torque_n_m(a));
        let half_diff = (load.torque_i - load.torque_j) * 0.5; // n × q + M_t n
        let m_t = half_diff.dot(&n);
        let q = (half_diff - n * m_t).norm();
        // Read back from the loads, the torques carry the round-off of the (much larger) sliding
        // torque they cancel, and F_s that of the normal force: 1e-15 of those is added.
        let tol = 1e-12;
        let torque_noise = 1e-15 * (load.torque_i.norm() + load.torque_j.norm());
        prop_assert!(f_t.norm() <= f_slide * (1.0 + tol) + 1e-15 * load.force_i.norm(), "|F_s| {} > f_slide {f_slide}", f_t.norm());
        prop_assert!(q <= d_r * (1.0 + tol) + torque_noise, "|q| {q} > D_r {d_r}");
        prop_assert!(m_t.abs() <= d_t * (1.0 + tol) + torque_noise, "|M_t| {} > D_t {d_t}", m_t.abs());
        let k_s = 8.0 * m.pair_shear_modulus_pa() * a;
        let k_tw = 16.0 / 3.0 * m.shear_modulus_pa() * a.powi(3);
        prop_assert!(k_s * h.slide_m.norm() <= f_slide * (1.0 + tol), "spring force {} > f_slide {f_slide}", k_s * h.slide_m.norm());
        prop_assert!(2.0 * m.adhesion_force_n() * h.roll_m.norm() <= d_r * (1.0 + tol));
        prop_assert!(k_tw * h.twist_rad.abs() <= d_t * (1.0 + tol));
    }

    /// Beyond contact (d ≥ 2R, gaps from 1e-12 R to 1 R) with the crossing correction off: no
    /// load and the history erased, whatever it held. With the correction on, a pair that was not
    /// in contact (fresh history) gets no load either.
    #[test]
    fn no_load_and_erased_history_beyond_contact(n in unit(), log_gap in -12.0..0.0f64, v in vec3(400.0), wi in vec3(2.6e8), wj in vec3(2.6e8), h in history(), dt in 1e-12..1e-10f64) {
        let m = Material::silica();
        let r_ij = n * (2.0 * R * (1.0 + 10f64.powf(log_gap)));
        prop_assume!(r_ij.norm() >= 2.0 * R);
        let plain = ContactLaw::new(&m, &ContactOptions { adhesion_crossing_correction: false, ..ContactOptions::default() }).unwrap();
        let mut hh = h;
        let load = plain.evaluate::<true>(r_ij, v, wi, wj, dt, &mut hh, &mut PairEnergy::default());
        prop_assert!(load.is_none(), "{load:?}");
        prop_assert_eq!(hh, ContactHistory::ZERO);
        let corrected = ContactLaw::new(&m, &ContactOptions::default()).unwrap();
        let mut fresh = ContactHistory::ZERO;
        prop_assert!(corrected.evaluate::<false>(r_ij, v, wi, wj, dt, &mut fresh, &mut PairEnergy::default()).is_none());
        prop_assert_eq!(fresh, ContactHistory::ZERO);
    }
}

// ---------------------------------------------------------------------------------------------
// Parsers.

/// A scratch directory for the parser cases (one per test binary).
fn scratch() -> &'static Path {
    static D: OnceLock<tempfile::TempDir> = OnceLock::new();
    D.get_or_init(|| tempfile::tempdir().unwrap()).path()
}

fn scratch_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = scratch().join(format!("{name}-{:?}", std::thread::current().id()));
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A valid dump of a few grains with every column, as `write_dump` writes it.
fn valid_dump() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        let mut s = Snapshot::empty(42, [0.0, 0.0, -1e-6], [1.2e-5, 1.2e-5, 1.3e-5]);
        for k in 0..6u64 {
            let x = k as f64 * 1.7e-6;
            s.push(k + 1, 1 + (k % 2) as u8, [x, 1e-6 + 0.3 * x, 2e-6 + 0.1 * x], [0.5, -1.25, 3e-3 * x], [1e5, 0.0, -2e4], 0.76e-6);
        }
        let p = scratch().join("valid.dump");
        write_dump(&p, &s).unwrap();
        std::fs::read(&p).unwrap()
    })
}

/// The same grains as another program might write them: columns reordered, scaled coordinates,
/// a diameter and an extra column, old-style box bounds without flags, a TIME item.
const SCALED_DUMP: &str = "ITEM: TIMESTEP\n7\nITEM: TIME\n3.5e-10\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS\n0 1.2e-5\n0 1.2e-5\n-1e-6 1.3e-5\n\
ITEM: ATOMS type id zs ys xs c_pe diameter vz vy vx\n1 4 0.25 0.5 0.125 -3.5 1.52e-6 0 1 -2\n2 9 0.75 0.25 0.5 0 1.52e-6 -50 0 0\n1 2 0.5 0.75 0.875 1e3 1.52e-6 0.5 0.25 0\n";

/// Mutations of a text file: replace a byte, a digit or a whole token, delete a range, insert a
/// token that means something to the parser, truncate, duplicate or drop a line.
#[derive(Clone, Debug)]
enum Edit {
    Byte(usize, u8),
    Digit(usize, u8),
    Token(usize, String),
    Delete(usize, usize),
    Insert(usize, &'static str),
    Truncate(usize),
    DuplicateLine(usize),
    DropLine(usize),
}

const TOKENS: &[&str] = &[
    "ITEM:", "ITEM: ATOMS id type x y z\n", "ITEM: TIMESTEP\n", "ITEM: NUMBER OF ATOMS\n", "BOX BOUNDS", " xy xz yz", "nan", "inf", "-", "1e999",
    "-1e308", " ", "\n", "\n\n", "0", "99999999999999999999", "18446744073709551615", "x", "xs", "xu", "radius", "diameter", "omegax", "\u{e9}", "\t", "1e-320",
];

/// A replacement token: a number in any notation, or one of [`TOKENS`].
fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<f64>().prop_map(|x| format!("{x}")),
        (-1e-4..1e-4f64).prop_map(|x| format!("{x:e}")),
        any::<i64>().prop_map(|x| x.to_string()),
        (0..300u32).prop_map(|x| x.to_string()),
        proptest::sample::select(TOKENS).prop_map(str::to_string),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Byte(i, b)),
        3 => (any::<usize>(), 0..10u8).prop_map(|(i, d)| Edit::Digit(i, d)),
        3 => (any::<usize>(), token()).prop_map(|(i, t)| Edit::Token(i, t)),
        1 => (any::<usize>(), 1..40usize).prop_map(|(i, n)| Edit::Delete(i, n)),
        1 => (any::<usize>(), proptest::sample::select(TOKENS)).prop_map(|(i, t)| Edit::Insert(i, t)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => any::<usize>().prop_map(Edit::DuplicateLine),
        1 => any::<usize>().prop_map(Edit::DropLine),
    ]
}

fn apply(bytes: &mut Vec<u8>, e: &Edit) {
    let len = bytes.len().max(1);
    match *e {
        Edit::Byte(i, b) => {
            if !bytes.is_empty() {
                bytes[i % len] = b;
            }
        }
        Edit::Digit(i, d) => {
            let digits: Vec<usize> = (0..bytes.len()).filter(|&k| bytes[k].is_ascii_digit()).collect();
            if !digits.is_empty() {
                bytes[digits[i % digits.len()]] = b'0' + d;
            }
        }
        Edit::Token(i, ref t) => {
            // Byte ranges of the whitespace-separated tokens.
            let mut spans = Vec::new();
            let mut start = None;
            for (k, b) in bytes.iter().enumerate() {
                match (b.is_ascii_whitespace(), start) {
                    (false, None) => start = Some(k),
                    (true, Some(s0)) => {
                        spans.push((s0, k));
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some(s0) = start {
                spans.push((s0, bytes.len()));
            }
            if !spans.is_empty() {
                let (a, b) = spans[i % spans.len()];
                bytes.splice(a..b, t.bytes());
            }
        }
        Edit::Delete(i, n) => {
            let i = i % len;
            let j = (i + n).min(bytes.len());
            if i < j {
                bytes.drain(i..j);
            }
        }
        Edit::Insert(i, t) => {
            let i = i % (bytes.len() + 1);
            bytes.splice(i..i, t.bytes());
        }
        Edit::Truncate(i) => bytes.truncate(i % len),
        Edit::DuplicateLine(i) | Edit::DropLine(i) => {
            let mut lines: Vec<Vec<u8>> = bytes.split_inclusive(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
            if lines.is_empty() {
                return;
            }
            let k = i % lines.len();
            if matches!(e, Edit::DuplicateLine(_)) {
                let l = lines[k].clone();
                lines.insert(k, l);
            } else {
                lines.remove(k);
            }
            *bytes = lines.concat();
        }
    }
}

/// What a snapshot the reader accepted must satisfy: consistent, finite, unique ids, positive
/// radii, and an exact round trip through `write_dump`.
fn check_accepted(s: &Snapshot) -> Result<(), TestCaseError> {
    prop_assert!(s.check_lengths().is_ok());
    let ids: std::collections::HashSet<u64> = s.id.iter().copied().collect();
    prop_assert_eq!(ids.len(), s.len(), "duplicate ids accepted");
    for i in 0..s.len() {
        prop_assert!(s.pos[i].iter().chain(&s.vel[i]).chain(&s.omega[i]).all(|v| v.is_finite()), "non-finite value accepted: grain {}", s.id[i]);
        prop_assert!(s.radius[i] > 0.0 && s.radius[i].is_finite());
        prop_assert!(s.kind[i] >= 1);
    }
    for k in 0..3 {
        prop_assert!(s.box_hi[k] > s.box_lo[k] && (s.box_hi[k] - s.box_lo[k]).is_finite());
    }
    let p = scratch().join(format!("roundtrip-{:?}.dump", std::thread::current().id()));
    write_dump(&p, s).map_err(|e| TestCaseError::fail(format!("accepted snapshot cannot be written back: {e}")))?;
    let back = read_dump(&p).map_err(|e| TestCaseError::fail(format!("written snapshot does not read back: {e}")))?;
    prop_assert_eq!(&back, s);
    Ok(())
}

/// A small simulation with contacts and a ledger, checkpointed once.
fn valid_checkpoint() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        let mut sim = crate::common::simulation(crate::common::aggregate(8, 3, 2.0, 1e6), ContactOptions::default(), 5e-11);
        sim.track_energy();
        sim.run(20);
        assert!(sim.pairs.contacts() > 0);
        let p = scratch().join("valid.ckpt");
        write_checkpoint(&p, &sim, &ContactOptions::default(), "key").unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(read_checkpoint(&p, "key").is_ok(), "the unmutated checkpoint reads back");
        bytes
    })
}

/// Every other format number in the (unsummed) header is refused, the previous formats 6, 5 and
/// 4 included: a format 7 payload read as 6 leaves its large-grain flag unread, read as 5 also
/// its wrap schedule, read as 4 also its skins.
#[test]
fn a_checkpoint_with_another_format_number_is_refused() {
    let original = valid_checkpoint();
    assert_eq!(u32::from_le_bytes(original[8..12].try_into().unwrap()), engine::io::checkpoint::FORMAT_VERSION);
    for version in [0u32, 3, 4, 5, 6, 8, 1 << 31] {
        let mut bytes = original.to_vec();
        bytes[8..12].copy_from_slice(&version.to_le_bytes());
        let p = scratch_file(&format!("version-{version}.ckpt"), &bytes);
        assert!(read_checkpoint(&p, "key").is_err(), "format {version} was accepted");
    }
}

/// Mutations of a binary file: flip one bit, overwrite a run of bytes, truncate, append.
#[derive(Clone, Debug)]
enum BinEdit {
    Flip(usize, u8),
    Overwrite(usize, Vec<u8>),
    Truncate(usize),
    Append(Vec<u8>),
}

fn bin_edit() -> impl Strategy<Value = BinEdit> {
    prop_oneof![
        (any::<usize>(), 0..8u8).prop_map(|(i, b)| BinEdit::Flip(i, b)),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..16)).prop_map(|(i, v)| BinEdit::Overwrite(i, v)),
        any::<usize>().prop_map(BinEdit::Truncate),
        proptest::collection::vec(any::<u8>(), 1..16).prop_map(BinEdit::Append),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// `read_dump` and `read_dump_frames` on arbitrary bytes return (never panic); anything
    /// accepted is a consistent snapshot.
    #[test]
    fn dump_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let p = scratch_file("arbitrary.dump", &bytes);
        if let Ok(s) = read_dump(&p) {
            check_accepted(&s)?;
        }
        let _ = read_dump_frames(&p);
    }

    /// The same on a valid dump (ours, or another program's layout) after up to 5 edits: no panic,
    /// and whatever is accepted is consistent, finite and round-trips exactly through `write_dump`.
    #[test]
    fn dump_reader_never_panics_on_mutated_dumps(scaled in any::<bool>(), edits in proptest::collection::vec(edit(), 1..6)) {
        let mut bytes = if scaled { SCALED_DUMP.as_bytes().to_vec() } else { valid_dump().to_vec() };
        for e in &edits {
            apply(&mut bytes, e);
        }
        let p = scratch_file("mutated.dump", &bytes);
        if let Ok(s) = read_dump(&p) {
            check_accepted(&s)?;
        }
        if let Ok(frames) = read_dump_frames(&p) {
            for s in &frames {
                check_accepted(s)?;
            }
        }
    }

    /// `read_checkpoint` on a mutated checkpoint never panics and refuses every mutation (CRC-32
    /// of the payload, length and magic checks).
    #[test]
    fn checkpoint_reader_refuses_every_mutation(e in bin_edit()) {
        let original = valid_checkpoint();
        let mut bytes = original.to_vec();
        match &e {
            BinEdit::Flip(i, b) => bytes[i % original.len()] ^= 1 << b,
            BinEdit::Overwrite(i, v) => {
                let i = i % original.len();
                let j = (i + v.len()).min(bytes.len());
                bytes[i..j].copy_from_slice(&v[..j - i]);
            }
            BinEdit::Truncate(i) => bytes.truncate(i % original.len()),
            BinEdit::Append(v) => bytes.extend_from_slice(v),
        }
        prop_assume!(bytes != original);
        let p = scratch_file("mutated.ckpt", &bytes);
        let result = read_checkpoint(&p, "key");
        prop_assert!(result.is_err(), "mutation {e:?} was accepted");
    }
}
