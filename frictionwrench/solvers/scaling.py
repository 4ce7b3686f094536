"""Symmetry test, row symmetrization and equilibration of box LCPs.

The solutions of a box LCP do not change when a row of ``(D, c)`` is multiplied by a
positive number, nor when ``D`` is scaled symmetrically, ``D -> S D S``, with ``c -> S c``,
the bounds divided by ``S`` and ``lam = S lam~``. Backends with absolute tolerances or
thresholds in the units of the data (every QP solver, ``lemke``, ``enumerate``) are
given the problem equilibrated: ``S`` makes the diagonal of ``D`` one and a factor per
problem makes ``max |c|`` one. Every factor is a power of 2, so the scaling and its
inverse are exact: the answer is mapped back without a rounding error.
"""

import numpy as np

SYMMETRY_TOL = 1e-10  #: |D_ij - D_ji| allowed, relative to sqrt(|D_ii D_jj|) (round-off of a computed D)


def pow2(x):
    """The power of 2 nearest to each positive ``x`` (1 where ``x`` is 0 or not finite)."""
    x = np.asarray(x, dtype=float)
    ok = np.isfinite(x) & (x > 0)
    e = np.round(np.log2(np.where(ok, x, 1.0))).astype(int)
    return np.where(ok, np.ldexp(1.0, e), 1.0)


def asymmetric(D):
    """Per matrix of the stack ``D`` (M, n, n): True where it is not symmetric beyond round-off."""
    d = np.sqrt(np.abs(np.einsum("kii->ki", D)))
    scale = np.maximum(d[:, :, None] * d[:, None, :], 1e-3 * np.abs(D).max(axis=(1, 2), initial=0.0)[:, None, None])
    return np.any(np.abs(D - np.swapaxes(D, 1, 2)) > SYMMETRY_TOL * scale, axis=(1, 2))


def sparse_asymmetric(M):
    """:func:`asymmetric` of one scipy sparse matrix."""
    import scipy.sparse as sp

    C = sp.coo_matrix(M - M.T)
    d = np.sqrt(np.abs(M.diagonal()))
    scale = np.maximum(d[C.row] * d[C.col], 1e-3 * abs(M).max())
    return bool(np.any(np.abs(C.data) > SYMMETRY_TOL * scale))


def row_symmetrizer(M):
    """Positive ``r`` with ``M / r[:, None]`` symmetric (``M`` a symmetric matrix with scaled rows),
    or None when there is none. ``M`` dense (n, n) or scipy sparse: ``log r_i - log r_j =
    log(M_ij / M_ji)`` over the off-diagonal nonzeros, solved in the least-squares sense."""
    import scipy.sparse as sp            # (imported here: ``import frictionwrench`` does without it)
    import scipy.sparse.linalg as spla

    C = sp.coo_matrix(M)
    off = (C.row != C.col) & (C.data != 0)
    i, j, a = C.row[off], C.col[off], C.data[off]
    T = sp.csr_matrix((a, (j, i)), shape=M.shape)          # entry (i, j) of T is M_ji
    t = np.asarray(T[i, j]).ravel()
    if np.any(t == 0) or np.any(a * t < 0):                # not the pattern or signs of a scaled symmetric M
        return None
    n = M.shape[0]
    if a.size:
        upper = i < j
        rows = np.arange(upper.sum())
        E = sp.csr_matrix((np.r_[np.ones(rows.size), -np.ones(rows.size)], (np.r_[rows, rows],
                          np.r_[i[upper], j[upper]])), shape=(rows.size, n))
        u = spla.lsqr(E, np.log(a[upper] / t[upper]), atol=1e-15, btol=1e-15)[0]
    else:
        u = np.zeros(n)
    r = np.exp(u - u.max())
    if sp.issparse(M):
        return None if sparse_asymmetric(sp.diags(1.0 / r) @ M) else r
    return None if asymmetric((M / r[:, None])[None])[0] else r


class Equilibrated:
    """A batch ``(D, c, lo, hi)`` scaled as in the module docstring: ``D~ = S D S`` (per
    matrix), ``c~ = S c / sigma``, bounds ``/ (S sigma)`` (per problem), ``lam = S sigma lam~``."""

    def __init__(self, D, c, lo, hi, lcp=False):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # overflow: not solved, by the check
            self._scale(D, c, lo, hi)
            if lcp:
                self._per_row()

    def _per_row(self):
        """For LCP methods, which need no symmetry: each variable scaled by its finite box
        (``|lam~_i| <= 1``) and each row to a unit diagonal (``D`` becomes per problem)."""
        N = self.c.shape[0]
        box = np.maximum(np.where(np.isfinite(self.lo), np.abs(self.lo), 0), np.where(np.isfinite(self.hi),
                                                                                   np.abs(self.hi), 0))
        b = pow2(np.where(box > 0, box, 1.0))
        D = np.repeat(self.D, N // self.D.shape[0], axis=0) * b[:, None, :]
        diag = np.abs(np.einsum("kii->ki", D))
        r = pow2(1.0 / np.where(diag > 0, diag, 1.0))
        self.D = r[:, :, None] * D
        self.c = r * self.c
        self.lo, self.hi = self.lo / b, self.hi / b
        self.lam_scale = self.lam_scale * b
        self.w_scale = self.w_scale / r

    def _scale(self, D, c, lo, hi):
        N = c.shape[0]
        gd, gb = N // D.shape[0], N // lo.shape[0]
        diag = np.abs(np.einsum("kii->ki", D))
        s = pow2(1.0 / np.sqrt(np.where(diag > 0, diag, 1.0)))
        self.D = s[:, :, None] * D * s[:, None, :]
        sk = np.repeat(s, gd, axis=0)
        cs = c * sk
        sigma = pow2(np.abs(cs).max(axis=1, initial=0.0))
        self.lam_scale = sk * sigma[:, None]
        self.c = cs / sigma[:, None]
        self.w_scale = sigma[:, None] / sk
        self.lo = np.repeat(lo, gb, axis=0) / self.lam_scale
        self.hi = np.repeat(hi, gb, axis=0) / self.lam_scale

    def lam(self, lam_t):
        """``lam = S sigma lam~``."""
        return lam_t * self.lam_scale

    def w(self, w_t):
        """``w = D lam + c = sigma w~ / S``."""
        return w_t * self.w_scale
