//! Which frame each stored observable is reported in. The engine measures everything in the frame
//! of the drifting bed and keeps the fixed ("lab") frame's values in `analysis.frames.other`
//! (engine `analysis::Frames`); the study takes from the two, per observable:
//!
//! - **Ejecta** (Y, its depth of origin, its energy fraction, the per-run U) in the **lab frame**:
//!   the paper counts a grain as ejected when it is "removed by at least 3.5 µm above the
//!   original surface" [P §4.1], a surface fixed in space. The bed frame shifts the final state
//!   back by the drift of the bed's bottom, which after large impacts moves further than the
//!   surface: by 20 µs the bottom sank 8.6 µm after N_p = 500 at 75 m/s, the top layer far from
//!   the crater 6.5 µm (22 and 8 µm at 150 m/s: the compression reaches the free bottom, which
//!   separates). The shift then lifts the whole surface layer over the cut, and grains at rest
//!   count as ejecta: bed-frame Y 709 against 385 in the lab, 8689 against 774 at 150 m/s
//!   (`results/bench/bed_rigidity.py`, log `bed-rigidity-2026-12-24.log`). Where the drift stays
//!   below 1 µm the two frames count the same grains to within a few.
//! - **Crater** (V, d, r, d/r) in the **bed frame**, physics.md §9's slab otherwise adding A·Δz of
//!   drift to V (README, physics choices) — unless the crater is **box-limited**: its floor, in the
//!   lab frame, at or below the slab's lower face z_bottom + 10 µm (physics.md §9). Then the crater
//!   reaches the grains that define the drift and leaves the slab, so V is truncated and no frame
//!   measures it: the run's crater quantities are reported in the lab frame and left out of the
//!   crater fits and rows like an unresolved crater ([`JobRow::crater_resolved`]); its yield counts.
//!
//! The spectra take the lab frame's energies where the engine lists that frame's grains
//! (`frames.other.ejecta`, recorded where they are not the measured frame's); results of engines
//! before that list keep the measured frame's (in the spectrum cells of the paper grid the frames'
//! yields differ by 0–2.5 %), as do the maps of where the ejecta come from and the yield's
//! sensitivity to the cut (`analysis.ejecta.yield_by_cut`, row 39).
//! The rule is a pure function of the stored result, applied where rows are read
//! ([`crate::store::Store::rows`]), so a database rebuilt from the archive reports the same.

use crate::store::JobRow;
use serde_json::Value;

/// Whether a result's crater is box-limited, and where its floor and the slab's face lie.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// The crater reaches the slab's lower face (see the module doc).
    pub box_limited: bool,
    /// Lab-frame floor of the crater z_s − d and the slab's lower face (m), when recorded.
    pub floor_and_slab_m: Option<(f64, f64)>,
}

/// The lab frame's values (`analysis.frames.other`) of a result the engine measured in the bed's
/// frame; `None` for one measured in the lab frame, or without the other frame.
fn lab_beside(result: &Value) -> Option<&Value> {
    let frames = result.pointer("/analysis/frames")?;
    let in_bed = frames.pointer("/measured_in").and_then(Value::as_str) == Some("bed");
    frames.pointer("/other").filter(|o| in_bed && o.pointer("/frame").and_then(Value::as_str) == Some("lab"))
}

/// Whether the engine measured `result` in the bed's frame.
fn measured_in_bed(result: &Value) -> bool {
    result.pointer("/analysis/frames/measured_in").and_then(Value::as_str) == Some("bed")
}

/// The module's rule for one result; `None` when the result records no frames (older engines,
/// which measured in the lab frame) or was measured in the bed's frame without the lab's values.
pub fn choice(result: &Value) -> Option<Choice> {
    result.pointer("/analysis/frames")?;
    let lab_depth = if measured_in_bed(result) {
        lab_beside(result)?.pointer("/depth_m").and_then(Value::as_f64)
    } else {
        result.pointer("/crater/depth_m").and_then(Value::as_f64)
    };
    let z_s = result.pointer("/analysis/surface/surface_z_m").and_then(Value::as_f64);
    let slab_lo = result.pointer("/analysis/crater/slab_z_m/0").and_then(Value::as_f64);
    let floor_and_slab_m = match (lab_depth, z_s, slab_lo) {
        (Some(d), Some(z), Some(lo)) => Some((z - d, lo)),
        _ => None,
    };
    Some(Choice { box_limited: floor_and_slab_m.is_some_and(|(floor, lo)| floor <= lo), floor_and_slab_m })
}

