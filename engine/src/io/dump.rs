//! LAMMPS text dumps: read (columns found by name) and atomic write (interfaces.md, "Snapshot
//! and target files").
//!
//! Reading is strict: every malformed input (missing `ITEM:` line, wrong count, non-numeric or
//! non-finite value, truncated file) is an [`EngineError::Input`] whose reason names the line
//! number and the problem; nothing panics. Columns are located by name, so extra columns and any
//! column order are accepted; `id type x y z` are required (`xu yu zu` or scaled `xs ys zs` are
//! accepted in place of `x y z`). Velocities and angular velocities default to zero and the
//! radius to [`DEFAULT_RADIUS_M`] when their columns are absent (`diameter` is accepted too).
//!
//! Writing uses Rust's shortest round-trip representation (`{:e}`), so a written snapshot reads
//! back bit-exactly. [`write_dump`] writes to a temporary file in the destination directory and
//! renames it into place, so no half-written file is ever visible under the final name.

use std::collections::HashMap;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::EngineError;

/// Grain radius assumed when a dump has no `radius` (or `diameter`) column: the silica grains of
/// Planes et al. 2017 §2.1, R = 0.76 µm (physics.md §1).
pub const DEFAULT_RADIUS_M: f64 = 0.76e-6;

/// The `type` column value of target grains (interfaces.md).
pub const TYPE_TARGET: u8 = 1;
/// The `type` column value of projectile grains (interfaces.md).
pub const TYPE_PROJECTILE: u8 = 2;

/// One frame of a LAMMPS text dump, stored as parallel arrays (one entry per grain, in file order).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Snapshot {
    /// The `ITEM: TIMESTEP` value.
    pub timestep: u64,
    /// Lower box bounds (m).
    pub box_lo: [f64; 3],
    /// Upper box bounds (m).
    pub box_hi: [f64; 3],
    /// LAMMPS boundary flags per axis, e.g. `["pp", "pp", "ff"]`.
    pub boundary: [String; 3],
    /// Atom ids (unique within a frame).
    pub id: Vec<u64>,
    /// The `type` column: 1 target grain, 2 projectile grain.
    pub kind: Vec<u8>,
    /// Centre positions (m).
    pub pos: Vec<[f64; 3]>,
    /// Velocities (m/s); zero when the dump has no `vx vy vz`.
    pub vel: Vec<[f64; 3]>,
    /// Angular velocities (rad/s); zero when the dump has no `omegax omegay omegaz`.
    pub omega: Vec<[f64; 3]>,
    /// Radii (m); [`DEFAULT_RADIUS_M`] when the dump has no `radius` column.
    pub radius: Vec<f64>,
}

