"""Checks of ``solve_socp``'s arguments and their reduction to box rows and unit balls.

Each ellipsoid block ``k`` (2 or 3 consecutive rows, semi-axes ``s_k``) splits by its axes:
an axis with ``s = 0`` is a row fixed at 0 (``lo = hi = 0``), one with ``s = inf`` a free row,
and the finite positive axes form ``|| S^-1 lam || <= 1`` on their rows: a unit ball in the
variables ``x = lam / s`` when there are 2 or 3 of them, the segment ``|lam| <= s`` (a box row)
when there is one (the paper's wheel: ``mu_long = 0``). The kernels, the residual and every
backend see the same reduction (:class:`Layout`), so a degenerate block is solved and judged
exactly as the box rows it is.
"""

from dataclasses import dataclass
import math

import numpy as np

from ...errors import InputError
from ..._checks import real_array
from .._inputs import as_batch


@dataclass(frozen=True)
class Layout:
    """A batch of cone programs reduced to box rows and unit balls (see the module docstring).

    Attributes
    ----------
    D : ndarray (M, n, n); c : ndarray (N, n)
        Consecutive blocks of N / M problems share a matrix.
    lo, hi : ndarray (G, n)
        Bounds of every row that is not in a ball (box rows and the rows of degenerate blocks);
        -inf, inf at the rows of balls. G divides N.
    scale : ndarray (Gs, n)
        The semi-axis of each row in a ball, 0 at the other rows. Gs divides N.
    ball_ptr : ndarray of int64 (Gs, n_blocks + 1)
        The balls of block ``k`` are the rows ``ball_rows[g, ball_ptr[g, k]:ball_ptr[g, k + 1]]``
        (none when the block is degenerate).
    ball_rows : ndarray of int64 (Gs, n)
    blocks : tuple of tuples of int
        The rows of each block, as given.
    semi_axes : ndarray (Gs, m)
        The semi-axes as given (m rows of blocks, in block order).
    single : bool
        The input was one problem.
    """

    D: np.ndarray
    c: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    scale: np.ndarray
    ball_ptr: np.ndarray
    ball_rows: np.ndarray
    blocks: tuple
    semi_axes: np.ndarray
    single: bool

    @property
    def n(self):
        return self.c.shape[1]

    @property
    def box_rows(self):
        """(Gs, n) bool: the rows outside every ball."""
        return self.scale == 0

    def per_problem(self, arr):
        """``arr`` (G', ...) repeated to one entry per problem (N, ...)."""
        return np.repeat(arr, self.c.shape[0] // arr.shape[0], axis=0)

    def problems(self):
        """Yield ``(k, D_k, c_k, lo_k, hi_k, sig_k, balls_k, new_D, new_b)`` per problem, for the
        backends that solve one problem at a time in the variables ``x = lam / sig`` (``sig`` the
        semi-axis on the rows of balls, 1 elsewhere: the balls become unit balls): ``balls_k`` the
        row lists of the balls; ``new_D`` where ``D`` or the semi-axes (so ``sig D sig``) differ from the
        previous problem's, ``new_b`` where the bounds or the balls do."""
        N = self.c.shape[0]
        gd, gb, gs = N // self.D.shape[0], N // self.lo.shape[0], N // self.scale.shape[0]
        for k in range(N):
            g = k // gs
            sig = np.where(self.scale[g] > 0, self.scale[g], 1.0)
            ptr, rows = self.ball_ptr[g], self.ball_rows[g]
            balls = [rows[ptr[j]:ptr[j + 1]] for j in range(ptr.size - 1) if ptr[j + 1] > ptr[j]]
            yield (k, self.D[k // gd], self.c[k], self.lo[k // gb], self.hi[k // gb], sig, balls,
                   k % gd == 0 or k % gs == 0, k % gb == 0 or k % gs == 0)

    def onto_sets(self, lam):
        """``lam`` (N, n) moved onto its sets: box rows clipped to their bounds, balls scaled into
        themselves (the answers of the backends, before they are checked, as ``solve_box_lcp`` clips)."""
        lam = np.clip(np.asarray(lam, dtype=float), self.per_problem(self.lo), self.per_problem(self.hi))
        sc = self.per_problem(self.scale)
        x = np.where(sc > 0, lam / np.where(sc > 0, sc, 1.0), 0.0)
        ptr, rows = self.per_problem(self.ball_ptr), self.per_problem(self.ball_rows)
        for j in range(ptr.shape[1] - 1):
            for width in (2, 3):
                sel = np.flatnonzero(ptr[:, j + 1] - ptr[:, j] == width)
                if sel.size:
                    idx = rows[sel[:, None], ptr[sel, j][:, None] + np.arange(width)]
                    nrm = np.sqrt((x[sel[:, None], idx] ** 2).sum(axis=1))
                    lam[sel[:, None], idx] /= np.maximum(nrm, 1.0)[:, None]
        return lam

    def subset(self, rows):
        """The layout of the problems ``rows`` (an index array), one group per problem."""
        N = self.c.shape[0]
        gd, gb, gs = N // self.D.shape[0], N // self.lo.shape[0], N // self.scale.shape[0]
        return Layout(np.ascontiguousarray(self.D[rows // gd]), np.ascontiguousarray(self.c[rows]),
                      np.ascontiguousarray(self.lo[rows // gb]), np.ascontiguousarray(self.hi[rows // gb]),
                      np.ascontiguousarray(self.scale[rows // gs]), np.ascontiguousarray(self.ball_ptr[rows // gs]),
                      np.ascontiguousarray(self.ball_rows[rows // gs]), self.blocks,
                      np.ascontiguousarray(self.semi_axes[rows // gs]), False)


def check_blocks(blocks, n):
    """``blocks`` as a tuple of tuples of 2 or 3 consecutive, disjoint rows in ``0..n-1``."""
    if isinstance(blocks, (str, bytes)) or not hasattr(blocks, "__iter__"):
        raise InputError(f"blocks must be a sequence of row sequences (2 or 3 consecutive rows each), got {blocks!r}")
    out, seen = [], set()
    for k, block in enumerate(blocks):
        try:
            rows = tuple(int(r) for r in block)
            ok = all(float(r) == int(r) and not isinstance(r, bool) for r in block)
        except (TypeError, ValueError):
            raise InputError(f"blocks[{k}] must be a sequence of row indices, got {block!r}") from None
        if not ok or len(rows) not in (2, 3) or any(b != a + 1 for a, b in zip(rows, rows[1:])):
            raise InputError(f"blocks[{k}] must be 2 or 3 consecutive row indices, got {block!r}")
        if rows[0] < 0 or rows[-1] >= n:
            raise InputError(f"blocks[{k}] = {rows} must lie in the rows 0..{n - 1} of lam")
        if seen & set(rows):
            raise InputError(f"blocks[{k}] = {rows} overlaps an earlier block (rows {sorted(seen & set(rows))})")
        seen |= set(rows)
        out.append(rows)
    return tuple(out)


def check_semi_axes(semi_axes, m, N):
    """``semi_axes`` as a float array (Gs, m) with Gs dividing N, values >= 0 (inf allowed)."""
    if m == 0:
        return np.zeros((1, 0))
    if semi_axes is None:
        raise InputError(f"semi_axes must be given for the {m} rows of the blocks")
    s = real_array("semi_axes", semi_axes)
    s = s[None] if s.ndim == 1 else s
    if s.ndim != 2 or s.shape[1] != m or s.shape[0] == 0 or N % s.shape[0]:
        raise InputError(f"semi_axes must have shape ({m},) or (G, {m}) with G dividing {N} (one value per row of "
                         f"the blocks, in block order), got {np.shape(semi_axes)}")
    if np.any(np.isnan(s)) or np.any(s < 0):
        raise InputError(f"semi_axes must be >= 0 (0: no friction along that axis, inf: unbounded), got "
                         f"{s.tolist() if s.size <= 20 else '... ' + str(s[np.isnan(s) | (s < 0)][:5].tolist())}")
    return np.ascontiguousarray(s)


def layout(D, c, lo, hi, blocks=(), semi_axes=None):
    """Check the arguments of ``solve_socp`` and reduce them (:class:`Layout`).

    ``lo``, ``hi``: scalar, (n,) or (G, n), the bounds of the box rows; their entries at the rows
    of blocks are ignored (may be NaN).
    """
    c_arr = real_array("c", c)
    if c_arr.ndim not in (1, 2):
        raise InputError(f"c must have shape (n,) or (N, n), got {c_arr.shape}")
    n = c_arr.shape[-1]
    N = 1 if c_arr.ndim == 1 else c_arr.shape[0]
    blocks = check_blocks(blocks, n)
    in_block = np.zeros(n, dtype=bool)
    for rows in blocks:
        in_block[list(rows)] = True
    bounds = []
    for name, b, free in (("lo", lo, -np.inf), ("hi", hi, np.inf)):
        b = real_array(name, b)
        b = np.broadcast_to(b, (n,)) if b.ndim == 0 else b
        if b.ndim in (1, 2) and b.shape[-1] == n:
            b = np.where(in_block, free, b)
        bounds.append(b)
    D, c2, lo, hi, single = as_batch(D, c_arr, *bounds)
    _check_symmetric_psd(D)
    m = int(in_block.sum())
    s = check_semi_axes(semi_axes, m, N)
    G = math.lcm(lo.shape[0], s.shape[0])
    lo, hi = np.repeat(lo, G // lo.shape[0], axis=0), np.repeat(hi, G // hi.shape[0], axis=0)
    rows = np.concatenate([np.array(r) for r in blocks]) if blocks else np.zeros(0, dtype=int)
    s_rows = np.repeat(s, G // s.shape[0], axis=0)
    positive = (s_rows > 0) & np.isfinite(s_rows)
    sizes = np.zeros((G, len(blocks)), dtype=int)
    start = 0
    for k, r in enumerate(blocks):
        sizes[:, k] = positive[:, start:start + len(r)].sum(axis=1)
        start += len(r)
    in_ball = positive & np.repeat(sizes >= 2, [len(r) for r in blocks], axis=1)
    seg = positive & ~in_ball
    lo[:, rows] = np.where(in_ball, -np.inf, np.where(seg, -s_rows, np.where(s_rows == 0, 0.0, -np.inf)))
    hi[:, rows] = np.where(in_ball, np.inf, np.where(seg, s_rows, np.where(s_rows == 0, 0.0, np.inf)))
    Gs = s.shape[0]
    ball = in_ball[:: G // Gs]
    scale = np.zeros((Gs, n))
    scale[:, rows] = np.where(ball, s, 0.0)
    ball_ptr = np.zeros((Gs, len(blocks) + 1), dtype=np.int64)
    ball_rows = np.full((Gs, n), -1, dtype=np.int64)
    if blocks:
        starts = np.cumsum([0] + [len(b) for b in blocks[:-1]])
        ball_ptr[:, 1:] = np.cumsum(np.add.reduceat(ball, starts, axis=1), axis=1)
        order = np.argsort(~ball, axis=1, kind="stable")        # the rows in balls first, in order
        count = ball.sum(axis=1)
        ball_rows[:, :rows.size] = np.where(np.arange(rows.size) < count[:, None], rows[order], -1)
    return Layout(D, c2, np.ascontiguousarray(lo), np.ascontiguousarray(hi), scale, ball_ptr, ball_rows, blocks,
                  s, single)


def _check_symmetric_psd(D):
    """InputError unless every matrix is symmetric (to round-off) and positive semidefinite
    (eigenvalues of its Jacobi-scaled form above -1e-10 times the largest)."""
    diag = np.einsum("kii->ki", D)
    if np.any(diag < 0):
        k = int(np.flatnonzero((diag < 0).any(axis=1))[0])
        raise InputError(f"D must be symmetric positive semidefinite; D[{k}] has a negative diagonal entry "
                         f"{diag[k][diag[k] < 0][0]:.3g}")
    d = np.sqrt(np.where(diag > 0, diag, 1.0))
    J = D / d[:, :, None] / d[:, None, :]
    asym = np.abs(J - np.swapaxes(J, 1, 2)).max(axis=(1, 2), initial=0.0)
    if np.any(asym > 1e-10):
        k = int(np.argmax(asym))
        raise InputError(f"D must be symmetric; D[{k}] differs from its transpose by {asym[k]:.3g} (relative to "
                         f"its diagonal)")
    evals = np.linalg.eigvalsh(0.5 * (J + np.swapaxes(J, 1, 2)))
    bad = evals[:, 0] < -1e-10 * np.maximum(evals[:, -1], 1e-300)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"D must be positive semidefinite (a Delassus matrix); D[{k}] has the eigenvalue "
                         f"{evals[k, 0]:.3g} (Jacobi-scaled)")
