"""``exact``: frictionwrench's own batched active-set solver (numba kernel).

Supports: dense ``D`` positive definite or semidefinite (consistent data), any
bounds including infinite ones, batches with shared or per-problem ``D`` and
bounds. Exact: the answer is one linear solve on the final active set, checked
by its natural-map residual in the same compiled pass. The kernel runs in
parallel over the batch (numba threads) and is compiled on first use and cached
on disk, so later processes load it instead of compiling it again; for ``n <= 9``
(``_kernel.UNROLL_N``) it is compiled for that ``n`` (1.3x to 1.7x faster per problem).
"""

from ._kernel import STATUS_TEXT, solve_batch

OPTIONS = {"tol": 1e-12, "max_iter": None}

#: the kernel computes ``w``, the active set and the residuals itself (see registry)
SELF_CHECKED = True


def solve(D, c, lo, hi, tol=1e-12, max_iter=None):
    """Batch interface: arrays of shape (M, n, n), (N, n), (M', n) with M, M' dividing N.

    ``tol`` is the relative threshold below which a wrongly signed multiplier counts as
    zero; ``max_iter`` defaults to ``20 n + 50`` active-set changes. Returns ``(lam,
    status codes into STATUS_TEXT, extras)``; ``extras["check"]`` holds ``(w, active,
    residual, relative residual)``.
    """
    n = c.shape[1]
    max_iter = 20 * n + 50 if max_iter is None else int(max_iter)
    lam, w, active, residual, rel, code, iters = solve_batch(D, c, lo, hi, float(tol), max_iter)
    return lam, code, {"iterations": iters, "check": (w, active, residual, rel)}
