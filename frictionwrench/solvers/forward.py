"""Forward-error estimate of a backend's answer: the condition number of its free block
times its residual.

On the free rows ``F`` (strictly inside their bounds) an answer solves
``D_FF lam_F = -(c_F + D_FB lam_B)`` up to its residual; the error of ``lam_F`` is then at
most ``kappa(R D_FF C)`` times the relative residual, with ``R``, ``C`` the equilibration
of the block (:func:`_equilibrated`; the Jacobi scaling for a symmetric PSD one) and
``kappa`` the condition number on the range of the block (its singular values below
``m eps`` times the largest, the round-off of a singular block, count as zero: ``lam`` is
not unique along those directions, ``w`` and ``D lam`` are, so they do not count). The ``exact`` kernel estimates its own
(with iterative refinement, see :mod:`._kernel`).
"""

import numpy as np

from ._kernel import EPS
from .scaling import pow2


WEAK = 1e-8  #: |w_i| / (row's terms) below which a row at a bound counts as free


def _equilibrated(B, sweeps=4):
    """``R B C`` with diagonal ``R``, ``C`` (powers of 2) that bring every row's and column's
    largest entry near 1 (Ruiz's iteration; for a PSD block with a unit diagonal it is the
    identity): the condition number then measures the data, not the units of its rows."""
    B = B.copy()
    for _ in range(sweeps):
        r = np.abs(B).max(axis=2)
        B /= pow2(np.sqrt(np.where(r > 0, r, 1.0)))[:, :, None]
        col = np.abs(B).max(axis=1)
        B /= pow2(np.sqrt(np.where(col > 0, col, 1.0)))[:, None, :]
    return B


def free_block_condition(D, free, gd):
    """Condition number (on the range) of the Jacobi-scaled free block of each problem:
    ``D`` (M, n, n), ``free`` (N, n) bool, problem ``k`` using ``D[k // gd]``; 1 where no row is free."""
    N, n = free.shape
    out = np.ones(N)
    keys = np.column_stack([np.arange(N) // gd, free.astype(np.int64)])
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    cond = np.ones(len(uniq))
    sizes = uniq[:, 1:].sum(axis=1)
    for m in np.unique(sizes):
        if m == 0:
            continue
        sel = np.flatnonzero(sizes == m)
        idx = np.array([np.flatnonzero(uniq[u, 1:]) for u in sel])
        blocks = D[uniq[sel, 0][:, None, None], idx[:, :, None], idx[:, None, :]]
        blocks = _equilibrated(blocks)
        sv = np.linalg.svd(blocks, compute_uv=False)
        top = sv[:, 0]
        low = np.where(sv > m * EPS * top[:, None], sv, np.inf).min(axis=1)
        cond[sel] = np.where(top > 0, top / low, 1.0)
    out[:] = cond[inverse]
    return out


def forward_error(D, c, lam, w, lo, hi, rel, gd, gb):
    """Estimated relative forward error of each answer: ``kappa_F * max(rel, eps)``; NaN where
    ``lam`` is not finite. ``F`` holds the free rows and the weakly active ones (at a bound
    with ``|w_i|`` below ``WEAK`` times the row's terms), which a tiny change of the data can free."""
    N = lam.shape[0]
    lo_k, hi_k = np.repeat(lo, gb, axis=0)[:N], np.repeat(hi, gb, axis=0)[:N]
    finite = np.all(np.isfinite(lam), axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        terms = np.abs(c) + np.einsum("kij,kj->ki", np.abs(np.repeat(D, gd, axis=0)), np.abs(lam))
        weak = np.abs(w) <= WEAK * terms
    free = ((lam > lo_k) & (lam < hi_k) | weak & (lo_k < hi_k)) & finite[:, None]
    out = free_block_condition(D, free, gd) * np.maximum(rel, EPS)
    return np.where(finite, out, np.nan)
