//! Versioned, checksummed binary checkpoints: the complete state of a [`Simulation`] (grains with
//! their last forces, the pair list with every contact history, the step, the energy ledger), so
//! that a resumed run continues bit for bit where it stopped.
//!
//! Layout (little endian): magic `IMPACTCK`, format version (u32), payload length (u64), CRC-32
//! of the payload (u32), payload. The payload begins with a caller-supplied `run_key` (the hash
//! of the run's parameters), so a checkpoint is never resumed into a different run. Files are
//! written to a temporary name, synced, then renamed: a crash leaves either the old or the new
//! checkpoint, never a torn one.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::contact::{ContactHistory, ContactOptions, Vec3};
use crate::domain::Domain;
use crate::error::EngineError;
use crate::grains::Grains;
use crate::material::{AdhesionPreset, Material};
use crate::neighbor::{Pair, SavedList, WrapSchedule};
use crate::large_grain::{LargeGrain, LargePair};
use crate::pipeline::{EnergyLedger, Simulation, StepSettings};

const MAGIC: &[u8; 8] = b"IMPACTCK";
/// Bump when the payload layout changes.
pub const FORMAT_VERSION: u32 = 7;
/// The oldest format still read: 3 lacks the sleep state and the ledger's sleep term (read as
/// no sleep and zero); 3 and 4 lack the per-grain skins (read as the uniform skins that those
/// engines used, and the classic skin from then on: the trajectory is the same bits); 3 to 5
/// lack the wrap schedule (read as the pair list's reference positions, which is what it is for
/// a classic list: the engines that wrote them wrapped at that list's cell searches); 3 to 6 lack
/// the large grain (none).
const OLDEST_READABLE: u32 = 3;

/// Writes a checkpoint of `sim` to `path` atomically.
pub fn write_checkpoint(path: &Path, sim: &Simulation, options: &ContactOptions, run_key: &str) -> Result<(), EngineError> {
    let mut w = Writer::default();
    w.bytes(run_key.as_bytes());
    encode_material(&mut w, &sim.material);
    w.bytes(serde_json::to_string(options).expect("options serialise").as_bytes());
    w.f64(sim.domain.period_x_m);
    w.f64(sim.domain.period_y_m);
    w.f64(sim.settings.dt_s);
    w.f64(sim.settings.skin_m);
    w.f64(sim.settings.candidate_skin_m);
    w.u64(sim.step);
    w.u64(sim.pairs.builds);
    w.u64(sim.pairs.searches);
    let g = &sim.grains;
    w.u64(g.len() as u64);
    for k in 0..g.len() {
        w.u64(g.id[k]);
        w.u8(g.kind[k]);
        for v in [&g.pos[k], &g.vel[k], &g.omega[k], &g.force[k], &g.torque[k], &sim.pairs.reference_pos[k], &sim.pairs.candidate_pos[k]] {
            w.vec3(v);
        }
    }
    w.u64(sim.pairs.candidates.len() as u64);
    for p in &sim.pairs.candidates {
        w.u32(p.i);
        w.u32(p.j);
        w.u8(p.shift[0] as u8);
        w.u8(p.shift[1] as u8);
    }
    w.u64(sim.pairs.pairs.len() as u64);
    for (p, h) in sim.pairs.pairs.iter().zip(&sim.pairs.history) {
        w.u32(p.i);
        w.u32(p.j);
        w.u8(p.shift[0] as u8);
        w.u8(p.shift[1] as u8);
        encode_history(&mut w, h);
    }
    match &sim.ledger {
        None => w.u8(0),
        Some(l) => {
            w.u8(1);
            for x in [l.damping_j, l.sliding_yield_j, l.rolling_yield_j, l.twisting_yield_j, l.break_loss_j, l.stiffness_work_j, l.sleep_removed_j] {
                w.f64(x);
            }
        }
    }
    match &sim.sleep {
        None => w.u8(0),
        Some(sl) => {
            w.u8(1);
            w.bytes(serde_json::to_string(&sl.settings).expect("sleep settings serialise").as_bytes());
            w.u64(sl.wakes);
            w.bytes(&sl.state);
            for (&q, x) in sl.quiet.iter().zip(&sl.check_pos) {
                w.u32(q as u32);
                w.vec3(x);
            }
        }
    }
    // Format 5: the velocity-adaptive skins.
    w.f64(sim.settings.skin_reach_steps);
    w.f64(sim.settings.candidate_reach_steps);
    for (&h, &big_h) in sim.pairs.half_skin_m.iter().zip(&sim.pairs.candidate_half_skin_m) {
        w.f64(h);
        w.f64(big_h);
    }
    // Format 6: the wrap schedule.
    w.u64(sim.wrap.wraps);
    for (b, x) in sim.wrap.build_pos.iter().zip(&sim.wrap.wrap_pos) {
        w.vec3(b);
        w.vec3(x);
    }
    // Format 7: the large grain (crate::large_grain).
    match &sim.large_grain {
        None => w.u8(0),
        Some(large) => {
            w.u8(1);
            w.u64(large.index as u64);
            w.f64(large.radius_m);
            w.u64(large.pairs.len() as u64);
            for p in &large.pairs {
                w.u32(p.j);
                encode_history(&mut w, &p.history);
            }
        }
    }
    let payload = w.0;
    let mut file = Vec::with_capacity(payload.len() + 24);
    file.extend_from_slice(MAGIC);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    file.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    file.extend_from_slice(&payload);
    atomic_write(path, &file)
}

