"""How the yield exponents of Eq. 11 (Y ∝ v^ε N_p^ζ; the paper's ε = 1, ζ = 1/3) depend on how the fit
weighs the runs (issue 9, rows 25a, 25b; the report's fit is `sweep fit`: ordinary least squares of
ln Y, every run alike, with a bootstrap over cells).

At 5 m/s the grid's yields are counts of 0-8 grains, whose ln Y scatters by 1/√Y (35-100 %) from
counting alone, while the fast cells count hundreds. Prints, over the finished grid runs with Y > 0
(results/paper/archive; no simulation), the yield counted in the fixed frame as the report counts
it (`analysis.frames.other`, orchestrator/src/frame.rs; the logs before 2026-12-25 read the bed
frame's, which the free bottom's drift inflates after the largest impacts), ε and ζ from:
  - ordinary least squares of ln Y (the report's estimator), all speeds and without 5 m/s;
  - weighted least squares with σ²(ln Y) = 1/Y + 0.15² (counting noise and the paper's 15 %
    run-to-run scatter of Y [P §2.2]; the weights of the report's monomer row 40c);
  - Poisson maximum likelihood of the counts (log link), which also keeps the runs with Y = 0.

Usage (from the repository root):
    python3 results/bench/yield_exponent.py [results/paper/archive]
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from yield_frame import grid_runs  # noqa: E402


Y = "Y_lab"  # the fixed frame's yield, the report's (yield_frame.py has both)


def design(rows):
    return np.c_[np.ones(len(rows)), np.log([r["v"] for r in rows]), np.log([r["np"] for r in rows])]


def least_squares(rows, weights=None):
    X, y = design(rows), np.log([r[Y] for r in rows])
    w = np.ones(len(rows)) if weights is None else np.sqrt(weights)
    return np.linalg.lstsq(X * w[:, None], y * w, rcond=None)[0][1:]


def poisson(rows):
    """Maximum likelihood of Y ~ Poisson(exp(X b)) by Newton's method (iteratively reweighted)."""
    X, y = design(rows), np.array([r[Y] for r in rows], float)
    b = np.linalg.lstsq(X, np.log(y + 0.5), rcond=None)[0]
    for _ in range(100):
        mu = np.exp(X @ b)
        step = np.linalg.solve(X.T @ (X * mu[:, None]), X.T @ (y - mu))
        b += step
        if np.abs(step).max() < 1e-12:
            break
    return b[1:]


def main():
    rows = grid_runs(sys.argv[1] if len(sys.argv) > 1 else "results/paper/archive")
    positive = [r for r in rows if r[Y] > 0]
    fast = [r for r in positive if r["v"] > 5]
    print("# %d finished grid runs, %d with Y > 0 (%d of them at 5 m/s: Y = %s)"
          % (len(rows), len(positive), len(positive) - len(fast), " ".join(str(r[Y]) for r in positive if r["v"] == 5)))
    print("# estimator | runs | ε | ζ   (the paper: 1, 1/3)")
    for name, sel, f in [
        ("ordinary least squares of ln Y (the report's)", positive, least_squares),
        ("ordinary least squares of ln Y, without 5 m/s", fast, least_squares),
        ("weighted least squares, σ² = 1/Y + 0.15²", positive, lambda s: least_squares(s, 1.0 / (1.0 / np.array([r[Y] for r in s]) + 0.15 ** 2))),
        ("Poisson maximum likelihood (Y = 0 kept)", rows, poisson),
    ]:
        eps, zeta = f(sel)
        print("%s | %d | %.3f | %.3f" % (name, len(sel), eps, zeta))


if __name__ == "__main__":
    main()