impl Snapshot {
    /// An empty snapshot with the given box, boundary `pp pp ff` (periodic x, y; free z).
    pub fn empty(timestep: u64, box_lo: [f64; 3], box_hi: [f64; 3]) -> Self {
        Self {
            timestep,
            box_lo,
            box_hi,
            boundary: ["pp".into(), "pp".into(), "ff".into()],
            ..Self::default()
        }
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when the snapshot holds no grain.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Box edge lengths (m).
    pub fn box_len(&self) -> [f64; 3] {
        [0, 1, 2].map(|k| self.box_hi[k] - self.box_lo[k])
    }

    /// Appends one grain.
    pub fn push(&mut self, id: u64, kind: u8, pos: [f64; 3], vel: [f64; 3], omega: [f64; 3], radius: f64) {
        self.id.push(id);
        self.kind.push(kind);
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(omega);
        self.radius.push(radius);
    }

    /// A copy holding only the grains for which `keep(index)` is true (order preserved).
    pub fn filtered(&self, mut keep: impl FnMut(usize) -> bool) -> Snapshot {
        let mut out = Snapshot { timestep: self.timestep, box_lo: self.box_lo, box_hi: self.box_hi, boundary: self.boundary.clone(), ..Snapshot::default() };
        for i in 0..self.len() {
            if keep(i) {
                out.push(self.id[i], self.kind[i], self.pos[i], self.vel[i], self.omega[i], self.radius[i]);
            }
        }
        out
    }

    /// Checks that all per-grain arrays have the same length.
    pub fn check_lengths(&self) -> Result<(), String> {
        let n = self.id.len();
        let lens = [self.kind.len(), self.pos.len(), self.vel.len(), self.omega.len(), self.radius.len()];
        if lens.iter().any(|&l| l != n) {
            return Err(format!("inconsistent snapshot arrays: {n} ids but lengths {lens:?} (kind, pos, vel, omega, radius)"));
        }
        Ok(())
    }
}

/// Reads the first frame of a dump file.
pub fn read_dump(path: &Path) -> Result<Snapshot, EngineError> {
    let text = read_text(path)?;
    let mut reader = FrameReader::new(&text, path);
    match reader.next_frame()? {
        Some(frame) => {
            // A count that is too small leaves atom lines behind; they must not pass silently.
            reader.expect_item_or_end()?;
            Ok(frame)
        }
        None => Err(reader.err(1, "empty file: no 'ITEM: TIMESTEP'")),
    }
}

/// Reads every frame of a dump (trajectory) file, in file order.
pub fn read_dump_frames(path: &Path) -> Result<Vec<Snapshot>, EngineError> {
    let text = read_text(path)?;
    let mut reader = FrameReader::new(&text, path);
    let mut frames = Vec::new();
    while let Some(frame) = reader.next_frame()? {
        frames.push(frame);
    }
    if frames.is_empty() {
        return Err(reader.err(1, "empty file: no 'ITEM: TIMESTEP'"));
    }
    Ok(frames)
}

/// Writes one frame (columns `id type x y z vx vy vz omegax omegay omegaz radius`) to `w`, for
/// trajectory files. Refuses non-finite values before writing anything.
pub fn write_dump_frame<W: Write>(w: &mut W, s: &Snapshot) -> Result<(), EngineError> {
    check_writable(s)?;
    write_frame_unchecked(w, s).map_err(|e| EngineError::io("writing dump frame", e))
}

/// Writes a single-frame dump atomically: a temporary file in the same directory is written,
/// flushed to disk and renamed onto `path`. On any error the temporary file is removed and
/// `path` is left as it was.
pub fn write_dump(path: &Path, s: &Snapshot) -> Result<(), EngineError> {
    check_writable(s)?;
    write_atomic(path, |w| write_frame_unchecked(w, s))
}

/// Writes a file atomically (temporary file in the same directory, then rename), calling `body`
/// to produce the content. Used for dumps and for the analysis' CSV files.
pub fn write_atomic(path: &Path, body: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<(), EngineError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let context = || format!("writing {}", path.display());
    let file_name = path
        .file_name()
        .ok_or_else(|| EngineError::io(context(), std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{}",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| -> std::io::Result<()> {
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        body(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(EngineError::io(context(), e));
    }
    Ok(())
}

fn check_writable(s: &Snapshot) -> Result<(), EngineError> {
    let bad = |grain: u64, cause: String| EngineError::Unstable { step: s.timestep, grain, cause };
    s.check_lengths().map_err(|c| bad(0, c))?;
    for k in 0..3 {
        if !(s.box_lo[k].is_finite() && s.box_hi[k].is_finite()) {
            return Err(bad(0, format!("non-finite box bound on axis {k}")));
        }
        if s.boundary[k].is_empty() || s.boundary[k].contains(char::is_whitespace) {
            return Err(bad(0, format!("invalid boundary flag '{}' on axis {k}", s.boundary[k])));
        }
    }
    for i in 0..s.len() {
        let values = s.pos[i].iter().chain(&s.vel[i]).chain(&s.omega[i]).chain(std::iter::once(&s.radius[i]));
        if values.clone().any(|v| !v.is_finite()) {
            return Err(bad(s.id[i], "non-finite position, velocity, angular velocity or radius; not written".into()));
        }
    }
    Ok(())
}

fn write_frame_unchecked<W: Write>(w: &mut W, s: &Snapshot) -> std::io::Result<()> {
    writeln!(w, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}", s.timestep, s.len())?;
    writeln!(w, "ITEM: BOX BOUNDS {} {} {}", s.boundary[0], s.boundary[1], s.boundary[2])?;
    for k in 0..3 {
        writeln!(w, "{:e} {:e}", s.box_lo[k], s.box_hi[k])?;
    }
    writeln!(w, "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius")?;
    for i in 0..s.len() {
        let (p, v, o) = (s.pos[i], s.vel[i], s.omega[i]);
        writeln!(
            w,
            "{} {} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}",
            s.id[i], s.kind[i], p[0], p[1], p[2], v[0], v[1], v[2], o[0], o[1], o[2], s.radius[i]
        )?;
    }
    Ok(())
}

fn read_text(path: &Path) -> Result<String, EngineError> {
    let bytes = fs::read(path).map_err(|e| EngineError::Input { path: path.display().to_string(), reason: format!("cannot read: {e}") })?;
    String::from_utf8(bytes).map_err(|e| EngineError::Input {
        path: path.display().to_string(),
        reason: format!("not a text dump (invalid UTF-8 at byte {})", e.utf8_error().valid_up_to()),
    })
}

/// Box lower bounds, upper bounds and boundary flags.
type Bounds = ([f64; 3], [f64; 3], [String; 3]);

/// How positions are given in the file.
#[derive(Clone, Copy)]
enum PosKind {
    /// `x y z` or unwrapped `xu yu zu`: metres.
    Absolute,
    /// `xs ys zs`: fractions of the box edge.
    Scaled,
}

/// Column indices of the quantities we read.
struct Columns {
    count: usize,
    id: usize,
    kind: usize,
    pos: [usize; 3],
    pos_kind: PosKind,
    vel: Option<[usize; 3]>,
    omega: Option<[usize; 3]>,
    radius: Option<(usize, f64)>,
}

/// Line-by-line parser of one or more frames.
struct FrameReader<'a> {
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    path: &'a Path,
    /// Line number (1-based) of the last line consumed.
    last: usize,
    /// Length of the whole text (bytes): bounds how many atom lines it can hold.
    text_len: usize,
}

impl<'a> FrameReader<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        Self { lines: text.lines().enumerate().peekable(), path, last: 0, text_len: text.len() }
    }