/// Writes `bytes` to `path` atomically (synced temporary file in the same directory, then a
/// rename), through the one implementation in [`crate::io::dump::write_atomic`].
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), EngineError> {
    crate::io::dump::write_atomic(path, |w| w.write_all(bytes))
}

/// Reads and verifies a checkpoint; rebuilds the simulation exactly as it was. Fails with an
/// input error on a wrong magic, version, length, checksum or run key.
pub fn read_checkpoint(path: &Path, run_key: &str) -> Result<(Simulation, ContactOptions), EngineError> {
    let bad = |reason: String| EngineError::Input { path: path.display().to_string(), reason };
    let data = fs::read(path).map_err(|e| EngineError::io(format!("reading {}", path.display()), e))?;
    if data.len() < 24 || &data[..8] != MAGIC {
        return Err(bad("not a checkpoint (bad magic)".into()));
    }
    let version = u32::from_le_bytes(data[8..12].try_into().unwrap());
    if !(OLDEST_READABLE..=FORMAT_VERSION).contains(&version) {
        return Err(bad(format!("checkpoint format {version}, this engine reads {OLDEST_READABLE}..={FORMAT_VERSION}")));
    }
    let len = u64::from_le_bytes(data[12..20].try_into().unwrap()) as usize;
    let crc = u32::from_le_bytes(data[20..24].try_into().unwrap());
    let payload = &data[24..];
    if payload.len() != len {
        return Err(bad(format!("truncated: payload {} of {len} bytes", payload.len())));
    }
    if crc32fast::hash(payload) != crc {
        return Err(bad("checksum mismatch (corrupted)".into()));
    }
    let mut r = Reader { data: payload, at: 0 };
    let decode = |r: &mut Reader| -> Option<(Simulation, ContactOptions, String)> {
        let key = String::from_utf8(r.bytes()?.to_vec()).ok()?;
        let material = decode_material(r)?;
        let options: ContactOptions = serde_json::from_slice(r.bytes()?).ok()?;
        let domain = Domain { period_x_m: r.f64()?, period_y_m: r.f64()? };
        let mut settings = StepSettings { dt_s: r.f64()?, skin_m: r.f64()?, candidate_skin_m: r.f64()?, ..StepSettings::default() };
        let step = r.u64()?;
        let builds = r.u64()?;
        let searches = r.u64()?;
        let n = r.u64()? as usize;
        // Counts come from the file: bound them by what the payload can hold (a grain takes 157
        // bytes, a pair 10 or 74) so a bad count is an error, never a huge allocation.
        if n > r.remaining() / 157 {
            return None;
        }
        let mut g = Grains::default();
        let (mut reference, mut candidate_pos) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            let (id, kind) = (r.u64()?, r.u8()?);
            let (x, v, w, f, t, x0, xc) = (r.vec3()?, r.vec3()?, r.vec3()?, r.vec3()?, r.vec3()?, r.vec3()?, r.vec3()?);
            g.push(id, kind, x, v, w);
            *g.force.last_mut()? = f;
            *g.torque.last_mut()? = t;
            reference.push(x0);
            candidate_pos.push(xc);
        }
        let nc = r.u64()? as usize;
        if nc > r.remaining() / 10 {
            return None;
        }
        let mut candidates = Vec::with_capacity(nc);
        for _ in 0..nc {
            let (i, j) = (r.u32()?, r.u32()?);
            if i >= j || j as usize >= n {
                return None;
            }
            candidates.push(Pair { i, j, shift: [r.u8()? as i8, r.u8()? as i8] });
        }
        let np = r.u64()? as usize;
        if np > r.remaining() / 74 {
            return None;
        }
        let (mut pairs, mut history) = (Vec::with_capacity(np), Vec::with_capacity(np));
        for _ in 0..np {
            let (i, j) = (r.u32()?, r.u32()?);
            if i >= j || j as usize >= n {
                return None;
            }
            let shift = [r.u8()? as i8, r.u8()? as i8];
            pairs.push(Pair { i, j, shift });
            history.push(decode_history(r)?);
        }
        let ledger = match r.u8()? {
            0 => None,
            _ => Some(EnergyLedger {
                damping_j: r.f64()?,
                sliding_yield_j: r.f64()?,
                rolling_yield_j: r.f64()?,
                twisting_yield_j: r.f64()?,
                break_loss_j: r.f64()?,
                stiffness_work_j: r.f64()?,
                sleep_removed_j: if version >= 4 { r.f64()? } else { 0.0 },
            }),
        };
        let sleep = match if version >= 4 { r.u8()? } else { 0 } {
            0 => None,
            _ => {
                let settings: crate::sleep::SleepSettings = serde_json::from_slice(r.bytes()?).ok()?;
                let wakes = r.u64()?;
                let state = r.bytes()?.to_vec();
                if state.len() != n || state.iter().any(|&s| s > crate::sleep::AWAKE) || r.remaining() < 28 * n {
                    return None;
                }
                let mut sl = crate::sleep::Sleep::new(settings, &material, &g.pos).ok()?;
                for k in 0..n {
                    sl.quiet[k] = r.u32()?.min(u16::MAX as u32) as u16;
                    sl.check_pos[k] = r.vec3()?;
                }
                (sl.state, sl.wakes) = (state, wakes);
                Some(sl)
            }
        };
        let (mut half_skin_m, mut candidate_half_skin_m) = (vec![0.5 * settings.skin_m; n], vec![0.5 * settings.candidate_skin_m; n]);
        if version >= 5 {
            (settings.skin_reach_steps, settings.candidate_reach_steps) = (r.f64()?, r.f64()?);
            let skins_and_wraps = if version >= 6 { 16 * n + 8 + 48 * n } else { 16 * n };
            // Format 7 adds at least the large grain's flag.
            if (version >= 7 && r.remaining() <= skins_and_wraps) || (version < 7 && r.remaining() != skins_and_wraps) {
                return None;
            }
            for k in 0..n {
                (half_skin_m[k], candidate_half_skin_m[k]) = (r.f64()?, r.f64()?);
            }
        } else {
            settings = settings.with_classic_skins();
        }
        let wrap = if version >= 6 {
            let wraps = r.u64()?;
            let (mut build_pos, mut wrap_pos) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for _ in 0..n {
                build_pos.push(r.vec3()?);
                wrap_pos.push(r.vec3()?);
            }
            WrapSchedule::restore(build_pos, wrap_pos, wraps)
        } else {
            WrapSchedule::restore(reference.clone(), candidate_pos.clone(), searches)
        };
        let large = match if version >= 7 { r.u8()? } else { 0 } {
            0 => None,
            _ => {
                let (index, radius_m, count) = (r.u64()? as usize, r.f64()?, r.u64()? as usize);
                if index >= n || count > r.remaining() / 76 {
                    return None;
                }
                let mut large = LargeGrain::new(index, radius_m, &material, &options).ok()?;
                for _ in 0..count {
                    let j = r.u32()?;
                    if j as usize >= n || j as usize == index || large.pairs.last().is_some_and(|p| p.j >= j) {
                        return None;
                    }
                    large.pairs.push(LargePair { j, history: decode_history(r)? });
                }
                Some(large)
            }
        };
        // Nothing may be left over: a format 5 file relabelled 4 (one bit of the unsummed header)
        // would otherwise read without its tail of skins.
        if r.remaining() != 0 {
            return None;
        }
        settings.validate().ok()?;
        let law = crate::contact::ContactLaw::new(&material, &options).ok()?;
        let mut sim = Simulation::assemble(material, law, domain, g, settings);
        sim.step = step;
        sim.ledger = ledger;
        sim.sleep = sleep;
        sim.large_grain = large;
        let saved = SavedList { candidates, candidate_pos, candidate_half_skin_m, searches, pairs, history, reference_pos: reference, half_skin_m, builds };
        sim.pairs.restore(saved);
        sim.wrap = wrap;
        Some((sim, options, key))
    };
    let (sim, options, key) = decode(&mut r).ok_or_else(|| bad("malformed payload".into()))?;
    if key != run_key {
        return Err(bad(format!("belongs to another run (key {key}, expected {run_key})")));
    }
    Ok((sim, options))
}

