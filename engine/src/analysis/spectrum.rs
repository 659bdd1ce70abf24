//! Energy spectrum of the ejecta: maximum-likelihood fit of U in f(E) ∝ E/(E+U)³
//! (physics.md §9, "Energy distribution"; [P §4.2, Eq. 13]).
//!
//! The normalised pdf is p(E) = 2U E/(E+U)³ (maximum at E = U/2, tail ∝ E⁻²), with CDF
//! F(E) = (E/(E+U))². The log-likelihood L(U) = Σ ln p(E_k) is maximal where
//! N/U = 3 Σ 1/(E_k + U). Multiplying by U, h(U) = N − 3 Σ U/(E_k + U) decreases strictly from
//! N − 3N₀ (U → 0, N₀ = number of zero energies) to −2N (U → ∞), so the root is unique when
//! N₀ < N/3, and lies in [E_min/2, 2 E_max] (every term ≤ 1/3 below, ≥ 2/3 above).

use serde::Serialize;

/// Result of the maximum-likelihood fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpectrumFit {
    /// Fitted U (J).
    pub u_j: f64,
    /// Standard error of U from the observed Fisher information (J).
    pub stderr_j: f64,
    /// Number of energies fitted.
    pub samples: usize,
}

/// The normalised pdf p(E) = 2U E/(E+U)³ (1/J).
pub fn pdf(e_j: f64, u_j: f64) -> f64 {
    2.0 * u_j * e_j / (e_j + u_j).powi(3)
}

/// Inverse CDF: the energy with F(E) = `q` for q in [0, 1), E = U s/(1 − s) with s = √q. Maps
/// uniform deviates to samples of p(E).
pub fn quantile(q: f64, u_j: f64) -> f64 {
    let s = q.sqrt();
    u_j * s / (1.0 - s)
}

/// Fits U by maximum likelihood. `None` when there are fewer than two energies (one datum
/// gives U = E/2, which restates it rather than measuring a shape), when an energy is negative
/// or non-finite, or when a third or more of them are zero (then the likelihood grows without
/// bound as U → 0).
pub fn fit_u(energies_j: &[f64]) -> Option<SpectrumFit> {
    let n = energies_j.len();
    if n < 2 || energies_j.iter().any(|e| !(e.is_finite() && *e >= 0.0)) {
        return None;
    }
    let zeros = energies_j.iter().filter(|&&e| e == 0.0).count();
    if 3 * zeros >= n {
        return None;
    }
    let h = |u: f64| n as f64 - 3.0 * energies_j.iter().map(|&e| u / (e + u)).sum::<f64>();
    let e_min = energies_j.iter().copied().filter(|&e| e > 0.0).fold(f64::INFINITY, f64::min);
    let e_max = energies_j.iter().copied().fold(0.0, f64::max);
    let (mut lo, mut hi) = (0.5 * e_min, 2.0 * e_max);
    // Zero energies push the root below E_min/2; step down until h(lo) > 0 (h(0⁺) = N − 3N₀ > 0).
    let mut guard = 0;
    while h(lo) <= 0.0 && guard < 2000 {
        lo *= 0.25;
        guard += 1;
    }
    if !(h(lo) > 0.0 && h(hi) < 0.0) {
        return None;
    }
    // Bisection in log U: robust, and 200 halvings of a bracket of at most ~10³⁰⁰ reach the
    // floating-point limit.
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if !(mid > lo && mid < hi) {
            break;
        }
        if h(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let u = 0.5 * (lo + hi);
    let info = n as f64 / (u * u) - 3.0 * energies_j.iter().map(|&e| (e + u).powi(-2)).sum::<f64>();
    let stderr = if info > 0.0 { info.sqrt().recip() } else { f64::NAN };
    Some(SpectrumFit { u_j: u, stderr_j: stderr, samples: n })
}

/// One bin of a log-spaced histogram.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LogBin {
    /// Lower edge (J).
    pub lo_j: f64,
    /// Upper edge (J).
    pub hi_j: f64,
    /// Number of energies in [lo, hi).
    pub count: usize,
    /// count / (N (hi − lo)): an estimate of p(E) (1/J).
    pub density_per_j: f64,
}

