#!/usr/bin/env python3
"""The tail of the ejecta energy spectra against Eq. 13's, f(E) ∝ E/(E+U)³ [P §4.2] (row 33b).

Row 33b fits a power law E^-α to each spectrum cell's pooled ejecta energies above 10 U by
maximum likelihood, α = 1 + n / Σ ln(E/10U), and asks for the paper's E⁻². Eq. 13 reaches E⁻²
only asymptotically; this script gives what the same estimator reads on Eq. 13 itself, and the
share of ejecta above 10 U, so that ours can be set against the law and not only its limit:

  - Eq. 13's CDF is (E/(E+U))², so a fraction 1 − (10/11)² = 17.4 % of its ejecta lie above 10 U;
  - the estimator's limit on Eq. 13's tail is 1 + 1/E[ln(E/10U) | E > 10U] (integrated here).

Per spectrum cell of the sweep (energies from the lab frame's lists where the engine records
them beside a bed-frame result, as the report reads them, `orchestrator/src/frame.rs`; U from
the stored `spectrum_fits`): n above 10 U, the share and its binomial standard error, α ± se.

    python3 results/bench/spectrum_tail.py results/paper.sqlite

Needs numpy.
"""
import json
import sqlite3
import sys

import numpy as np

CUT = 10.0


def energies(result):
    """The ejecta energies the report reads (frame.rs: ejecta_list)."""
    frames = (result.get("analysis") or {}).get("frames") or {}
    other = frames.get("other") or {}
    if frames.get("measured_in") == "bed" and other.get("frame") == "lab":
        lab = (other.get("ejecta") or {}).get("energies_j")
        if lab is not None:
            return lab
    for path in (("ejecta",), ("analysis", "ejecta")):
        node = result
        for k in path:
            node = (node or {}).get(k)
        if node and node.get("energies_j") is not None:
            return node["energies_j"]
    return []


def eq13_tail():
    """(share above CUT·U, the estimator's limit α) for p(E) = 2U E/(E+U)³ with U = 1."""
    share = 1.0 - (CUT / (CUT + 1.0)) ** 2
    # E[ln(E/CUT) | E > CUT] = ∫_CUT^∞ (1 − F(E)) / E dE / share, F(E) = (E/(E+1))².
    x = np.logspace(np.log10(CUT), 9, 400001)
    survival = 1.0 - (x / (x + 1.0)) ** 2
    mean_log = np.trapezoid(survival / x, x) / share
    return share, 1.0 + 1.0 / mean_log


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite"
    db = sqlite3.connect(path)
    print(f"# command: python3 results/bench/spectrum_tail.py {path}")
    share, alpha = eq13_tail()
    print(f"Eq. 13: {100 * share:.1f} % of the ejecta above {CUT:g} U; maximum-likelihood α above {CUT:g} U → {alpha:.3f}")
    fits = db.execute("SELECT np, v_m_s, u_j FROM spectrum_fits ORDER BY np, v_m_s").fetchall()
    print("cell (N_p, v m/s) | impacts | ejecta | U (J) | above 10 U | share ± se | α ± se | (α − Eq. 13's)/se | share off by (σ)")
    for np_, v, u in fits:
        rows = db.execute(
            "SELECT r.result_json FROM results r JOIN jobs j ON j.hash = r.job_hash "
            "JOIN sweep_jobs s ON s.job_hash = j.hash WHERE j.np = ? AND j.v_m_s = ? AND s.snapshot = 0 AND s.spectrum = 1",
            (np_, v),
        ).fetchall()
        e = np.array([x for (rj,) in rows for x in energies(json.loads(rj)) if x and x > 0 and np.isfinite(x)])
        tail = e[e > CUT * u]
        n = len(tail)
        p = n / len(e)
        p_se = np.sqrt(share * (1 - share) / len(e))
        line = f"({np_}, {v:g}) | {len(rows)} | {len(e)} | {u:.3e} | {n} | {100 * p:.1f} ± {100 * p_se:.1f} %"
        if n >= 20:
            a = 1.0 + n / np.log(tail / (CUT * u)).sum()
            se = (a - 1.0) / np.sqrt(n)
            line += f" | {a:.2f} ± {se:.2f} | {(a - alpha) / se:+.1f} | {(p - share) / p_se:+.1f}"
        else:
            line += f" | fewer than 20 | | {(p - share) / p_se:+.1f}"
        print(line)


if __name__ == "__main__":
    main()