/// A contact history: both springs, the twist, the contact radius and the damping force (72 bytes).
fn encode_history(w: &mut Writer, h: &ContactHistory) {
    w.vec3(&h.slide_m);
    w.vec3(&h.roll_m);
    w.f64(h.twist_rad);
    w.f64(h.contact_radius_m);
    w.f64(h.damping_force_n);
}

/// What [`encode_history`] wrote.
fn decode_history(r: &mut Reader) -> Option<ContactHistory> {
    Some(ContactHistory { slide_m: r.vec3()?, roll_m: r.vec3()?, twist_rad: r.f64()?, contact_radius_m: r.f64()?, damping_force_n: r.f64()? })
}

/// The checkpoint files in `dir` (`checkpoint-<step>.bin`), newest first.
pub fn list_checkpoints(dir: &Path) -> Vec<(u64, PathBuf)> {
    let mut out: Vec<(u64, PathBuf)> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let step = name.strip_prefix("checkpoint-")?.strip_suffix(".bin")?.parse().ok()?;
            Some((step, e.path()))
        })
        .collect();
    out.sort_by_key(|e| std::cmp::Reverse(e.0));
    out
}

/// Path of the checkpoint of `step` in `dir`.
pub fn checkpoint_path(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("checkpoint-{step:012}.bin"))
}