    fn err(&self, line: usize, reason: impl std::fmt::Display) -> EngineError {
        EngineError::Input { path: self.path.display().to_string(), reason: format!("line {line}: {reason}") }
    }

    /// Next line as (1-based number, trimmed text); `what` names what was expected, for the error.
    fn next_line(&mut self, what: &str) -> Result<(usize, &'a str), EngineError> {
        match self.lines.next() {
            Some((i, l)) => {
                self.last = i + 1;
                Ok((i + 1, l.trim()))
            }
            None => Err(self.err(self.last + 1, format!("file ends where {what} was expected (truncated file)"))),
        }
    }

    /// Skips blank lines; true when the end of the file is reached.
    fn skip_blank(&mut self) -> bool {
        while let Some((_, l)) = self.lines.peek() {
            if !l.trim().is_empty() {
                return false;
            }
            let (i, _) = self.lines.next().unwrap_or_default();
            self.last = i + 1;
        }
        true
    }

    /// After a frame: either the end of the file or the start of another `ITEM:` block.
    fn expect_item_or_end(&mut self) -> Result<(), EngineError> {
        if self.skip_blank() {
            return Ok(());
        }
        let stray = self.lines.peek().filter(|(_, l)| !l.trim_start().starts_with("ITEM:")).map(|&(i, _)| i + 1);
        match stray {
            Some(ln) => Err(self.err(ln, "unexpected data after the last atom line (NUMBER OF ATOMS too small?)")),
            None => Ok(()),
        }
    }

    fn next_frame(&mut self) -> Result<Option<Snapshot>, EngineError> {
        if self.skip_blank() {
            return Ok(None);
        }
        let mut timestep: Option<u64> = None;
        let mut count: Option<usize> = None;
        let mut bounds: Option<Bounds> = None;
        loop {
            let (ln, line) = self.next_line("an 'ITEM:' line")?;
            let Some(item) = line.strip_prefix("ITEM:").map(str::trim) else {
                return Err(self.err(ln, format!("expected an 'ITEM:' line, found '{}'", clip(line))));
            };
            if item == "TIMESTEP" {
                let (ln, v) = self.next_line("the timestep")?;
                timestep = Some(v.parse().map_err(|_| self.err(ln, format!("timestep '{}' is not a non-negative integer", clip(v))))?);
            } else if item == "NUMBER OF ATOMS" {
                let (ln, v) = self.next_line("the number of atoms")?;
                count = Some(v.parse().map_err(|_| self.err(ln, format!("number of atoms '{}' is not a non-negative integer", clip(v))))?);
            } else if let Some(flags) = item.strip_prefix("BOX BOUNDS") {
                bounds = Some(self.parse_bounds(ln, flags)?);
            } else if item == "TIME" || item == "UNITS" {
                self.next_line(item)?; // one value line, not needed
            } else if let Some(header) = item.strip_prefix("ATOMS") {
                if timestep.is_none() {
                    return Err(self.err(ln, "missing 'ITEM: TIMESTEP' before 'ITEM: ATOMS'"));
                }
                let Some(count) = count else {
                    return Err(self.err(ln, "missing 'ITEM: NUMBER OF ATOMS' before 'ITEM: ATOMS'"));
                };
                let Some((lo, hi, boundary)) = bounds else {
                    return Err(self.err(ln, "missing 'ITEM: BOX BOUNDS' before 'ITEM: ATOMS'"));
                };
                let cols = self.parse_columns(ln, header)?;
                let mut snap = Snapshot { timestep: timestep.unwrap_or(0), box_lo: lo, box_hi: hi, boundary, ..Snapshot::default() };
                self.parse_atoms(&cols, count, &mut snap)?;
                return Ok(Some(snap));
            } else {
                return Err(self.err(ln, format!("unknown item 'ITEM: {}'", clip(item))));
            }
        }
    }

