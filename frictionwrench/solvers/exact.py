"""``exact``: frictionwrench's own batched active-set solver (numba kernel, :mod:`._kernel`).

Supports: dense ``D`` positive definite or semidefinite (consistent data), any
bounds including infinite ones, batches with shared or per-problem ``D`` and
bounds. The answer is one linear solve on the final active set, refined in
double-double arithmetic where the free block is ill-conditioned, and checked (its
row-wise residual and forward-error estimate) in the same compiled pass. Every
threshold is relative to its own row, so the method needs no equilibration. The
kernel is compiled on first use and cached on disk (:mod:`.jit`), once for every ``n``;
a process whose work at one ``n <= 9`` (``_kernel.UNROLL_N``) grows beyond what compiling a
version for that ``n`` costs (8e7 problems at ``n = 5``) compiles it (1.1x to 1.5x faster per
problem), and uses it at once where it is cached. A large batch runs in chunks on threads,
and the first small batches of a process run the same source interpreted, without
compiling (:mod:`.kernels`: the same bits on every path).
"""

from .kernels import solve_batch
from ._codes import RESCALE, STATUS_TEXT
from .backend import BackendOutput, Capabilities


class Exact:
    """The ``exact`` backend (see the module docstring)."""

    capabilities = Capabilities(symmetric_only=True, self_checked=True, equilibrate=False, warm_start=True)
    options = {"tol": None, "max_iter": None}
    RESCALE = RESCALE

    def __init__(self, name="exact"):
        self.name = name

    def solve(self, D, c, lo, hi, tol=1e-12, ftol=1e-8, max_iter=None):
        """Batch interface: arrays of shape (M, n, n), (N, n), (M', n) with M, M' dividing N.

        ``tol`` is the threshold, relative to the terms of its row, below which a wrongly
        signed multiplier counts as zero; ``ftol`` the forward error above which an answer is
        ``ILL_CONDITIONED``; ``max_iter`` defaults to ``20 n + 50`` active-set changes.
        """
        n = c.shape[1]
        max_iter = 20 * n + 50 if max_iter is None else int(max_iter)
        lam, w, active, residual, rel, ferr, code, iters = solve_batch(D, c, lo, hi, float(tol), float(ftol),
                                                                        max_iter)
        return BackendOutput(lam, code, STATUS_TEXT, {"iterations": iters}, (w, active, residual, rel, ferr))


def make(name="exact"):
    return Exact(name)
