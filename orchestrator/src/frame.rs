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
//! The per-grain lists and tables of the ejecta — energies (spectra), clusters (Table 1), origins
//! (depths, distances from the axis), the split into projectile and target grains — come from the
//! lab frame's grains where the engine lists them (`frames.other.ejecta`, recorded where they are
//! not the measured frame's; [`ejecta_list`]), and the yield's sensitivity to the cut (row 39)
//! from the lab frame's counts (`frames.other.yield_by_cut`; [`cut_yields`]). Results of engines
//! before those lists keep the measured frame's ([`lists_in_bed`] names them; `sweep reanalyze`
//! mends those whose run directory is kept).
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

/// The per-grain list or table `key` of the ejecta (`energies_j`, `cluster_sizes`,
/// `origin_depths_m`, `origin_radii_m`, `from_projectile`, …; engine `analysis::Ejecta`) in the
/// frame of the module's rule: the lab frame's where the engine lists that frame's grains, else
/// the measured frame's (`ejecta`, or `analysis.ejecta` for the keys only the analysis carries).
pub fn ejecta_list<'a>(result: &'a Value, key: &str) -> Option<&'a Value> {
    lab_beside(result)
        .and_then(|lab| lab.pointer("/ejecta")?.get(key))
        .or_else(|| result.pointer("/ejecta")?.get(key))
        .or_else(|| result.pointer("/analysis/ejecta")?.get(key))
}

/// The ejecta energies (J, finite and positive) for spectra, in the frame of [`ejecta_list`].
pub fn ejecta_energies(result: &Value) -> Vec<f64> {
    ejecta_list(result, "energies_j")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_f64).filter(|e| e.is_finite() && *e > 0.0).collect())
        .unwrap_or_default()
}

/// The yield at the engine's other ejection heights (`yield_by_cut`: objects of `cut_m` and
/// `yield`), counted against the same surface as the row's Y: the lab frame's where the engine
/// records them beside a bed-frame result, else the measured frame's.
pub fn cut_yields(result: &Value) -> Option<&Vec<Value>> {
    lab_beside(result)
        .and_then(|lab| lab.get("yield_by_cut"))
        .or_else(|| result.pointer("/analysis/ejecta/yield_by_cut"))
        .and_then(Value::as_array)
}

/// Whether the ejecta lists and cut counts of `result` are the measured bed frame's where the
/// lab frame's count differs: an engine before the lab frame's lists (or without the other frame)
/// measured it, so [`ejecta_list`] and [`cut_yields`] fall back to the bed's grains.
pub fn lists_in_bed(result: &Value) -> bool {
    if !measured_in_bed(result) {
        return false;
    }
    let Some(lab) = lab_beside(result) else { return true };
    let listed = lab.get("yield_by_cut").is_some();
    let same_count = lab.get("yield").and_then(Value::as_f64) == result.pointer("/ejecta/yield").and_then(Value::as_f64);
    !listed && !same_count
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
    let split = |key: &str| lab.pointer("/ejecta")?.get(key)?.as_f64();
    if let (Some(p), Some(t)) = (split("from_projectile"), split("from_target")) {
        (row.from_projectile, row.from_target) = (Some(p), Some(t));
    } else if row.ejecta_yield != measured_yield {
        // An engine that stored the split for the measured frame only. The ejected projectile
        // grains are reflected ones, far above the cut: counted from the dumps, the frames differ
        // by at most one of them in the 10 runs whose yields differ
        // (`results/bench/bed_rigidity.py`), so the frames' difference is taken as target grains.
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
    fn lists_clusters_origins_and_cut_counts_come_from_the_lab_frame_where_listed() {
        let mut r = result(45.0);
        r["ejecta"]["cluster_sizes"] = json!({"1": 480, "20": 1});
        r["analysis"]["ejecta"] = json!({"origin_radii_m": [1e-6, 2e-6], "yield_by_cut": [{"cut_m": 3.5e-6, "yield": 500}]});
        assert_eq!(ejecta_list(&r, "cluster_sizes"), Some(&json!({"1": 480, "20": 1})), "no lab list: the measured frame's");
        assert_eq!(ejecta_list(&r, "origin_radii_m"), Some(&json!([1e-6, 2e-6])), "a key only the analysis block carries");
        assert_eq!(cut_yields(&r).map(Vec::len), Some(1));
        assert!(lists_in_bed(&r), "lab Y 300 against 500, no lab lists: the bed's grains");
        r["analysis"]["frames"]["other"]["yield_by_cut"] = json!([{"cut_m": 3.0e-6, "yield": 330}, {"cut_m": 3.5e-6, "yield": 300}]);
        r["analysis"]["frames"]["other"]["ejecta"] =
            json!({"ids": [4, 9], "energies_j": [2e-15, 1e-15], "from_projectile": 1, "from_target": 299, "cluster_sizes": {"1": 290, "5": 2}, "origin_radii_m": [3e-6]});
        assert!(!lists_in_bed(&r));
        assert_eq!(ejecta_list(&r, "cluster_sizes"), Some(&json!({"1": 290, "5": 2})));
        assert_eq!(ejecta_list(&r, "origin_radii_m"), Some(&json!([3e-6])));
        assert_eq!(cut_yields(&r).map(Vec::len), Some(2), "the lab frame's counts");
        let mut row = row(&r);
        apply(&mut row);
        assert_eq!((row.ejecta_yield, row.from_projectile, row.from_target), (Some(300.0), Some(1.0), Some(299.0)), "the lab frame's own split");
        // The same count in both frames: the engine lists nothing, the measured frame's grains stand.
        let mut same = result(45.0);
        same["analysis"]["frames"]["other"]["yield"] = json!(500);
        assert!(!lists_in_bed(&same));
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
