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
    """``(R B C, C)`` with diagonal ``R``, ``C`` (powers of 2; ``C`` returned as its diagonal) that
    bring every row's and column's largest entry near 1 (Ruiz's iteration; for a PSD block with a
    unit diagonal it is the identity): the condition number then measures the data, not the units
    of its rows."""
    B = B.copy()
    C = np.ones(B.shape[:2])
    for _ in range(sweeps):
        r = np.abs(B).max(axis=2)
        B /= pow2(np.sqrt(np.where(r > 0, r, 1.0)))[:, :, None]
        col = pow2(np.sqrt(np.where((col := np.abs(B).max(axis=1)) > 0, col, 1.0)))
        B /= col[:, None, :]
        C /= col
    return B, C


def free_blocks(D, free, gd):
    """Condition number (on the range) of the equilibrated free block of each problem: ``D``
    (M, n, n), ``free`` (N, n) bool, problem ``k`` using ``D[k // gd]``; 1 where no row is free.
    Also the null directions of the singular blocks: a list of ``(problems, rows, V)`` with ``V``
    (len(problems), m, d) the right null vectors of ``D_FF`` (in ``lam``'s units) on the free rows."""
    N, n = free.shape
    keys = np.column_stack([np.arange(N) // gd, free.astype(np.int64)])
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    cond = np.ones(len(uniq))
    sizes = uniq[:, 1:].sum(axis=1)
    null = []
    for m in np.unique(sizes):
        if m == 0:
            continue
        sel = np.flatnonzero(sizes == m)
        idx = np.array([np.flatnonzero(uniq[u, 1:]) for u in sel])
        blocks, C = _equilibrated(D[uniq[sel, 0][:, None, None], idx[:, :, None], idx[:, None, :]])
        _, sv, Vt = np.linalg.svd(blocks)
        top = sv[:, 0]
        zero = sv <= m * EPS * top[:, None]
        low = np.where(zero, np.inf, sv).min(axis=1)
        cond[sel] = np.where(top > 0, top / low, 1.0)
        for d in np.unique(zero.sum(axis=1)):
            if d == 0:
                continue
            groups = sel[zero.sum(axis=1) == d]
            where = np.flatnonzero(zero.sum(axis=1) == d)
            V = C[where][:, :, None] * np.swapaxes(Vt[where, m - d:], 1, 2)     # null vectors of D_FF
            for g, rows, v in zip(groups, idx[where], V):
                null.append((np.flatnonzero(inverse == g), rows, v))
    return cond[inverse], null


def _inconsistency(D, c, lam, gd, null):
    """Per problem with a singular free block: the largest ``|w_i| / (row's terms)`` over its free rows
    at ``lam`` without its components along the block's null directions. A consistent problem leaves
    those components free (``w`` does not depend on them: ``D_FF v = 0``) and this is round-off; an
    inconsistent one (``c_F`` off the range: no solution) has no ``w_F = 0`` at all, which a huge
    null component can hide from the row-wise residual (its terms dwarf ``c``) but not from this."""
    out = np.zeros(lam.shape[0])
    for problems, rows, V in null:
        x = lam[problems].copy()
        coef = np.linalg.lstsq(V, x[:, rows].T, rcond=None)[0]            # (d, P)
        x[:, rows] -= (V @ coef).T
        Dk = D[problems // gd]
        with np.errstate(invalid="ignore", over="ignore"):
            w = np.einsum("kij,kj->ki", Dk[:, rows], x) + c[problems][:, rows]
            terms = np.einsum("kij,kj->ki", np.abs(Dk[:, rows]), np.abs(x)) + np.abs(c[problems][:, rows])
            out[problems] = np.max(np.where(terms > 0, np.abs(w) / terms, 0.0), axis=1)
    return out


def forward_error(D, c, lam, w, lo, hi, rel, gd, gb):
    """Estimated relative forward error of each answer: ``kappa_F * max(rel, eps)``; NaN where
    ``lam`` is not finite. ``F`` holds the free rows and the weakly active ones (at a bound
    with ``|w_i|`` below ``WEAK`` times the row's terms), which a tiny change of the data can free.
    Where the free block is singular, ``rel`` is raised to the answer's inconsistency along the
    block's null directions (:func:`_inconsistency`): a problem without a solution is not solved."""
    N = lam.shape[0]
    lo_k, hi_k = np.repeat(lo, gb, axis=0)[:N], np.repeat(hi, gb, axis=0)[:N]
    finite = np.all(np.isfinite(lam), axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        terms = np.abs(c) + np.einsum("kij,kj->ki", np.abs(np.repeat(D, gd, axis=0)), np.abs(lam))
        weak = np.abs(w) <= WEAK * terms
    free = ((lam > lo_k) & (lam < hi_k) | weak & (lo_k < hi_k)) & finite[:, None]
    kappa, null = free_blocks(D, free, gd)
    out = kappa * np.maximum(np.maximum(rel, EPS), _inconsistency(D, c, np.where(finite[:, None], lam, 0.0), gd,
                                                                   null))
    return np.where(finite, out, np.nan)
