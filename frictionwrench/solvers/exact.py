"""``exact``: frictionwrench's own batched active-set solver (numba kernel).

Supports: dense ``D`` positive definite or semidefinite (consistent data), any
bounds including infinite ones, batches with shared or per-problem ``D`` and
bounds. Exact: the answer is one linear solve on the final active set, checked
by its natural-map residual. The kernel is compiled on first use and cached on disk.
"""

import numpy as np

from ._kernel import STATUS_TEXT, solve_batch

OPTIONS = {"tol": 1e-12, "max_iter": None}


def solve(D, c, lo, hi, tol=1e-12, max_iter=None):
    """Batch interface: arrays of shape (N|1, n, n), (N, n), (N|1, n). Returns (lam, status, extras)."""
    n = c.shape[1]
    max_iter = 20 * n + 50 if max_iter is None else int(max_iter)
    lam, _, code, iters = solve_batch(D, c, lo, hi, float(tol), max_iter)
    status = np.array([STATUS_TEXT[k] for k in range(6)], dtype=object)[code]
    return lam, status, {"iterations": iters}
