"""The acceptance test of every cone-program answer: a relative residual, row by row and contact by
contact, that holds at any scale of the data.

Box rows (and the rows of degenerate blocks, see :mod:`._layout`) are judged as in the box LCP,
by :func:`frictionwrench.solvers.result.row_residuals`. A ball block ``k`` (rows ``R``, semi-axes
``s``) is judged in its own units: ``x = lam_R / s`` (the unit ball), ``w^ = s w_R`` (so that
``w^ . x = w_R . lam_R``), its terms ``t^ = s (|c_R| + |D_R.| |lam|)`` and its curvature
``d = max_j s_j^2 D_jj``:

* feasibility ``max(||x|| - 1, 0)``;
* the natural map of the normal-cone condition ``-w^ in N_ball(x)`` (stick: ``w^ = 0`` inside;
  slide: ``w^ = -nu x``, ``nu >= 0``, on the sphere), ``e = ||x - P(x - w^ / d)||`` with ``P`` the
  projection on the unit ball, against the block's terms, ``d e / ||t^||``, and against the ball's
  radius 1 with ``w^`` shrunk by its round-off (``ROUNDOFF t^``), as a box row is judged against its
  bounds; ``d = 0`` (rows of ``D`` that vanish): the part of ``w^`` the cone does not allow against
  ``||t^||``.

Every quantity is unchanged by a symmetric scaling of ``D`` with the bounds and semi-axes and by
the units of any block (forces, lengths, masses): ``x``, ``w^ / d`` and ``d / ||t^||`` are
dimensionless. The compiled kernel computes the same (:func:`._kernel.ball_residual`).
"""

import numpy as np

from ..result import row_residuals
from ..tolerances import ROUNDOFF
from ._layout import layout

#: relative size of ``w^`` (against its terms) above which a ball block counts as sliding
SLIDE_TOL = 1e-8


def ball_residual(w, terms, lam, s, ddiag):
    """The relative residual of one ball block (see the module docstring): ``w``, ``terms``,
    ``lam``, ``s`` and ``ddiag = diag(D)`` on the block's rows."""
    x, wh, th = lam / s, s * w, s * terms
    d = np.max(s * s * ddiag)
    rho = np.sqrt(np.sum(x * x))
    tn = np.sqrt(np.sum(th * th))
    feas = max(rho - 1.0, 0.0)
    if d > 0.0:
        e = _natural_map(x, wh / d)
        if e == 0.0:
            return feas
        ws = np.sign(wh) * np.maximum(0.0, np.abs(wh) - ROUNDOFF * th)
        q = max(d * e / tn if tn > 0.0 else np.inf, _natural_map(x, ws / d))
        return max(feas, q)
    if rho < 1.0:
        e = np.sqrt(np.sum(wh * wh))
    else:
        along = min(np.dot(wh, x) / rho, 0.0)
        e = np.sqrt(np.sum((wh - along * x / rho) ** 2))
    return max(feas, e / tn if e > 0.0 else 0.0)


def _natural_map(x, step):
    v = x - step
    nv = np.sqrt(np.sum(v * v))
    p = v / nv if nv > 1.0 else v
    return float(np.sqrt(np.sum((x - p) ** 2)))


def cone_residuals(D, c, lo, hi, blocks, semi_axes, lam):
    """Row-wise relative residuals of an answer ``lam`` of one cone program (n,): the box rows'
    from :func:`~frictionwrench.solvers.result.row_residuals`, each ball block's
    (:func:`ball_residual`) at each of its rows. Arguments as :func:`solve_socp` takes them for one
    problem. The largest entry is what :func:`solve_socp` accepts or rejects."""
    L = layout(D, c, lo, hi, blocks, semi_axes)
    if not L.single:
        raise ValueError("cone_residuals takes one problem: c of shape (n,)")
    lam = np.asarray(lam, dtype=float)
    return _residuals_one(L.D[0], L.c[0], L.lo[0], L.hi[0], L.scale[0], L.ball_ptr[0], L.ball_rows[0], lam)


def _residuals_one(D, c, lo, hi, scale, ptr, rows, lam):
    box = scale == 0
    q = np.where(box, row_residuals(D, c, lo, hi, lam), 0.0)
    w = D @ lam + c
    terms = np.abs(c) + np.abs(D) @ np.abs(lam)
    for k in range(ptr.size - 1):
        r = rows[ptr[k]:ptr[k + 1]]
        if r.size:
            q[r] = ball_residual(w[r], terms[r], lam[r], scale[r], np.diag(D)[r])
    if not np.all(np.isfinite(lam)):
        return np.full(lam.size, np.nan)
    return q


def residuals_of(L, lam):
    """Row-wise relative residuals (N, n) of answers ``lam`` (N, n) of a :class:`._layout.Layout`
    (one problem at a time: the reference the compiled check is tested against)."""
    N = lam.shape[0]
    gd, gb, gs = N // L.D.shape[0], N // L.lo.shape[0], N // L.scale.shape[0]
    return np.stack([_residuals_one(L.D[k // gd], L.c[k], L.lo[k // gb], L.hi[k // gb], L.scale[k // gs],
                                    L.ball_ptr[k // gs], L.ball_rows[k // gs], lam[k]) for k in range(N)])


def terms_of(L, lam):
    """``|c| + |D| |lam|`` per row (N, n): the size of each row's terms (grouped as ``L``)."""
    N, n = lam.shape
    M = L.D.shape[0]
    with np.errstate(invalid="ignore"):
        t = np.einsum("mij,mgj->mgi", np.abs(L.D), np.abs(lam).reshape(M, N // M, n)).reshape(N, n)
    return t + np.abs(L.c)


def block_states(L, lam, w):
    """Each block's state (N, n_blocks) of answers ``lam`` with accelerations ``w``: SLIDE where
    ``||s w_k||`` exceeds ``SLIDE_TOL`` times ``||s terms_k||`` on the block's rows of finite positive
    semi-axis ``s``, else STICK (also for a block without such a row)."""
    N = lam.shape[0]
    terms = terms_of(L, lam)
    s = L.per_problem(L.semi_axes)
    out = np.zeros((N, len(L.blocks)), dtype=np.int8)
    start = 0
    for j, rows in enumerate(L.blocks):
        sj = s[:, start:start + len(rows)]
        start += len(rows)
        wt = np.where(np.isfinite(sj) & (sj > 0), sj, 0.0)
        with np.errstate(invalid="ignore"):
            a = np.sqrt(((wt * w[:, list(rows)]) ** 2).sum(axis=1))
            b = np.sqrt(((wt * terms[:, list(rows)]) ** 2).sum(axis=1))
        out[:, j] = a > SLIDE_TOL * b
    return out