    fn parse_bounds(&mut self, ln: usize, flags: &str) -> Result<Bounds, EngineError> {
        let flags: Vec<&str> = flags.split_whitespace().collect();
        if flags.iter().any(|f| matches!(*f, "xy" | "xz" | "yz" | "abc")) {
            return Err(self.err(ln, "triclinic boxes are not supported (orthogonal box expected)"));
        }
        let boundary: [String; 3] = match flags.len() {
            0 => ["pp".into(), "pp".into(), "pp".into()], // old LAMMPS dumps carry no flags
            3 => [flags[0].into(), flags[1].into(), flags[2].into()],
            n => return Err(self.err(ln, format!("expected 3 boundary flags after 'BOX BOUNDS', found {n}"))),
        };
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        for k in 0..3 {
            let (ln, line) = self.next_line("a box-bounds line")?;
            let mut it = line.split_ascii_whitespace();
            let (Some(a), Some(b), None) = (it.next(), it.next(), it.next()) else {
                return Err(self.err(ln, format!("expected two numbers 'lo hi' for the box on axis {}, found '{}'", axis(k), clip(line))));
            };
            lo[k] = parse_finite(a).map_err(|r| self.err(ln, format!("box {}lo: {r}", axis(k))))?;
            hi[k] = parse_finite(b).map_err(|r| self.err(ln, format!("box {}hi: {r}", axis(k))))?;
            if hi[k] <= lo[k] {
                return Err(self.err(ln, format!("box on axis {} has hi {} <= lo {}", axis(k), hi[k], lo[k])));
            }
            if !(hi[k] - lo[k]).is_finite() {
                return Err(self.err(ln, format!("box on axis {} is infinitely long ({} to {})", axis(k), lo[k], hi[k])));
            }
        }
        Ok((lo, hi, boundary))
    }