/// Histogram of the positive energies in log bins, `per_decade` bins per decade (physics.md §9:
/// 10 per decade for plots), edges at integer multiples of 1/per_decade in log₁₀ E.
pub fn log_histogram(energies_j: &[f64], per_decade: usize) -> Vec<LogBin> {
    let pos: Vec<f64> = energies_j.iter().copied().filter(|&e| e > 0.0 && e.is_finite()).collect();
    if pos.is_empty() || per_decade == 0 {
        return Vec::new();
    }
    let k = per_decade as f64;
    let bin = |e: f64| (e.log10() * k).floor() as i64;
    let b0 = pos.iter().map(|&e| bin(e)).min().unwrap_or(0);
    let b1 = pos.iter().map(|&e| bin(e)).max().unwrap_or(0);
    let mut counts = vec![0usize; (b1 - b0 + 1) as usize];
    for &e in &pos {
        counts[(bin(e) - b0) as usize] += 1;
    }
    let n = energies_j.len() as f64;
    counts
        .into_iter()
        .enumerate()
        .map(|(i, count)| {
            let b = b0 + i as i64;
            let (lo, hi) = (10f64.powf(b as f64 / k), 10f64.powf((b + 1) as f64 / k));
            LogBin { lo_j: lo, hi_j: hi, count, density_per_j: count as f64 / (n * (hi - lo)) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn quantile_inverts_the_cdf() {
        let u = 3e-15;
        for q in [0.0, 0.01, 0.25, 0.5, 0.9, 0.999] {
            let e = quantile(q, u);
            let cdf = (e / (e + u)).powi(2);
            assert!((cdf - q).abs() < 1e-12, "q {q}: F(E) = {cdf}");
        }
    }

    #[test]
    fn root_satisfies_the_likelihood_condition() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let e: Vec<f64> = (0..200).map(|_| quantile(rng.random(), 1e-15)).collect();
        let fit = fit_u(&e).unwrap();
        let lhs = e.len() as f64 / fit.u_j;
        let rhs = 3.0 * e.iter().map(|&x| 1.0 / (x + fit.u_j)).sum::<f64>();
        assert!((lhs - rhs).abs() <= 1e-10 * lhs, "N/U = {lhs}, 3Σ1/(E+U) = {rhs}");
        // It is a maximum: the likelihood is lower 1 % either side.
        let ll = |u: f64| e.iter().map(|&x| pdf(x, u).ln()).sum::<f64>();
        assert!(ll(fit.u_j) > ll(fit.u_j * 1.01) && ll(fit.u_j) > ll(fit.u_j * 0.99));
    }

    #[test]
    fn small_and_degenerate_samples() {
        assert_eq!(fit_u(&[]), None);
        assert_eq!(fit_u(&[1e-15]), None);
        assert_eq!(fit_u(&[0.0, 0.0, 1e-15]), None, "a third zeros: no finite maximum");
        assert_eq!(fit_u(&[1e-15, -1e-16]), None);
        assert_eq!(fit_u(&[1e-15, f64::NAN]), None);
        // Two equal energies E: h(U) = 2 − 6U/(E+U) = 0 gives U = E/2 exactly.
        let fit = fit_u(&[4e-15, 4e-15]).unwrap();
        assert!((fit.u_j - 2e-15).abs() < 1e-28, "U = {}", fit.u_j);
        // One zero among four: still a finite root, below E/2.
        let fit = fit_u(&[0.0, 1e-15, 1e-15, 1e-15]).unwrap();
        let h = 4.0 - 3.0 * (1.0 + 3.0 * fit.u_j / (1e-15 + fit.u_j));
        assert!(h.abs() < 1e-9 && fit.u_j < 0.5e-15);
    }

    #[test]
    fn log_histogram_counts_everything_once() {
        let e = [1.5e-16, 1.7e-16, 9.5e-16, 1.1e-15, 5e-15, 0.0];
        let h = log_histogram(&e, 10);
        assert_eq!(h.iter().map(|b| b.count).sum::<usize>(), 5, "zero energies are not binned");
        assert_eq!(h.len(), 16, "bins from 10^-15.9 to 10^-14.3 at 10 per decade");
        assert_eq!(h[0].count, 1);
        assert_eq!(h[15].count, 1);
        for b in &h {
            assert!(b.hi_j > b.lo_j && ((b.hi_j / b.lo_j).log10() - 0.1).abs() < 1e-12);
        }
    }
}
