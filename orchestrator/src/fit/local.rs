//! Local exponents: the slope of ln q against ln v between adjacent speeds of the grid, taken
//! for each projectile size (cell means) and gathered over the sizes of a regime (N_p below or
//! above the split).
//!
//! A power law q ∝ v^k has the slope k between any two speeds. The paper states one exponent per
//! law for 5–200 m/s and draws it as a line "to guide the eye" [P Figs. 5, 6]; it does not say
//! over which speeds it read it. Where our slopes fall with v, the exponent of a fit depends on
//! the speeds it spans, which is why the laws are fitted a second time over the faster impacts
//! ([`super::speed_floored`]). The slopes need no fit and no choice of range.

use super::Run;
use std::collections::BTreeMap;

/// The quantities whose local exponents are taken: (name in [`super::QUANTITIES`], symbol, the
/// paper's exponent of v for N_p below and above the split [P Eqs. 8, 10, 11]).
pub const LOCAL_QUANTITIES: [(&str, &str, [&str; 2]); 3] =
    [("volume", "α of V", ["1", "4/3"]), ("depth", "α′ of d", ["1/3", "4/9"]), ("yield", "ε of Y", ["1", "1"])];

/// One speed window: its ends and, per quantity and regime, the slope of each projectile size
/// that has a value at both ends (in the order of the sizes).
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// Lower speed (m/s).
    pub lo_m_s: f64,
    /// Upper speed (m/s).
    pub hi_m_s: f64,
    /// `slopes[q][regime]`: q in the order of [`LOCAL_QUANTITIES`], regime 0 = N_p < split.
    pub slopes: [[Vec<f64>; 2]; 3],
}

/// The local exponents of `runs` between each pair of adjacent speeds among them. A cell enters
/// with the mean of its impacts; a crater quantity only where the crater is resolved and not
/// box-limited ([`Run::quantity`]), any quantity only where it is positive.
pub fn local_exponents(runs: &[Run], np_split: u32) -> Vec<Window> {
    // (quantity, N_p, v as bits) → the cell's values.
    let mut cells: BTreeMap<(usize, u32, u64), Vec<f64>> = BTreeMap::new();
    for r in runs {
        for (q, (name, ..)) in LOCAL_QUANTITIES.iter().enumerate() {
            let x = r.quantity(name);
            if x > 0.0 && x.is_finite() {
                cells.entry((q, r.np, r.v_m_s.to_bits())).or_default().push(x);
            }
        }
    }
    let mean = |q: usize, np: u32, v: f64| cells.get(&(q, np, v.to_bits())).map(|xs| xs.iter().sum::<f64>() / xs.len() as f64);
    let mut speeds: Vec<f64> = runs.iter().map(|r| r.v_m_s).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let mut sizes: Vec<u32> = runs.iter().map(|r| r.np).collect();
    sizes.sort_unstable();
    sizes.dedup();
    speeds
        .windows(2)
        .map(|w| {
            let (lo, hi) = (w[0], w[1]);
            let slopes = std::array::from_fn(|q| {
                std::array::from_fn(|regime| {
                    sizes
                        .iter()
                        .filter(|&&np| (np < np_split) == (regime == 0))
                        .filter_map(|&np| Some((mean(q, np, hi)? / mean(q, np, lo)?).ln() / (hi / lo).ln()))
                        .collect()
                })
            });
            Window { lo_m_s: lo, hi_m_s: hi, slopes }
        })
        .collect()
}