    fn parse_columns(&self, ln: usize, header: &str) -> Result<Columns, EngineError> {
        let names: Vec<&str> = header.split_whitespace().collect();
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, n) in names.iter().enumerate() {
            if index.insert(n, i).is_some() {
                return Err(self.err(ln, format!("column '{n}' appears twice")));
            }
        }
        let find = |n: &str| index.get(n).copied();
        let need = |n: &str| find(n).ok_or_else(|| self.err(ln, format!("required column '{n}' is missing (need id type x y z)")));
        let triple = |a: &str, b: &str, c: &str| -> Result<Option<[usize; 3]>, EngineError> {
            match (find(a), find(b), find(c)) {
                (Some(i), Some(j), Some(k)) => Ok(Some([i, j, k])),
                (None, None, None) => Ok(None),
                _ => Err(self.err(ln, format!("columns '{a} {b} {c}' must be all present or all absent"))),
            }
        };
        let id = need("id")?;
        let kind = need("type")?;
        let (pos, pos_kind) = if let Some(p) = triple("x", "y", "z")? {
            (p, PosKind::Absolute)
        } else if let Some(p) = triple("xu", "yu", "zu")? {
            (p, PosKind::Absolute)
        } else if let Some(p) = triple("xs", "ys", "zs")? {
            (p, PosKind::Scaled)
        } else {
            return Err(self.err(ln, "required columns 'x y z' are missing (need id type x y z)"));
        };
        let radius = match (find("radius"), find("diameter")) {
            (Some(i), _) => Some((i, 1.0)),
            (None, Some(i)) => Some((i, 0.5)),
            (None, None) => None,
        };
        Ok(Columns { count: names.len(), id, kind, pos, pos_kind, vel: triple("vx", "vy", "vz")?, omega: triple("omegax", "omegay", "omegaz")?, radius })
    }

    fn parse_atoms(&mut self, cols: &Columns, count: usize, s: &mut Snapshot) -> Result<(), EngineError> {
        // Reserve from the declared count, but never trust it for more than the file can hold
        // (an atom line takes at least 10 bytes, "1 1 0 0 0\n").
        let cap = count.min(10_000_000).min(self.text_len / 10 + 1);
        s.id.reserve(cap);
        s.kind.reserve(cap);
        s.pos.reserve(cap);
        s.vel.reserve(cap);
        s.omega.reserve(cap);
        s.radius.reserve(cap);
        let mut seen: HashMap<u64, usize> = HashMap::with_capacity(cap);
        let mut tok: Vec<&str> = Vec::with_capacity(cols.count);
        let len = s.box_len();
        for k in 0..count {
            let Some((i, raw)) = self.lines.next() else {
                return Err(self.err(self.last + 1, format!("file ends after {k} of {count} atom lines (truncated file)")));
            };
            let ln = i + 1;
            self.last = ln;
            tok.clear();
            tok.extend(raw.split_ascii_whitespace());
            if tok.len() != cols.count {
                if tok.first().is_some_and(|t| t.starts_with("ITEM:")) {
                    return Err(self.err(ln, format!("found 'ITEM:' after {k} of {count} atom lines (NUMBER OF ATOMS too large?)")));
                }
                return Err(self.err(ln, format!("expected {} columns, found {}", cols.count, tok.len())));
            }
            let id: u64 = tok[cols.id].parse().map_err(|_| self.err(ln, format!("id '{}' is not a non-negative integer", clip(tok[cols.id]))))?;
            let kind: u8 = match tok[cols.kind].parse::<u8>() {
                Ok(t) if t >= 1 => t,
                _ => return Err(self.err(ln, format!("type '{}' is not an integer in 1..=255", clip(tok[cols.kind])))),
            };
            if let Some(first) = seen.insert(id, ln) {
                return Err(self.err(ln, format!("duplicate atom id {id} (first on line {first})")));
            }
            let num = |c: usize, name: &str| parse_finite(tok[c]).map_err(|r| self.err(ln, format!("column '{name}': {r}")));
            let mut pos = [num(cols.pos[0], "x")?, num(cols.pos[1], "y")?, num(cols.pos[2], "z")?];
            if let PosKind::Scaled = cols.pos_kind {
                for a in 0..3 {
                    pos[a] = s.box_lo[a] + pos[a] * len[a];
                    if !pos[a].is_finite() {
                        return Err(self.err(ln, format!("scaled coordinate '{}' lies infinitely far outside the box", clip(tok[cols.pos[a]]))));
                    }
                }
            }
            let vel = match cols.vel {
                Some(c) => [num(c[0], "vx")?, num(c[1], "vy")?, num(c[2], "vz")?],
                None => [0.0; 3],
            };
            let omega = match cols.omega {
                Some(c) => [num(c[0], "omegax")?, num(c[1], "omegay")?, num(c[2], "omegaz")?],
                None => [0.0; 3],
            };
            let radius = match cols.radius {
                Some((c, f)) => {
                    let r = num(c, "radius")? * f;
                    if r <= 0.0 {
                        return Err(self.err(ln, format!("radius {r} is not positive")));
                    }
                    r
                }
                None => DEFAULT_RADIUS_M,
            };
            s.push(id, kind, pos, vel, omega, radius);
        }
        Ok(())
    }
}

fn axis(k: usize) -> char {
    ['x', 'y', 'z'][k]
}

/// The first 40 characters of a token, for error messages.
fn clip(s: &str) -> String {
    if s.chars().count() > 40 { format!("{}...", s.chars().take(40).collect::<String>()) } else { s.to_string() }
}

