"""``nsgs``: nonsmooth Gauss-Seidel over the contacts with an exact local solve, then a polish.

Supports any ``M`` (dense or scipy sparse, stored as CSR), thousands of contacts, a warm start
``r0``. One sweep visits the contacts in order and solves each one-contact problem
``u_i = W_ii r_i + b_i`` (``b_i`` with the latest forces of the other contacts) exactly
(``_local.local_solve``: separated, stick, or the sliding direction of a degree-4 polynomial,
refined to round-off). Convergence is not guaranteed (Coulomb problems are not monotone); the
row-wise residual is computed after each batch of sweeps. Once it is below ``polish_below``,
the iterate's state pattern is solved by Newton's method (``_polish``) and kept where that
reaches ``tol``; else the sweeps go on (polished again each time the pattern changes).
Status: solved, the sweep limit (with the residual reached), or divergence (``r`` NaN).
"""

import numpy as np
import scipy.sparse as sp

from ..._checks import as_vector
from ..jit import njit
from ._core import DIM, coulomb_residual, diagonal_blocks, identify
from ._local import local_solve
from ._polish import polish

OPTIONS = {"tol": 1e-10, "max_sweeps": 2000, "polish_below": 1e-5, "r0": None}
STATUS_TEXT = ("solved", "sweep limit reached", "diverged (forces above 1e100)")


@njit()
def _sweeps(indptr, indices, data, q, mu, W, r, count):
    """``count`` Gauss-Seidel sweeps over the contacts, in place on ``r``."""
    n = mu.size
    b, r0, out = np.empty(3), np.empty(3), np.empty(3)
    for _ in range(count):
        for i in range(n):
            for a in range(3):
                row = 3 * i + a
                acc = q[row]
                for k in range(indptr[row], indptr[row + 1]):
                    acc += data[k] * r[indices[k]]
                b[a] = acc
            for a in range(3):
                r0[a] = r[3 * i + a]
            for a in range(3):
                b[a] -= W[i, a, 0] * r0[0] + W[i, a, 1] * r0[1] + W[i, a, 2] * r0[2]
            local_solve(W[i], b, mu[i], r0, out)
            for a in range(3):
                r[3 * i + a] = out[a]


def warm_up():
    """Load (or compile) the sweep kernel, so that a timed solve does not include it."""
    A = sp.csr_matrix(np.eye(DIM))
    _sweeps(A.indptr, A.indices, A.data, np.array([-1.0, 0.5, 0.0]), np.array([0.5]),
            diagonal_blocks(A, 1), np.zeros(DIM), 1)


def solve(M, q, mu, tol=1e-10, max_sweeps=2000, polish_below=1e-5, r0=None):
    """``(r, status, extras)``; ``extras``: sweeps, polished (bool), polishes tried."""
    n = mu.size
    A = M if sp.issparse(M) else sp.csr_matrix(M)
    A.sort_indices()
    W = diagonal_blocks(A, n)
    r = np.zeros(DIM * n) if r0 is None else as_vector("r0", r0, DIM * n).copy()
    done, chunk, tries, pattern = 0, 1, 0, None
    while done < max_sweeps:
        step = min(chunk, max_sweeps - done)
        _sweeps(A.indptr, A.indices, A.data, q, mu, W, r, step)
        done += step
        chunk = min(2 * chunk, 32)
        if not np.all(np.isfinite(r)) or np.abs(r).max() > 1e100:
            return np.full(r.size, np.nan), STATUS_TEXT[2], {"sweeps": done, "polished": False, "polishes": tries}
        res = coulomb_residual(A, q, mu, r)
        if res <= tol:   # solved: the polish may still take it to round-off
            new, new_res, ok = polish(A, q, mu, r)
            return new, "solved", {"sweeps": done, "polished": ok, "polishes": tries + 1}
        if res <= polish_below:
            codes = identify(A, q, mu, r)
            if pattern is None or np.any(codes != pattern):
                pattern, tries = codes, tries + 1
                new, new_res, ok = polish(A, q, mu, r, codes)
                if ok and new_res <= tol:
                    return new, "solved", {"sweeps": done, "polished": True, "polishes": tries}
    new, new_res, ok = polish(A, q, mu, r)
    status = "solved" if new_res <= tol else STATUS_TEXT[1]
    return new, status, {"sweeps": done, "polished": ok, "polishes": tries + 1}
