"""``exact``: frictionwrench's own cone-program solver, compiled (:mod:`._kernel`).

Supports: any symmetric PSD ``D`` (dependent rows included: ``lam`` of least Jacobi norm on each
pattern, ``w`` unique), box rows, balls of 2 and 3 rows, degenerate blocks; batches sharing ``D``
reuse the factors of their patterns and start from the previous problem's pattern. Runs compiled
(loaded from the disk cache after the first compilation), on threads for large batches.
"""

import numpy as np

from .._dispatch import call_range, compiled
from ..backend import BackendOutput, Capabilities
from ._kernel import STATUS_TEXT, _check_range
from ._solve import _solve_range


class Exact:
    """The ``exact`` backend (see the module docstring)."""

    capabilities = Capabilities(self_checked=True, equilibrate=False, warm_start=True)
    options = {"tol": None, "max_iter": 12}

    def __init__(self, name="exact"):
        self.name = name

    def solve(self, L, tol=1e-12, max_iter=12):
        N, n = L.c.shape
        lam, w, rowq = np.empty((N, n)), np.empty((N, n)), np.empty((N, n))
        active = np.empty((N, n), dtype=np.int8)
        nu = np.empty((N, len(L.blocks)))
        rel, ferr = np.empty(N), np.empty(N)
        status, path = np.empty(N, dtype=np.int8), np.empty(N, dtype=np.int8)
        iters = np.empty(N, dtype=np.int32)
        head = (L.D, L.c, L.lo, L.hi, L.scale, L.ball_ptr, L.ball_rows, float(tol), int(max_iter))
        tail = (lam, w, active, nu, rel, rowq, ferr, status, iters, path)
        compiled(call_range, _solve_range, N * (n + 2) ** 3, N, head, tail)
        info = {"iterations": iters, "path": path, "forward_error": ferr, "nu": nu, "row_residuals": rowq}
        return BackendOutput(lam, status, STATUS_TEXT, info, (w, active, rel))


def make(name="exact"):
    return Exact(name)


def check(L, lam):
    """``w``, the largest relative residual per problem and each row's (:func:`._kernel.check_one`) of
    answers ``lam`` (N, n) of the layout ``L``: frictionwrench's check of any backend."""
    N, n = L.c.shape
    w, rowq, rel = np.empty((N, n)), np.empty((N, n)), np.empty(N)
    lam = np.ascontiguousarray(lam, dtype=float)
    compiled(call_range, _check_range, N * (n + 2) ** 2, N, (L.D, L.c, L.lo, L.hi, L.scale, L.ball_ptr, L.ball_rows),
             (lam, w, rel, rowq))
    return w, rel, rowq
