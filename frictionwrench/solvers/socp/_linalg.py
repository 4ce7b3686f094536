"""Dense linear algebra of the cone-program kernel: Cholesky factors with a relative pivot test,
triangular solves, and the pseudo-inverse of a free block in its Jacobi metric.

A free block ``D_FF`` is factored in its Jacobi-scaled form ``A = J D_FF J`` (``J = diag(jw)^-1/2``,
unit diagonal): by Cholesky when every pivot is above ``PIVOT_TOL`` and the condition bound
``m ||L^-1||_F^2`` (at most ``m^2`` times the condition number) is below ``COND_MAX``, otherwise by
an eigendecomposition whose eigenvalues below ``EIG_CUT`` times the largest count as zero (the rows
are dependent: ``lam`` is not unique along those directions, ``w`` is). :func:`apply_pinv` applies
``J A^+ J``: the solution of least Jacobi norm ``sum_i jw_i x_i^2`` of a consistent system.
"""

from pathlib import Path

import numpy as np

from ..jit import njit

#: the files of the compiled cone-program kernel: a change in any compiles them again
SOURCES = tuple(sorted(Path(__file__).parent.glob("_*.py")))


def kernel(**options):
    """``njit`` for the cone-program kernel: numpy's float semantics (no exception on a division by
    zero), cached as long as none of its files (``SOURCES``) changes."""
    return njit(depends=SOURCES, error_model="numpy", fastmath={"reassoc", "contract"}, **options)

EPS = 2.220446049250313e-16
PIVOT_TOL = 1e-13  #: Cholesky pivot, relative to its own diagonal, below which a block is singular
COND_MAX = 1e10  #: condition bound of a Cholesky factor above which the eigendecomposition is used
EIG_CUT = 1e-13  #: eigenvalue of a Jacobi-scaled block, relative to the largest, counted as zero
NEG_TOL = 1e-10  #: eigenvalue below -NEG_TOL times the largest: the matrix is not PSD
CHOLESKY, EIGEN = 1, 2


@kernel()
def chol(A, m, L):
    """Lower Cholesky factor of ``A[:m, :m]`` into ``L``; False where a pivot is not above
    ``PIVOT_TOL`` times its own diagonal."""
    for j in range(m):
        ajj = A[j, j]
        s = ajj
        for q in range(j):
            s -= L[j, q] * L[j, q]
        if not (ajj > 0.0 and s > PIVOT_TOL * ajj):
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, m):
            t = A[i, j]
            for q in range(j):
                t -= L[i, q] * L[j, q]
            L[i, j] = t / d
    return True


@kernel()
def forward(L, m, b, first):
    """``b[:m] <- L^-1 b[:m]`` for ``b`` zero above row ``first``."""
    for i in range(first, m):
        t = b[i]
        for q in range(first, i):
            t -= L[i, q] * b[q]
        b[i] = t / L[i, i]


@kernel()
def backward(L, m, b):
    """``b[:m] <- L^-T b[:m]``."""
    for i in range(m - 1, -1, -1):
        t = b[i]
        for q in range(i + 1, m):
            t -= L[q, i] * b[q]
        b[i] = t / L[i, i]


@kernel()
def gram(Z, q, m, G):
    """``G[:m, :m] <- Z[:q, :m]^T Z[:q, :m]``; returns its largest diagonal entry."""
    top = 0.0
    for c in range(m):
        for e in range(c + 1):
            s = 0.0
            for a in range(q):
                s += Z[a, c] * Z[a, e]
            G[c, e] = s
            G[e, c] = s
        top = max(top, G[c, c])
    return top


@kernel()
def condition_bound(L, m, u):
    """``m ||L^-1||_F^2``: for a unit-diagonal ``A = L L^T``, ``m trace(A^-1)``, an upper bound of
    its condition number (at most ``m^2`` times it); ``u`` scratch of length ``m``."""
    total = 0.0
    for a in range(m):
        for k in range(m):
            u[k] = 0.0
        u[a] = 1.0
        forward(L, m, u, a)
        for k in range(a, m):
            total += u[k] * u[k]
    return m * total


@kernel()
def factor_free(Dp, jw, F, mF, eps, A, V, ivals, u):
    """Factor the Jacobi-scaled free block ``A = J Dp[F, F] J + eps I`` (see the module docstring) into
    ``V`` (the Cholesky factor, or the eigenvectors with ``ivals`` the reciprocal eigenvalues kept,
    0 for those cut; ``eps > 0`` always Cholesky). Returns ``(kind, condition, ok)``: ``kind``
    CHOLESKY or EIGEN (0 when ``mF = 0``), the condition number on the range (a bound for Cholesky),
    ``ok`` False where the block is not positive semidefinite."""
    if mF == 0:
        return 0, 1.0, True
    for a in range(mF):
        ia = F[a]
        for b in range(mF):
            A[a, b] = Dp[ia, F[b]] / np.sqrt(jw[ia] * jw[F[b]])
        A[a, a] += eps
    if chol(A, mF, V):
        cond = condition_bound(V, mF, u)
        if cond <= COND_MAX or eps > 0.0:
            return CHOLESKY, cond, True
    elif eps > 0.0:
        return CHOLESKY, np.inf, False
    evals, evecs = np.linalg.eigh(A[:mF, :mF].copy())
    top = max(evals[mF - 1], 0.0)
    if evals[0] < -NEG_TOL * top or top == 0.0 and evals[0] < 0.0:
        return EIGEN, np.inf, False
    low = np.inf
    for k in range(mF):
        ivals[k] = 1.0 / evals[k] if evals[k] > EIG_CUT * top else 0.0
        if ivals[k] > 0.0:
            low = min(low, evals[k])
        for a in range(mF):
            V[a, k] = evecs[a, k]
    return EIGEN, top / low if low < np.inf else 1.0, True


@kernel()
def apply_pinv(kind, V, ivals, jw, F, mF, v, t):
    """``v[:mF] <- J A^+ J v[:mF]`` with the factors of :func:`factor_free`; ``t`` scratch."""
    for a in range(mF):
        v[a] /= np.sqrt(jw[F[a]])
    if kind == CHOLESKY:
        forward(V, mF, v, 0)
        backward(V, mF, v)
    else:
        for k in range(mF):
            s = 0.0
            for a in range(mF):
                s += V[a, k] * v[a]
            t[k] = s * ivals[k]
        for a in range(mF):
            s = 0.0
            for k in range(mF):
                s += V[a, k] * t[k]
            v[a] = s
    for a in range(mF):
        v[a] /= np.sqrt(jw[F[a]])


@kernel()
def null_part(kind, V, ivals, jw, F, mF, r, scale):
    """Largest component of ``J r[:mF]`` along the cut eigenvectors of the free block, relative to
    ``J scale[:mF]`` (the rows' terms): above round-off the system ``Dp[F, F] x = r`` has no
    solution (0 for a Cholesky factor)."""
    if kind != EIGEN:
        return 0.0
    worst = 0.0
    size = 0.0
    for a in range(mF):
        size = max(size, scale[a] / np.sqrt(jw[F[a]]))
    for k in range(mF):
        if ivals[k] == 0.0:
            s = 0.0
            for a in range(mF):
                s += V[a, k] * r[a] / np.sqrt(jw[F[a]])
            worst = max(worst, abs(s))
    return worst / size if size > 0.0 else (np.inf if worst > 0.0 else 0.0)