/// The frame the row's ejecta values are in after [`apply`]: "lab", or "bed" for a result
/// measured in the bed's frame without the lab frame's values beside them.
pub fn ejecta_frame(result: &Value) -> &'static str {
    if measured_in_bed(result) && lab_beside(result).is_none() { "bed" } else { "lab" }
}

/// The ejecta energies (J, finite and positive) for spectra, in the frame of the module's rule:
/// the lab frame's list where the result has one, else the measured frame's.
pub fn ejecta_energies(result: &Value) -> Vec<f64> {
    match lab_beside(result).filter(|o| o.pointer("/ejecta/energies_j").is_some()) {
        Some(lab) => crate::ingest::energies_at(lab, "/ejecta/energies_j"),
        None => crate::ingest::ejecta_energies(result),
    }
}

/// `row` with its observables taken from the frames of the module's rule (a row measured in the
/// lab frame, or without a result, is left as it is but for the box limit).
pub fn apply(row: &mut JobRow) {
    let Some(result) = row.result_json.as_deref().and_then(|t| serde_json::from_str::<Value>(t).ok()) else { return };
    let Some(c) = choice(&result) else { return };
    row.box_limited = c.box_limited;
    let Some(lab) = lab_beside(&result) else { return };
    // A value of the lab frame where the result records the key (null: not measured there).
    let take = |key: &str, to: &mut Option<f64>| {
        if let Some(v) = lab.get(key) {
            *to = v.as_f64();
        }
    };
    let measured_yield = row.ejecta_yield;
    take("yield", &mut row.ejecta_yield);
    take("mean_origin_depth_m", &mut row.mean_origin_depth_m);
    take("energy_fraction", &mut row.energy_fraction);
    take("spectrum_u_j", &mut row.spectrum_u_j);
    if row.ejecta_yield != measured_yield {
        // The split by origin is stored for the measured frame only. The ejected projectile grains
        // are reflected ones, far above the cut: counted from the dumps, the frames differ by at
        // most one of them in the 10 runs whose yields differ (`results/bench/bed_rigidity.py`),
        // so the frames' difference is taken as target grains.
        row.from_target = match (row.ejecta_yield, row.from_projectile) {
            (Some(y), Some(p)) => Some((y - p).max(0.0)),
            _ => None,
        };
    }
    if c.box_limited {
        take("volume_m3", &mut row.volume_m3);
        take("depth_m", &mut row.depth_m);
        take("radius_m", &mut row.radius_m);
        take("aspect_ratio", &mut row.aspect_ratio);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A result measured in the bed frame: crater floor at z_s − d_lab = 70 − `lab_depth_um` µm,
    /// the slab's lower face at 10 µm.
    fn result(lab_depth_um: f64) -> Value {
        json!({
            "crater": {"volume_m3": 1e-13, "depth_m": 40e-6, "radius_m": 30e-6, "aspect_ratio": 4.0 / 3.0},
            "ejecta": {"yield": 500, "from_projectile": 2, "from_target": 498},
            "analysis": {
                "surface": {"surface_z_m": 70e-6},
                "crater": {"slab_z_m": [10e-6, 75e-6]},
                "frames": {"measured_in": "bed", "bed_drift_m": [0.0, 0.0, -5e-6], "drift_reference_grains": 9000,
                           "other": {"frame": "lab", "volume_m3": 1.2e-13, "volume_voxel_m3": 1.3e-13, "depth_m": lab_depth_um * 1e-6,
                                     "radius_m": 31e-6, "aspect_ratio": 1.5, "yield": 300, "mean_origin_depth_m": 1e-6,
                                     "energy_fraction": 0.002, "spectrum_u_j": null}}
            }
        })
    }

    fn row(result: &Value) -> JobRow {
        JobRow {
            state: "done".into(),
            volume_m3: Some(1e-13),
            depth_m: Some(40e-6),
            radius_m: Some(30e-6),
            aspect_ratio: Some(4.0 / 3.0),
            ejecta_yield: Some(500.0),
            from_projectile: Some(2.0),
            from_target: Some(498.0),
            mean_origin_depth_m: Some(2e-6),
            energy_fraction: Some(0.004),
            spectrum_u_j: Some(1e-15),
            result_json: Some(result.to_string()),
            ..JobRow::default()
        }
    }

    #[test]
    fn ejecta_come_from_the_lab_frame_and_the_crater_from_the_beds() {
        let mut r = row(&result(45.0));
        apply(&mut r);
        assert!(!r.box_limited && r.crater_resolved());
        assert_eq!((r.ejecta_yield, r.from_projectile, r.from_target), (Some(300.0), Some(2.0), Some(298.0)));
        assert_eq!((r.mean_origin_depth_m, r.energy_fraction), (Some(1e-6), Some(0.002)));
        assert_eq!(r.spectrum_u_j, None, "null in the lab frame: not measured there");
        assert_eq!((r.volume_m3, r.depth_m, r.radius_m), (Some(1e-13), Some(40e-6), Some(30e-6)), "the crater stays in the bed's frame");
    }

    #[test]
    fn a_crater_whose_floor_reaches_the_slab_bottom_is_box_limited() {
        // Floor at 70 − 60 = 10 µm: on the face; 59.9 µm leaves it 0.1 µm above.
        let mut r = row(&result(60.0));
        apply(&mut r);
        assert!(r.box_limited && !r.crater_resolved(), "floor on the slab's lower face");
        assert_eq!((r.volume_m3, r.depth_m, r.radius_m, r.aspect_ratio), (Some(1.2e-13), Some(60.0 * 1e-6), Some(31e-6), Some(1.5)));
        assert_eq!(r.ejecta_yield, Some(300.0));
        let mut above = row(&result(59.9));
        apply(&mut above);
        assert!(!above.box_limited && above.crater_resolved());
        let c = choice(&result(60.0)).unwrap();
        let (floor, lo) = c.floor_and_slab_m.unwrap();
        assert!((floor - 10e-6).abs() < 1e-12 && lo == 10e-6);
    }

    #[test]
    fn spectra_take_the_lab_frames_grains_where_they_are_listed() {
        let mut r = result(45.0);
        r["ejecta"]["energies_j"] = json!([1e-15, 2e-15, 3e-15]);
        assert_eq!(ejecta_energies(&r), vec![1e-15, 2e-15, 3e-15], "no list: the measured frame's");
        r["analysis"]["frames"]["other"]["ejecta"] = json!({"ids": [4, 9], "energies_j": [2e-15, 0.0]});
        assert_eq!(ejecta_energies(&r), vec![2e-15], "the lab frame's (zero energies dropped, as at ingestion)");
        r["analysis"]["frames"]["measured_in"] = json!("lab");
        r["analysis"]["frames"]["other"]["frame"] = json!("bed");
        assert_eq!(ejecta_energies(&r).len(), 3, "measured in the lab frame: its own list");
    }

    #[test]
    fn the_ejectas_frame_is_named() {
        let mut r = result(45.0);
        assert_eq!(ejecta_frame(&r), "lab", "the lab frame's values beside the bed's");
        r["analysis"]["frames"]["other"] = Value::Null;
        assert_eq!(ejecta_frame(&r), "bed", "measured in the bed's frame, no other frame");
        r["analysis"].as_object_mut().unwrap().remove("frames");
        assert_eq!(ejecta_frame(&r), "lab", "an engine before the bed frame measured in the lab's");
    }

    #[test]
    fn a_lab_frame_result_and_one_without_frames_are_left_as_they_are() {
        let mut lab = result(45.0);
        lab["analysis"]["frames"] = json!({"measured_in": "lab", "bed_drift_m": [0.0, 0.0, 0.0], "drift_reference_grains": 10, "other": null});
        let mut r = row(&lab);
        let before = r.clone();
        apply(&mut r);
        assert_eq!(r, before, "floor at 70 − 40 µm, above the slab: nothing to change");
        // Its own depth decides the box limit.
        lab["crater"]["depth_m"] = json!(65e-6);
        let mut deep = row(&lab);
        apply(&mut deep);
        assert!(deep.box_limited && deep.ejecta_yield == Some(500.0));
        let mut none = result(45.0);
        none["analysis"].as_object_mut().unwrap().remove("frames");
        let mut r = row(&none);
        let before = r.clone();
        apply(&mut r);
        assert_eq!(r, before);
    }
}
