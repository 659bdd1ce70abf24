#!/usr/bin/env python3
"""How much the fitted U of Eq. 13, f(E) ∝ E/(E+U)³ [P §4.2], depends on the fit method.

The paper says "We fitted our energy distributions to this law" and gives U for three cells, but
not how it fitted. physics.md §9 [R] recommends the maximum likelihood of the normalised pdf
p(E) = 2U E/(E+U)³ on the raw energies, which is what `sweep fit` and the report use. This script
reads the ejecta energies of every finished run in a sweep database (at t_end, in the frame the
report reads them: the lab frame's list where the engine measured in the bed's, spectrum_tail.py's
`energies`) and fits U in the ways a reader of Fig. 10a might have:

  ml            maximum likelihood on the raw energies (ours; N/U = 3 Σ 1/(E_k+U))
  ml_binned     Poisson maximum likelihood on counts in log bins (10 per decade), same pdf
  lsq_logdens   least squares of log p(E) against the log of the density in log bins
                (a curve fitted by eye or by a line fit on a log-log plot of f(E))
  lsq_counts    least squares of A·E/(E+U)³ against the counts per log bin, i.e. against
                E·f(E), as if a log-binned histogram were f(E)
  lsq_logcounts the same in log space
  2x_peak       U = 2 E_max, E_max read as the highest log bin of the counts (what a log-binned
                plot shows as "the maximum", which for Eq. 13 lies at 2U, not U/2)

Energies of one cell are pooled over its impacts, as the paper pooled up to five.

    python3 results/bench/spectrum_fit_method.py results/paper.sqlite

Needs numpy and scipy (pip install numpy scipy).
"""
import json
import sqlite3
import sys
from collections import defaultdict

import numpy as np
from scipy.optimize import brentq, minimize
from spectrum_tail import energies

PAPER_U_J = {(50, 25.0): 1.4e-15, (150, 25.0): 2.0e-15, (50, 150.0): 8.0e-15}
# RBU12b's monomer at 30 m/s, quoted by the paper [P §4.2] (physics.md §10 #40).
PAPER_MONOMER_U_J = {30.0: 1.4e-15}
PER_DECADE = 10


def ml(e):
    n = len(e)
    g = lambda lu: n / np.exp(lu) - 3.0 * np.sum(1.0 / (e + np.exp(lu)))
    return float(np.exp(brentq(g, np.log(e.min() * 1e-6), np.log(e.max() * 1e6))))


def log_bins(e):
    lo = np.floor(np.log10(e.min()) * PER_DECADE) / PER_DECADE
    hi = np.ceil(np.log10(e.max()) * PER_DECADE) / PER_DECADE + 1.0 / PER_DECADE
    edges = 10.0 ** np.arange(lo, hi + 1e-9, 1.0 / PER_DECADE)
    counts, _ = np.histogram(e, edges)
    return edges, counts.astype(float), np.sqrt(edges[1:] * edges[:-1])


def cdf(x, u):
    """CDF of p(E) = 2U E/(E+U)³: E²/(E+U)²."""
    return x * x / (x + u) ** 2


def ml_binned(e, edges, counts):
    def nll(lu):
        u = np.exp(lu)
        p = np.clip(np.diff(cdf(edges, u)), 1e-300, None)
        return -np.sum(counts * np.log(p))
    r = minimize(lambda x: nll(x[0]), [np.log(ml(e))], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12})
    return float(np.exp(r.x[0]))


def lsq_log(x, y, u0, power):
    """Least squares in log space of y ≈ A·E^power/(E+U)³ (A free)."""
    m = y > 0
    lx, ly = x[m], np.log(y[m])

    def sse(lu):
        u = np.exp(lu)
        model = power * np.log(lx) - 3.0 * np.log(lx + u)
        la = np.mean(ly - model)
        return np.sum((ly - model - la) ** 2)
    r = minimize(lambda v: sse(v[0]), [np.log(u0)], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14})
    return float(np.exp(r.x[0]))


def lsq_lin(x, y, u0):
    """Least squares of y ≈ A·E/(E+U)³ with linear residuals (A solved in closed form)."""
    def sse(lu):
        s = x / (x + np.exp(lu)) ** 3
        a = np.dot(s, y) / np.dot(s, s)
        return np.sum((y - a * s) ** 2)
    r = minimize(lambda v: sse(v[0]), [np.log(u0)], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-40})
    return float(np.exp(r.x[0]))


def methods(e):
    u_ml = ml(e)
    edges, counts, centres = log_bins(e)
    dens = counts / (len(e) * np.diff(edges))
    return {
        "ml": u_ml,
        "ml_binned": ml_binned(e, edges, counts),
        "lsq_logdens": lsq_log(centres, dens, u_ml, 1.0),
        "lsq_counts": lsq_lin(centres, counts, 4.0 * u_ml),
        "lsq_logcounts": lsq_log(centres, counts, 4.0 * u_ml, 1.0),
        "2x_peak": 2.0 * float(centres[np.argmax(counts)]),
    }


def main():
    db = sqlite3.connect(sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite")
    rows = db.execute(
        "select json_extract(result_json,'$.np'), json_extract(result_json,'$.v_m_s'), "
        "json_extract(result_json,'$.monomer_radius_factor'), json_extract(result_json,'$.run.simulated_s'), "
        "result_json, instr(jobs.params_json, '\"--fast\"') > 0 "
        "from results join jobs on jobs.hash = results.job_hash"
    ).fetchall()
    cells = defaultdict(list)
    for np_, v, mono, sim, result, fast in rows:
        # The end state of each impact: fast runs (`--fast` among the job's engine arguments,
        # projected to 20 µs whether they stopped early or not) and 20 µs reference runs;
        # snapshots at other times and the run-length run are left out; a reference-mode run of an
        # impact whose fast run is also here is left out too (the same impact twice).
        if abs(sim - 20e-6) > 1e-9 and not fast:
            continue
        cells[(np_, v, mono)].append((fast, energies(json.loads(result))))
    print(f"# U of Eq. 13 by fit method; energies at t_end, pooled per cell; log bins {PER_DECADE} per decade")
    print(f"# command: python3 results/bench/spectrum_fit_method.py {sys.argv[1] if len(sys.argv) > 1 else 'results/paper.sqlite'}")
    names = None
    for (np_, v, mono), runs in sorted(cells.items(), key=lambda kv: (kv[0][2] is not None, kv[0][0], kv[0][1])):
        fast_runs = [r for r in runs if r[0]]
        chosen = fast_runs if fast_runs else runs
        e = np.array([x for _, es in chosen for x in es if x > 0])
        if len(e) < 20:
            continue
        paper = PAPER_MONOMER_U_J.get(v) if mono is not None else PAPER_U_J.get((np_, v))
        if paper is None:
            continue
        u = methods(e)
        if names is None:
            names = list(u)
            print("| cell | runs | ejecta | " + " | ".join(names) + " | paper | paper/ml |")
            print("|---" * (len(names) + 5) + "|")
        label = f"monomer 3R, {v:g} m/s" if mono is not None else f"N_p = {np_}, {v:g} m/s"
        cols = " | ".join(f"{u[k]:.2e} ({u[k] / u['ml']:.2f})" for k in names)
        print(f"| {label} | {len(chosen)} | {len(e)} | {cols} | {paper:.1e} | {paper / u['ml']:.2f} |")
    print("# each U in J, with its ratio to the maximum-likelihood U in brackets")


if __name__ == "__main__":
    main()
