//! Ejecta observables (physics.md §9, "Yield", "Clusters", "Energy distribution", "Depth of
//! origin", "Ejecta energy fraction"; [P §4.1, §4.2, Table 1]).

use std::collections::BTreeMap;

use serde::Serialize;

/// The `ejecta` object of result.json (interfaces.md), plus diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ejecta {
    /// Y: grains (target and projectile) with centre z ≥ z_s + 3.5 µm in the final snapshot
    /// [P §4.1].
    #[serde(rename = "yield")]
    pub yield_count: usize,
    /// Ejected projectile grains (reflected projectile).
    pub from_projectile: usize,
    /// Ejected target grains.
    pub from_target: usize,
    /// Cluster size → number of clusters (contact graph d ≤ 2R among ejecta) [P Table 1].
    pub cluster_sizes: BTreeMap<usize, usize>,
    /// Translational kinetic energy ½m|v|² of every ejected grain (J), in ascending id order.
    pub energies_j: Vec<f64>,
    /// Maximum-likelihood U of p(E) = 2U E/(E+U)³ (J); `null` for fewer than 2 ejecta [P §4.2].
    pub spectrum_u_j: Option<f64>,
    /// Mean depth of origin z_s − z(t₀) of the ejected target grains (m) [P §4.2].
    pub mean_origin_depth_m: Option<f64>,
    /// Σ E / E_tot; `null` when the impact energy is unknown.
    pub energy_fraction: Option<f64>,
    /// Ids of the ejected grains, in the order of `energies_j`.
    pub ids: Vec<u64>,
    /// Standard error of U (observed Fisher information) (J).
    pub spectrum_u_stderr_j: Option<f64>,
    /// Standard error of the mean depth of origin, s/√n (m); `null` for fewer than 2 grains.
    pub origin_depth_stderr_m: Option<f64>,
    /// Depth of origin of every ejected target grain found in the initial snapshot (m), in
    /// ascending id order.
    pub origin_depths_m: Vec<f64>,
    /// Lateral distance from the impact axis of the initial position of every ejected target
    /// grain (m), in the order of `origin_depths_m`: where on the surface the ejecta come from
    /// [P §3.1, Fig. 11: "from the crater side walls and around the crater rim"].
    pub origin_radii_m: Vec<f64>,
    /// Σ E over the ejecta (J).
    pub total_energy_j: f64,
    /// E_tot used for `energy_fraction` (J).
    pub impact_energy_j: Option<f64>,
    /// Where E_tot came from: "option", "initial projectile kinetic energy" or "unknown".
    pub impact_energy_source: String,
    /// The ejection height z_s + cut (m).
    pub cut_z_m: f64,
    /// Number of clusters.
    pub clusters: usize,
    /// The yield at other ejection heights ([`SENSITIVITY_CUTS_M`] above z_s), for the paper's
    /// check that "a slightly smaller value, or any larger value, would not change the final
    /// count of ejecta by more than around 5%" [P §4.1].
    pub yield_by_cut: Vec<CutYield>,
}

/// Heights above z_s at which [`Ejecta::yield_by_cut`] counts (m): slightly below the paper's
/// 3.5 µm, the paper's, and larger ones up to 10 µm.
pub const SENSITIVITY_CUTS_M: [f64; 5] = [3.0e-6, 3.5e-6, 5.0e-6, 7.0e-6, 10.0e-6];

/// The yield at one ejection height.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CutYield {
    /// Height above z_s (m).
    pub cut_m: f64,
    /// Grains with centre z ≥ z_s + cut_m.
    #[serde(rename = "yield")]
    pub yield_count: usize,
}

/// Mean and standard error s/√n (sample standard deviation) of `x`.
pub fn mean_stderr(x: &[f64]) -> (Option<f64>, Option<f64>) {
    let n = x.len();
    if n == 0 {
        return (None, None);
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (Some(mean), None);
    }
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (Some(mean), Some((var / n as f64).sqrt()))
}
