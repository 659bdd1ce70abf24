//! Local exponents: the slope of ln q against ln v between adjacent speeds of the grid, taken
//! for each projectile size and averaged over the sizes of a regime (N_p below or above the
//! split).
//!
//! A power law q ∝ v^k has the slope k between any two speeds. The paper states one exponent per
//! law for 5–200 m/s and draws it as a line "to guide the eye" [P Figs. 5, 6]; it does not say
//! over which speeds it read it. Where our slopes fall with v, the exponent of a fit depends on
//! the speeds it spans, which is why REPORT.md fits the laws a second time over the faster
//! impacts ([`crate::fit::speed_floored`]). The slopes need no fit and no choice of range.

use super::paper::Data;
use super::stats::Estimate;
use std::collections::BTreeMap;

/// The quantities whose local exponents are shown: (column name, paper's exponent symbol).
pub const QUANTITIES: [(&str, &str); 3] = [("V", "α"), ("d", "α′"), ("Y", "ε")];

/// One speed window: its ends and, per quantity and regime (small N_p first), the mean slope
/// over the projectile sizes that have a value at both ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// Lower speed (m/s).
    pub lo_m_s: f64,
    /// Upper speed (m/s).
    pub hi_m_s: f64,
    /// `slopes[q][regime]`, q in the order of [`QUANTITIES`], regime 0 = N_p < split.
    pub slopes: [[Option<Estimate>; 2]; 3],
}

/// The value of quantity `q` (index into [`QUANTITIES`]) of one run, where it can enter a
/// log: crater quantities only where the crater is resolved and not box-limited, a positive
/// yield.
fn value(row: &crate::store::JobRow, q: usize) -> Option<f64> {
    let x = match q {
        0 => row.volume_m3.filter(|_| row.crater_resolved()),
        1 => row.depth_m.filter(|_| row.crater_resolved()),
        _ => row.ejecta_yield,
    }?;
    (x > 0.0 && x.is_finite()).then_some(x)
}

/// The local exponents of the finished grid impacts, between each pair of adjacent speeds at
/// which some impact finished. A cell enters with the mean of its impacts.
pub fn local_slopes(d: &Data) -> Vec<Window> {
    // (q, N_p, v as bits) → values of the cell's impacts.
    let mut cells: BTreeMap<(usize, i64, u64), Vec<f64>> = BTreeMap::new();
    let mut speeds: Vec<f64> = Vec::new();
    for run in &d.done {
        speeds.push(run.row.v_m_s);
        for q in 0..QUANTITIES.len() {
            if let Some(x) = value(run.row, q) {
                cells.entry((q, run.row.np, run.row.v_m_s.to_bits())).or_default().push(x);
            }
        }
    }
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let mean = |q: usize, np: i64, v: f64| {
        cells.get(&(q, np, v.to_bits())).map(|xs| xs.iter().sum::<f64>() / xs.len() as f64)
    };
    let mut sizes: Vec<i64> = d.done.iter().map(|r| r.row.np).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let split = i64::from(d.np_split);
    speeds
        .windows(2)
        .map(|w| {
            let (lo, hi) = (w[0], w[1]);
            let slopes = std::array::from_fn(|q| {
                std::array::from_fn(|regime| {
                    let of_size: Vec<f64> = sizes
                        .iter()
                        .filter(|&&np| (np < split) == (regime == 0))
                        .filter_map(|&np| Some((mean(q, np, hi)? / mean(q, np, lo)?).ln() / (hi / lo).ln()))
                        .collect();
                    Estimate::of(&of_size)
                })
            });
            Window { lo_m_s: lo, hi_m_s: hi, slopes }
        })
        .collect()
}
