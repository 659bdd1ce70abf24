//! The second stage of parsing a study: the `Raw*` structs mirror the file (serde,
//! `deny_unknown_fields`), and [`validate`] checks every value and builds the [`Spec`].

use super::slurm::{RawSlurm, validate_slurm};
use super::{Cell, FitSpec, MONOMER_FLAG, Monomers, Order, RunSpec, Snapshots, Spec, TargetSpec};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpec {
    name: String,
    #[serde(default)]
    description: String,
    target: RawTarget,
    run: RawRun,
    grid: RawGrid,
    #[serde(default)]
    cells: Vec<RawCells>,
    #[serde(default)]
    snapshots: Vec<RawSnapshots>,
    #[serde(default)]
    monomers: Vec<RawMonomers>,
    #[serde(default)]
    fit: RawFit,
    #[serde(default)]
    slurm: RawSlurm,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    side_m: f64,
    height_m: Option<f64>,
    filling: f64,
    #[serde(default = "one")]
    seed: u64,
    #[serde(default)]
    extra_args: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    dt_s: f64,
    steps: Option<u64>,
    duration_s: Option<f64>,
    checkpoint_every: Option<u64>,
    #[serde(default = "one")]
    seed: u64,
    #[serde(default)]
    extra_args: Vec<String>,
    #[serde(default = "one_u32")]
    threads_per_job: u32,
    threads_flag: Option<String>,
    #[serde(default = "three")]
    max_attempts: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    v_m_s: Vec<f64>,
    np: Vec<u32>,
    #[serde(default = "one_u32")]
    impacts: u32,
    shifts_m: Option<Vec<[f64; 2]>>,
    order: Option<Order>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCells {
    np: Option<Vec<u32>>,
    v_m_s: Option<Vec<f64>>,
    impacts: Option<u32>,
    #[serde(default)]
    spectrum: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSnapshots {
    np: u32,
    v_m_s: f64,
    #[serde(default)]
    impact: u32,
    times_s: Vec<f64>,
    extra_args: Option<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMonomers {
    radius_factor: f64,
    v_m_s: Vec<f64>,
    impacts: Option<u32>,
    #[serde(default)]
    extra_args: Vec<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFit {
    np_split: Option<u32>,
    bootstrap: Option<u32>,
    seed: Option<u64>,
    speed_floor_m_s: Option<f64>,
}

fn one() -> u64 {
    1
}
fn one_u32() -> u32 {
    1
}
fn three() -> u32 {
    3
}

/// `key = value: must be …` for a float that must be finite and > 0.
pub(super) fn positive(key: &str, x: f64, unit: &str) -> Result<f64, String> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{key} = {x}: must be a finite number > 0 ({unit})"))
    }
}

pub(super) fn validate(raw: RawSpec, path: &Path, text: &str) -> Result<Spec, String> {
    let name_ok = !raw.name.is_empty()
        && raw.name.len() <= 64
        && raw.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        && !raw.name.starts_with('.');
    if !name_ok {
        return Err(format!(
            "name = {:?}: must be 1–64 characters of letters, digits, '_', '-', '.' (it names the database file)",
            raw.name
        ));
    }

    // Target.
    let t = raw.target;
    let side_m = positive("target.side_m", t.side_m, "m")?;
    let height_m = positive("target.height_m", t.height_m.unwrap_or(side_m), "m")?;
    check_target_limits(side_m, height_m, t.filling)?;
    let target = TargetSpec { side_m, height_m, filling: t.filling, seed: t.seed, extra_args: t.extra_args };

    // Run.
    let r = raw.run;
    let dt_s = positive("run.dt_s", r.dt_s, "s")?;
    let steps = match (r.steps, r.duration_s) {
        (Some(_), Some(_)) => return Err("run: give either steps or duration_s, not both".into()),
        (None, None) => return Err("run: give the run length as steps or duration_s".into()),
        (Some(0), None) => return Err("run.steps = 0: must be ≥ 1".into()),
        (Some(n), None) => n,
        (None, Some(d)) => {
            let d = positive("run.duration_s", d, "s")?;
            let n = (d / dt_s).round();
            if n < 1.0 {
                return Err(format!("run.duration_s = {d}: shorter than one time step dt_s = {dt_s}"));
            }
            n as u64
        }
    };
    if let Err(e) = engine::limits::check_steps("steps", steps) {
        let key = r.duration_s.map_or(format!("run.steps = {steps}"), |d| format!("run.duration_s = {d} ({steps} steps of {dt_s} s)"));
        return Err(format!("{key}: {}", e.reason));
    }
    let checkpoint_every = r.checkpoint_every.unwrap_or((steps / 20).max(1));
    if checkpoint_every == 0 {
        return Err("run.checkpoint_every = 0: must be ≥ 1 step".into());
    }
    if r.threads_per_job == 0 {
        return Err("run.threads_per_job = 0: must be ≥ 1".into());
    }
    if r.max_attempts == 0 {
        return Err("run.max_attempts = 0: must be ≥ 1".into());
    }
    if let Some(f) = &r.threads_flag {
        if !f.starts_with('-') {
            return Err(format!("run.threads_flag = {f:?}: must be an option such as \"--threads\""));
        }
    }
    let run = RunSpec {
        dt_s,
        steps,
        checkpoint_every,
        seed: r.seed,
        extra_args: r.extra_args,
        threads_per_job: r.threads_per_job,
        threads_flag: r.threads_flag,
        max_attempts: r.max_attempts,
    };

    // Grid.
    let g = raw.grid;
    if g.v_m_s.is_empty() {
        return Err("grid.v_m_s = []: give at least one speed".into());
    }
    if g.np.is_empty() {
        return Err("grid.np = []: give at least one projectile size".into());
    }
    for (i, &v) in g.v_m_s.iter().enumerate() {
        positive(&format!("grid.v_m_s[{i}]"), v, "m/s")?;
        if g.v_m_s[..i].contains(&v) {
            return Err(format!("grid.v_m_s[{i}] = {v}: listed twice"));
        }
    }
    for (i, &np) in g.np.iter().enumerate() {
        if np < 1 {
            return Err(format!("grid.np[{i}] = {np}: a projectile has at least 1 grain"));
        }
        if g.np[..i].contains(&np) {
            return Err(format!("grid.np[{i}] = {np}: listed twice"));
        }
    }
    check_impact_limits(side_m, dt_s, &g.v_m_s, &g.np)?;
    let shifts_m = g.shifts_m.unwrap_or_else(|| vec![[0.0, 0.0]]);
    if shifts_m.is_empty() {
        return Err("grid.shifts_m = []: give at least one impact point, e.g. [[0.0, 0.0]]".into());
    }
    for (i, s) in shifts_m.iter().enumerate() {
        for (j, &x) in s.iter().enumerate() {
            if !x.is_finite() || x.abs() >= side_m / 2.0 {
                return Err(format!(
                    "grid.shifts_m[{i}][{j}] = {x}: must be finite and smaller in size than half the box side ({} m)",
                    side_m / 2.0
                ));
            }
        }
    }
    let check_impacts = |key: &str, n: u32| -> Result<u32, String> {
        if n == 0 {
            Err(format!("{key} = 0: a cell has at least 1 impact"))
        } else if n as usize > shifts_m.len() {
            Err(format!("{key} = {n}: more impacts than impact points in grid.shifts_m ({})", shifts_m.len()))
        } else {
            Ok(n)
        }
    };
    let base_impacts = check_impacts("grid.impacts", g.impacts)?;
    let mut cells = Vec::new();
    for (a, &v) in g.v_m_s.iter().enumerate() {
        for (b, &np) in g.np.iter().enumerate() {
            cells.push(Cell { np, v_m_s: v, impacts: base_impacts, spectrum: false, table: None, grid_index: [a, b] });
        }
    }
    for (k, c) in raw.cells.iter().enumerate() {
        if let Some(list) = &c.np {
            for (i, np) in list.iter().enumerate() {
                if !g.np.contains(np) {
                    return Err(format!("cells[{k}].np[{i}] = {np}: not in grid.np"));
                }
            }
        }
        if let Some(list) = &c.v_m_s {
            for (i, v) in list.iter().enumerate() {
                if !g.v_m_s.contains(v) {
                    return Err(format!("cells[{k}].v_m_s[{i}] = {v}: not in grid.v_m_s"));
                }
            }
        }
        let impacts = c.impacts.map(|n| check_impacts(&format!("cells[{k}].impacts"), n)).transpose()?;
        for cell in cells.iter_mut() {
            let np_hit = c.np.as_ref().is_none_or(|l| l.contains(&cell.np));
            let v_hit = c.v_m_s.as_ref().is_none_or(|l| l.contains(&cell.v_m_s));
            if np_hit && v_hit {
                // Overlapping tables: the larger number of impacts wins, spectrum flags add up.
                if let Some(n) = impacts {
                    cell.impacts = cell.impacts.max(n);
                }
                cell.spectrum |= c.spectrum;
                cell.table.get_or_insert(k);
            }
        }
    }

    let snapshots = raw
        .snapshots
        .into_iter()
        .enumerate()
        .map(|(k, t)| validate_snapshots(k, t, &cells, &run))
        .collect::<Result<Vec<_>, _>>()?;
    let monomers = raw
        .monomers
        .into_iter()
        .enumerate()
        .map(|(k, t)| validate_monomers(k, t, &run, shifts_m.len()))
        .collect::<Result<Vec<_>, _>>()?;

    // Fit.
    let d = FitSpec::default();
    let fit = FitSpec {
        np_split: raw.fit.np_split.unwrap_or(d.np_split),
        bootstrap: raw.fit.bootstrap.unwrap_or(d.bootstrap),
        seed: raw.fit.seed.unwrap_or(d.seed),
        speed_floor_m_s: raw.fit.speed_floor_m_s.unwrap_or(d.speed_floor_m_s),
    };
    if fit.np_split < 2 {
        return Err(format!("fit.np_split = {}: must be ≥ 2", fit.np_split));
    }
    if !(fit.speed_floor_m_s.is_finite() && fit.speed_floor_m_s > 0.0) {
        return Err(format!("fit.speed_floor_m_s = {}: must be a positive speed in m/s", fit.speed_floor_m_s));
    }
    if fit.bootstrap < 100 {
        return Err(format!("fit.bootstrap = {}: use at least 100 replicates for a 95 % interval", fit.bootstrap));
    }

    let slurm = validate_slurm(raw.slurm)?;

    Ok(Spec {
        name: raw.name,
        description: raw.description,
        source_path: path.to_path_buf(),
        source_text: text.to_string(),
        target,
        run,
        fit,
        shifts_m,
        cells,
        order: g.order.unwrap_or(Order::Grid),
        snapshots,
        monomers,
        slurm,
    })
}

/// `[[monomers]]` table `k`: a radius in (1, 10] grain radii, speeds the engine accepts (and the
/// run's time step resolves), impacts that the impact points cover, reference mode.
fn validate_monomers(k: usize, t: RawMonomers, run: &RunSpec, shifts: usize) -> Result<Monomers, String> {
    let f = t.radius_factor;
    engine::limits::check_monomer_radius("radius_factor", f).map_err(|e| format!("monomers[{k}].radius_factor = {f}: {}", e.reason))?;
    if t.v_m_s.is_empty() {
        return Err(format!("monomers[{k}].v_m_s = []: give at least one speed (m/s)"));
    }
    let m = material();
    for (i, &v) in t.v_m_s.iter().enumerate() {
        engine::limits::check_speed(&m, v).map_err(|e| format!("monomers[{k}].v_m_s[{i}] = {v}: {}", e.reason))?;
        engine::limits::check_time_step(&m, v, run.dt_s).map_err(|e| format!("monomers[{k}].v_m_s[{i}] = {v}: {}", e.reason))?;
        if t.v_m_s[..i].contains(&v) {
            return Err(format!("monomers[{k}].v_m_s[{i}] = {v}: listed twice"));
        }
    }
    let impacts = t.impacts.unwrap_or(1);
    if impacts == 0 || impacts as usize > shifts {
        return Err(format!("monomers[{k}].impacts = {impacts}: must lie in 1..={shifts} (one impact point each in grid.shifts_m)"));
    }
    for (i, a) in t.extra_args.iter().enumerate() {
        let name = a.split('=').next().unwrap_or(a);
        if ["--fast", "--early-stop", "--early-stop-options", "--sleep", "--sleep-options"].contains(&name) {
            return Err(format!("monomers[{k}].extra_args[{i}] = {a:?}: monomer runs are reference mode only (the early stop and sleeping grains read the equal-sphere contact graph)"));
        }
        if [MONOMER_FLAG, "--np", "--v"].contains(&name) {
            return Err(format!("monomers[{k}].extra_args[{i}] = {a:?}: sweep sets {name} itself"));
        }
    }
    Ok(Monomers { radius_factor: f, v_m_s: t.v_m_s, impacts, extra_args: t.extra_args })
}

/// `[[snapshots]]` table `k`: a cell of the grid, one of its impacts, times that are distinct
/// whole numbers of steps that the engine accepts, none the grid impact itself.
fn validate_snapshots(k: usize, t: RawSnapshots, cells: &[Cell], run: &RunSpec) -> Result<Snapshots, String> {
    let cell = cells.iter().find(|c| c.np == t.np && c.v_m_s == t.v_m_s).ok_or_else(|| {
        format!("snapshots[{k}]: np = {}, v_m_s = {} is not a cell of the grid (grid.np × grid.v_m_s)", t.np, t.v_m_s)
    })?;
    if t.impact >= cell.impacts {
        return Err(format!(
            "snapshots[{k}].impact = {}: the cell np = {}, v_m_s = {} has impacts 0–{}",
            t.impact,
            t.np,
            t.v_m_s,
            cell.impacts - 1
        ));
    }
    if t.times_s.is_empty() {
        return Err(format!("snapshots[{k}].times_s = []: give at least one time (s)"));
    }
    let extra_args = t.extra_args.unwrap_or_else(|| run.extra_args.clone());
    let mut steps = Vec::with_capacity(t.times_s.len());
    for (i, &time) in t.times_s.iter().enumerate() {
        let key = format!("snapshots[{k}].times_s[{i}]");
        positive(&key, time, "s")?;
        let n = (time / run.dt_s).round();
        if (n * run.dt_s - time).abs() > 1e-6 * time || n < 1.0 {
            return Err(format!("{key} = {time}: not a whole number of time steps dt_s = {}", run.dt_s));
        }
        let n = n as u64;
        if n == run.steps && extra_args == run.extra_args {
            return Err(format!("{key} = {time}: the grid impact itself (the run's {} steps with its extra_args)", run.steps));
        }
        if let Err(e) = engine::limits::check_steps("steps", n) {
            return Err(format!("{key} = {time} ({n} steps): {}", e.reason));
        }
        if steps.contains(&n) {
            return Err(format!("{key} = {time}: listed twice"));
        }
        steps.push(n);
    }
    Ok(Snapshots { np: t.np, v_m_s: t.v_m_s, impact: t.impact, steps, extra_args })
}

/// The grains of every study: the paper's silica [P §2.2]. None of the limits below depends on
/// the adhesion preset (an `--adhesion` in `extra_args`), only on the grains' size, mass and
/// elasticity.
fn material() -> engine::Material {
    engine::Material::silica()
}

/// Refuses a target that `impact target` refuses (`TargetSpec::validate` of the engine: side
/// and height of at least 8 grain radii, filling factor in (0, 0.5] as random sticky insertion
/// cannot go denser, at most `MAX_TARGET_GRAINS` grains), so that `sweep run` fails before it
/// creates anything instead of at the target build.
fn check_target_limits(side_m: f64, height_m: f64, filling: f64) -> Result<(), String> {
    let mut t = engine::scenes::target::TargetSpec::cube(side_m, 1);
    t.height_m = height_m;
    t.filling = filling;
    t.validate(&material()).map_err(|e| match e.field {
        "side" => format!("target.side_m = {side_m}: {}", e.reason),
        "height" => format!("target.height_m = {height_m}: {}", e.reason),
        "filling" => format!("target.filling = {filling}: {}", e.reason),
        _ => format!("target: {e}"),
    })
}

/// Refuses speeds, a time step and projectile sizes that `impact run` refuses, with the engine's
/// own functions (`engine::limits`): v up to the model's validity limit (≈ 497 m/s, physics.md
/// §4), dt at most a tenth of the Hertz contact time at the study's fastest impact (physics.md
/// §4), N_p in 1..=5000 and small enough for the periodic box.
fn check_impact_limits(side_m: f64, dt_s: f64, v_m_s: &[f64], np: &[u32]) -> Result<(), String> {
    use engine::limits;
    let m = material();
    for (i, &v) in v_m_s.iter().enumerate() {
        limits::check_speed(&m, v).map_err(|e| format!("grid.v_m_s[{i}] = {v}: {}", e.reason))?;
    }
    let v_max = v_m_s.iter().copied().fold(0.0, f64::max);
    limits::check_time_step(&m, v_max, dt_s).map_err(|e| format!("run.dt_s = {dt_s}: {}", e.reason))?;
    for (i, &n) in np.iter().enumerate() {
        let n = n as usize;
        limits::check_projectile_grains(n)
            .and_then(|()| limits::check_projectile_fits(&m, n, side_m))
            .map_err(|e| format!("grid.np[{i}] = {n}: {}", e.reason))?;
    }
    Ok(())
}