fn encode_material(w: &mut Writer, m: &Material) {
    for x in [m.grain_radius_m, m.youngs_modulus_pa, m.poisson_ratio, m.surface_energy_j_m2, m.density_kg_m3, m.dissipation_a_s, m.rolling_yield_distance_m] {
        w.f64(x);
    }
    w.u8(match m.adhesion {
        AdhesionPreset::Eq2 => 0,
        AdhesionPreset::DmtReduced => 1,
    });
}

fn decode_material(r: &mut Reader) -> Option<Material> {
    Some(Material {
        grain_radius_m: r.f64()?,
        youngs_modulus_pa: r.f64()?,
        poisson_ratio: r.f64()?,
        surface_energy_j_m2: r.f64()?,
        density_kg_m3: r.f64()?,
        dissipation_a_s: r.f64()?,
        rolling_yield_distance_m: r.f64()?,
        adhesion: match r.u8()? {
            0 => AdhesionPreset::Eq2,
            1 => AdhesionPreset::DmtReduced,
            _ => return None,
        },
    })
}

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    fn u32(&mut self, x: u32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn vec3(&mut self, v: &Vec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn remaining(&self) -> usize {
        self.data.len() - self.at
    }

    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let s = self.data.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn u8(&mut self) -> Option<u8> {
        Some(self.take(1)?[0])
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn vec3(&mut self) -> Option<Vec3> {
        Some(Vec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn bytes(&mut self) -> Option<&[u8]> {
        let n = self.u64()? as usize;
        self.take(n)
    }
}