fn parse_finite(tok: &str) -> Result<f64, String> {
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("'{}' is not finite", clip(tok))),
        Err(_) => Err(format!("'{}' is not a number", clip(tok))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn sample(n: usize, seed: u64) -> Snapshot {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut s = Snapshot::empty(1234, [0.0, -1e-5, 1.5e-7], [7.07e-5, 6.07e-5, 1.23456789e-4]);
        let mut v = || {
            // Mix magnitudes and signs, including values without a short decimal form.
            let m: f64 = rng.random::<f64>() - 0.5;
            m * 10f64.powi(rng.random_range(-12..4))
        };
        for i in 0..n {
            s.push(
                (i as u64) * 7 + 1,
                if i % 5 == 0 { 2 } else { 1 },
                [v(), v(), v()],
                [v(), v(), -0.0],
                [v(), 0.0, v()],
                0.76e-6 * (1.0 + 1e-3 * (i as f64)),
            );
        }
        s
    }

    fn write_text(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        fs::write(&p, text).unwrap();
        p
    }

    fn input_reason(r: Result<Snapshot, EngineError>) -> String {
        match r {
            Err(EngineError::Input { reason, .. }) => reason,
            other => panic!("expected an Input error, got {other:?}"),
        }
    }

    #[test]
    fn write_read_round_trip_is_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        let s = sample(500, 7);
        let p = dir.path().join("a.dump");
        write_dump(&p, &s).unwrap();
        let r = read_dump(&p).unwrap();
        // Bit-exact: compare the raw bits of every float, so -0.0 vs 0.0 would also fail.
        assert_eq!(r.id, s.id);
        assert_eq!(r.kind, s.kind);
        assert_eq!(r.timestep, s.timestep);
        assert_eq!(r.boundary, s.boundary);
        let bits = |a: &[[f64; 3]]| a.iter().flat_map(|x| x.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&r.pos), bits(&s.pos));
        assert_eq!(bits(&r.vel), bits(&s.vel));
        assert_eq!(bits(&r.omega), bits(&s.omega));
        assert_eq!(r.radius.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), s.radius.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert_eq!(r.box_lo.map(f64::to_bits), s.box_lo.map(f64::to_bits));
        assert_eq!(r.box_hi.map(f64::to_bits), s.box_hi.map(f64::to_bits));
        // No temporary file is left next to the result.
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.dump")]);
    }

    #[test]
    fn trajectory_frames_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let (a, mut b) = (sample(30, 1), sample(20, 2));
        b.timestep = 99;
        let p = dir.path().join("traj.dump");
        let mut f = File::create(&p).unwrap();
        write_dump_frame(&mut f, &a).unwrap();
        write_dump_frame(&mut f, &b).unwrap();
        drop(f);
        let frames = read_dump_frames(&p).unwrap();
        assert_eq!(frames, vec![a.clone(), b]);
        assert_eq!(read_dump(&p).unwrap(), a);
    }

    #[test]
    fn columns_by_name_any_order_with_extras_and_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let text = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n0 1e-5\n0 2e-5\n-1e-6 3e-5\n\
                    ITEM: ATOMS c_pe z type id y x\n0.5 3e-6 2 10 2e-6 1e-6\n-1 6e-6 1 3 5e-6 4e-6 \n";
        let s = read_dump(&write_text(dir.path(), "a.dump", text)).unwrap();
        assert_eq!(s.id, vec![10, 3]);
        assert_eq!(s.kind, vec![2, 1]);
        assert_eq!(s.pos, vec![[1e-6, 2e-6, 3e-6], [4e-6, 5e-6, 6e-6]]);
        assert_eq!(s.vel, vec![[0.0; 3]; 2]);
        assert_eq!(s.omega, vec![[0.0; 3]; 2]);
        assert_eq!(s.radius, vec![DEFAULT_RADIUS_M; 2]);
        assert_eq!(s.box_lo, [0.0, 0.0, -1e-6]);
        assert_eq!(s.boundary, ["pp".to_string(), "pp".into(), "ff".into()]);
        // Scaled coordinates and a diameter column.
        let text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp ff\n0 2\n0 4\n1 3\nITEM: ATOMS id type xs ys zs diameter\n1 1 0.5 0.25 0.5 2e-6\n";
        let s = read_dump(&write_text(dir.path(), "b.dump", text)).unwrap();
        assert_eq!(s.pos, vec![[1.0, 1.0, 2.0]]);
        assert_eq!(s.radius, vec![1e-6]);
    }

    #[test]
    fn malformed_inputs_name_the_line_and_problem() {
        let dir = tempfile::tempdir().unwrap();
        let head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z\n";
        let cases: Vec<(String, &str, &str)> = vec![
            (String::new(), "line 1", "empty file"),
            (format!("{head}1 1 0 0 0\n"), "line 11", "file ends after 1 of 2"),
            (format!("{head}1 1 0 0 0\n2 1 0 zero 0\n"), "line 11", "column 'y': 'zero' is not a number"),
            (format!("{head}1 1 0 0 0\n2 1 0 0 nan\n"), "line 11", "'nan' is not finite"),
            (format!("{head}1 1 0 0 0\n2 1 0 0 inf\n"), "line 11", "not finite"),
            (format!("{head}1 1 0 0 0\n2 1 0 0\n"), "line 11", "expected 5 columns, found 4"),
            (format!("{head}1 1 0 0 0\n1 1 0 0 0\n"), "line 11", "duplicate atom id 1 (first on line 10)"),
            (format!("{head}1 0 0 0 0\n2 1 0 0 0\n"), "line 10", "type '0'"),
            (format!("{head}-1 1 0 0 0\n2 1 0 0 0\n"), "line 10", "id '-1'"),
            (format!("{head}1 1 0 0 0\n2 1 0 0 0\n3 1 0 0 0\n"), "line 12", "unexpected data after the last atom line"),
            (head.replace("ITEM: ATOMS id type x y z", "ITEM: ATOMS id type x y"), "line 9", "'x y z' must be all present"),
            (head.replace("ITEM: ATOMS id type", "ITEM: ATOMS id"), "line 9", "required column 'type'"),
            (head.replace("ITEM: NUMBER OF ATOMS\n2\n", ""), "line 7", "missing 'ITEM: NUMBER OF ATOMS'"),
            (head.replace("ITEM: TIMESTEP\n0\n", ""), "line 7", "missing 'ITEM: TIMESTEP'"),
            (head.replace("0 1\n0 1\n0 1\n", "0 1\n0 1\n1 0\n"), "line 8", "hi 0 <= lo 1"),
            (head.replace("0 1\n0 1\n0 1\n", "0 1\n0 1\n"), "line 8", "expected two numbers"),
            (head.replace("NUMBER OF ATOMS\n2", "NUMBER OF ATOMS\nmany"), "line 4", "'many' is not a non-negative integer"),
            (head.replace("BOX BOUNDS pp pp ff", "BOX BOUNDS xy xz yz pp pp ff"), "line 5", "triclinic"),
            ("hello\n".to_string(), "line 1", "expected an 'ITEM:' line"),
            (format!("{head}1 1 0 0 0\nITEM: TIMESTEP\n"), "line 11", "NUMBER OF ATOMS too large"),
            (head.to_string(), "line 10", "file ends after 0 of 2"),
        ];
        for (k, (text, line, what)) in cases.into_iter().enumerate() {
            let p = write_text(dir.path(), &format!("bad{k}.dump"), &text);
            let reason = input_reason(read_dump(&p));
            assert!(reason.starts_with(&format!("{line}:")), "case {k}: reason '{reason}' should start with '{line}:'");
            assert!(reason.contains(what), "case {k}: reason '{reason}' should contain '{what}'");
        }
        // Unreadable and non-UTF-8 files are input errors too.
        assert!(input_reason(read_dump(&dir.path().join("missing.dump"))).contains("cannot read"));
        fs::write(dir.path().join("bin.dump"), [0xff, 0xfe, 0x00]).unwrap();
        assert!(input_reason(read_dump(&dir.path().join("bin.dump"))).contains("invalid UTF-8"));
    }

    #[test]
    fn non_finite_snapshot_is_refused_and_old_file_kept() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.dump");
        let good = sample(10, 3);
        write_dump(&p, &good).unwrap();
        let mut bad = good.clone();
        bad.vel[4][1] = f64::NAN;
        match write_dump(&p, &bad) {
            Err(EngineError::Unstable { grain, .. }) => assert_eq!(grain, bad.id[4]),
            other => panic!("expected Unstable, got {other:?}"),
        }
        assert_eq!(read_dump(&p).unwrap(), good);
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left behind");
        // A destination in a missing directory fails with an I/O error and leaves nothing.
        assert!(matches!(write_dump(&dir.path().join("no/such/dir/a.dump"), &good), Err(EngineError::Io { .. })));
    }
}
