"""``lemke``: Lemke's complementary pivoting method with a lexicographic ratio test.

Solves the standard LCP ``w = M z + q, z >= 0, w >= 0, z^T w = 0`` for any square
``M`` (Cottle, Pang and Stone, *The Linear Complementarity Problem*, 2009, section
4.4): the covering vector ``e`` and an artificial variable ``z0`` make the first
basis feasible, and each pivot brings in the complement of the variable that just
left, until ``z0`` leaves (a solution) or no row bounds the entering column (a
*secondary ray*: reported as failure, never as an answer). The ratio test is
lexicographic in the rows of ``[q, B^-1]``, so no basis repeats and degenerate
problems cannot cycle. For copositive-plus ``M`` (for example positive semidefinite,
symmetric or not) a secondary ray proves that the LCP has no solution; for other
``M`` it may end on a ray although a solution exists, and ``enumerate`` can be used
for small ``n``. One such class is handled: the LCP of a bimatrix game, ``M = [[0, A],
[B, 0]]`` with positive ``A``, ``B`` and ``q < 0`` (Cottle-Pang-Stone example 4.4.23,
Siconos ``lcp_CPS_3``), where Lemke's method fails at its second pivot whatever its
covering vector; it is solved by the Lemke-Howson method (Lemke and Howson, SIAM J.
Appl. Math. 12, 1964), the same complementary pivoting from a start of its own,
which always ends at a solution for such data. ``solve_lcp`` then solves the answer
again from the data on its support and reports it as inaccurate when an error above
1e-9 in some row's own units remains (payoffs spanning many orders of magnitude). The
pivot tolerance is relative to each entering column.

The box LCP of :func:`frictionwrench.solve_box_lcp` goes through Lemke as well: with
``x = a + S y`` (``y >= 0``: ``x_i = lo_i + s_i`` for a finite lower bound,
``x_i = hi_i - s_i`` for only an upper one, ``x_i = s_i - r_i`` for a free row) and a
multiplier ``t_i >= 0`` for each finite upper bound,

    [ S^T D S   E ] [y]   [ S^T (D a + c) ]        (y, t) >= 0 complementary to
    [ -E^T      0 ] [t] + [ hi - lo       ]        the left-hand side >= 0,

whose matrix has the positive semidefinite symmetric part ``blockdiag(S^T D S, 0)``:
Lemke solves it whenever the box LCP is solvable. It is a cross-check, slower than
``exact`` (size up to ``2 n``, a dense tableau).
"""

import numpy as np

from . import kernels
from .jit import njit
from .backend import BackendOutput, Capabilities

DEFAULT_TOL = 1e-11  #: pivot tolerance of solve_lcp (the box LCP's is in the tolerance table)

SOLVED, MAX_ITER, RAY, LOST = 0, 1, 2, 3
#: message of each status code (index = code)
STATUS_TEXT = ("solved", "iteration limit reached", "secondary ray: no solution found (infeasible LCP)",
               "inaccurate: pivoting lost the digits of this game (componentwise error above 1e-9)")


@njit()
def _ratio_test(T, basis, col, tol):
    """Leaving row for entering column ``col``: the minimum ratio ``rhs_i / T_i,col``
    over ``T_i,col > tol * max_i |T_i,col|``, ``z0``'s row if it ties, else the lexicographic minimum
    of ``B^-1_i / T_i,col`` among the ties; -1 if no row bounds the column."""
    p = T.shape[0]
    rhs = 2 * p + 1
    piv_tol = 0.0  # relative to the column: pivots at its round-off level count as zero
    for i in range(p):
        piv_tol = max(piv_tol, abs(T[i, col]))
    piv_tol *= tol
    theta = np.inf
    for i in range(p):
        if T[i, col] > piv_tol:
            theta = min(theta, T[i, rhs] / T[i, col])
    if theta == np.inf:
        return -1
    tie = 1e-12 * max(1.0, abs(theta))
    r = -1
    for i in range(p):
        d = T[i, col]
        if d <= piv_tol or T[i, rhs] / d > theta + tie:
            continue
        if basis[i] == 2 * p:
            return i
        if r < 0:
            r = i
            continue
        for j in range(p):
            a, b = T[i, j] / d, T[r, j] / T[r, col]
            if abs(a - b) > 1e-14 * max(1.0, abs(a), abs(b)):
                if a < b:
                    r = i
                break
    return r


@njit()
def _lemke(M, q, d, z, wzero, tol, max_iter):
    """Solve one LCP into ``z`` with covering vector ``d > 0``; returns ``(status, pivots)``.

    ``wzero[i]`` is set to 1 where ``w_i`` is nonbasic at the solution (exactly zero).

    Tableau columns: ``w`` (p, identity at start, so they hold ``B^-1``), ``z`` (p),
    ``z0``, right-hand side.
    """
    p = q.size
    T = np.zeros((p, 2 * p + 2))
    basis = np.arange(p)
    for i in range(p):
        T[i, i] = 1.0
        for j in range(p):
            T[i, p + j] = -M[i, j]
        T[i, 2 * p] = -d[i]
        T[i, 2 * p + 1] = q[i]
    z[:] = 0.0
    qscale = 0.0
    for i in range(p):
        qscale = max(qscale, abs(q[i]))
    r = 0
    for i in range(p):
        if q[i] / d[i] < q[r] / d[r]:
            r = i
    if q[r] >= 0.0:
        wzero[:] = 0
        return SOLVED, 0
    entering = 2 * p
    for it in range(max_iter + 1):
        if it > 0:
            r = _ratio_test(T, basis, entering, tol)
            if r < 0:
                return RAY, it
        leaving = _pivot(T, basis, r, entering)
        if leaving == 2 * p:
            _read_solution(T, basis, 1e-14 * qscale, z, wzero)
            return SOLVED, it + 1
        entering = leaving + p if leaving < p else leaving - p
    return MAX_ITER, max_iter


@njit()
def _pivot(T, basis, r, col):
    """Pivot the tableau on row ``r``, column ``col``; returns the variable that left."""
    piv = T[r, col]
    for j in range(T.shape[1]):
        T[r, j] /= piv
    for i in range(T.shape[0]):
        if i != r and T[i, col] != 0.0:
            f = T[i, col]
            for j in range(T.shape[1]):
                T[i, j] -= f * T[r, j]
    leaving = basis[r]
    basis[r] = col
    return leaving


@njit()
def _read_solution(T, basis, zero, z, wzero):
    """``z`` from the basic ``z`` variables (values below ``zero``, round-off of a degenerate
    zero, set to 0); ``wzero[i] = 1`` where ``w_i`` is nonbasic."""
    p = T.shape[0]
    z[:] = 0.0
    wzero[:] = 1
    for i in range(p):
        if basis[i] < p:
            wzero[basis[i]] = 0
        if p <= basis[i] < 2 * p:
            z[basis[i] - p] = T[i, 2 * p + 1] if T[i, 2 * p + 1] > zero else 0.0


@njit()
def _restoring_row(T, col, first, stop):
    """Row of ``first:stop`` (all with right-hand side -1) whose pivot on ``col`` makes the
    block feasible: the largest ``rhs_i / T_i,col``, i.e. the smallest ``-T_i,col``; the last
    one among ties, which keeps the tableau lexicographically feasible. -1 if a ``T_i,col``
    is not negative (the start needs positive blocks)."""
    r = -1
    for i in range(first, stop):
        if not T[i, col] < 0.0:
            return -1
        if r < 0 or -T[i, col] <= -T[r, col]:
            r = i
    return r


@njit()
def _lemke_howson(M, q, m, z, tol, max_iter):
    """The LCP of a bimatrix game, ``M = [[0, A], [B, 0]]`` (``A`` m x (p-m), ``B`` (p-m) x m,
    both positive) and ``q < 0``, by the Lemke-Howson method with missing label 0; returns
    ``(status, pivots)``.

    Rows are scaled by ``1 / -q_i`` (``q = -e``) and ``M`` by ``1 / s`` with ``s`` its largest
    scaled entry (``z`` scales by ``s``), so the tableau and its tolerances do not depend on the
    units of the payoffs. ``z_0`` enters on the row of the second
    block that makes the block feasible, the complement of the leaving variable enters on the
    first block likewise, and then complementary pivoting (lexicographic ratio test) goes on
    until ``z_0`` or ``w_0`` leaves: every pair is then complementary.
    """
    p = q.size
    T = np.zeros((p, 2 * p + 2))
    basis = np.arange(p)
    s = 0.0
    for i in range(p):
        for j in range(p):
            s = max(s, abs(M[i, j] / q[i]))
    for i in range(p):
        T[i, i] = 1.0
        for j in range(p):
            T[i, p + j] = M[i, j] / q[i] / s
        T[i, 2 * p + 1] = -1.0
    wzero = np.empty(p, dtype=np.int8)
    r = _restoring_row(T, p, m, p)
    if r < 0:
        return RAY, 0
    _pivot(T, basis, r, p)  # w_r leaves: its complement z_r enters next
    entering = r + p
    r = _restoring_row(T, entering, 0, m)
    if r < 0:
        return RAY, 1
    leaving = _pivot(T, basis, r, entering)
    for it in range(2, max_iter + 1):
        if leaving == 0 or leaving == p:  # the pair of label 0 has one basic variable left
            _read_solution(T, basis, 1e-14, z, wzero)
            z /= s
            return SOLVED, it
        entering = leaving + p if leaving < p else leaving - p
        r = _ratio_test(T, basis, entering, tol)
        if r < 0:
            return RAY, it
        leaving = _pivot(T, basis, r, entering)
    return MAX_ITER, max_iter


def solve_lcp_batch(M, q, game, tol, max_iter):
    """Lemke on N LCPs: ``M`` (G, p, p) shared by consecutive blocks of N / G, ``q`` (N, p).

    ``game[g] = m > 0`` marks ``M[g]`` as the LCP matrix of a bimatrix game (see
    :func:`bimatrix_split`): its problems with ``q < 0`` are solved by Lemke-Howson. Returns
    ``(z, status, pivots, used Lemke-Howson)``. Compiled (large batches on threads), or interpreted
    for a process's first small batches (:func:`.kernels.call_range`).
    """
    N, p = q.shape
    z, status = np.empty((N, p)), np.empty(N, dtype=np.int8)
    pivots, howson = np.empty(N, dtype=np.int32), np.zeros(N, dtype=np.bool_)
    kernels.call_range(_solve_lcp_range, N * (p + 2) ** 2, N, (M, q, game, tol, max_iter),
                         (z, status, pivots, howson))
    return z, status, pivots, howson


def _example():
    """Tiny arguments of :func:`_solve_lcp_range`, with the types of the real calls (those of
    :func:`solve_lcp_batch` from :mod:`.mixed`; :func:`.jit.ahead`)."""
    p = 2
    return (np.eye(p)[None], np.ones((1, p)), np.zeros(1, dtype=np.int64), 1e-11, 10, 0, 1, np.empty((1, p)),
            np.empty(1, dtype=np.int8), np.empty(1, dtype=np.int32), np.zeros(1, dtype=np.bool_))


@njit(nogil=True, example=_example)
def _solve_lcp_range(M, q, game, tol, max_iter, start, stop, z, status, pivots, howson):
    """Problems ``start:stop`` of :func:`solve_lcp_batch`, into its outputs."""
    N, p = q.shape
    g = N // M.shape[0]
    d = np.ones(p)
    wzero = np.empty(p, dtype=np.int8)
    for k in range(start, stop):
        m = game[k // g]
        howson[k] = m > 0 and np.all(q[k] < 0.0)
        if howson[k]:
            status[k], pivots[k] = _lemke_howson(M[k // g], q[k], m, z[k], tol, max_iter)
        else:
            status[k], pivots[k] = _lemke(M[k // g], q[k], d, z[k], wzero, tol, max_iter)
        if status[k] != SOLVED:
            z[k, :] = np.nan


def bimatrix_split(M):
    """Per matrix of the stack ``M`` (G, p, p): ``m`` if ``M = [[0, A], [B, 0]]`` with square
    zero blocks of sizes ``m`` and ``p - m`` and positive ``A``, ``B`` (the LCP of a bimatrix
    game, Cottle-Pang-Stone 2009 section 1.2), else 0."""
    out = np.zeros(M.shape[0], dtype=np.int64)
    for m in range(1, M.shape[1]):
        game = ((M[:, :m, :m] == 0).all(axis=(1, 2)) & (M[:, m:, m:] == 0).all(axis=(1, 2))
                & (M[:, :m, m:] > 0).all(axis=(1, 2)) & (M[:, m:, :m] > 0).all(axis=(1, 2)))
        out[game] = m
    return out


def solve_box_batch(D, c, lo, hi, tol, max_iter):
    """The box LCPs of a batch (grouping as in the exact kernel) through the standard LCP
    of the module docstring: ``(x, status, pivots)``; compiled, or interpreted for a process's
    first small batches (:func:`.kernels.call`)."""
    N, n = c.shape
    return kernels.call(_solve_box_batch, N * (2 * n + 2) ** 2, D, c, lo, hi, tol, max_iter)


@njit()
def _solve_box_batch(D, c, lo, hi, tol, max_iter):
    N, n = c.shape
    gd, gb = N // D.shape[0], N // lo.shape[0]
    x = np.empty((N, n))
    status = np.empty(N, dtype=np.int8)
    pivots = np.empty(N, dtype=np.int32)
    row = np.empty(2 * n, dtype=np.int64)    # original row of each y variable
    sign = np.empty(2 * n)                   # x_row = a_row + sign * y
    t_of = np.empty(2 * n, dtype=np.int64)   # index of the t multiplier of y (or -1)
    a = np.empty(n)
    for k in range(N):
        Dk, lok, hik = D[k // gd], lo[k // gb], hi[k // gb]
        P = 0
        T = 0
        for i in range(n):
            if lok[i] > -np.inf:
                a[i] = lok[i]
                row[P], sign[P], t_of[P] = i, 1.0, -1
                if hik[i] < np.inf:
                    t_of[P] = T
                    T += 1
                P += 1
            elif hik[i] < np.inf:
                a[i] = hik[i]
                row[P], sign[P], t_of[P] = i, -1.0, -1
                P += 1
            else:
                a[i] = 0.0
                row[P], sign[P], t_of[P] = i, 1.0, -1
                row[P + 1], sign[P + 1], t_of[P + 1] = i, -1.0, -1
                P += 2
        p = P + T
        Mk = np.zeros((p, p))
        qk = np.empty(p)
        for u in range(P):
            i = row[u]
            t = c[k, i]
            for j in range(n):
                t += Dk[i, j] * a[j]
            qk[u] = sign[u] * t
            for v in range(P):
                Mk[u, v] = sign[u] * sign[v] * Dk[i, row[v]]
            if t_of[u] >= 0:
                Mk[u, P + t_of[u]] = 1.0
                Mk[P + t_of[u], u] = -1.0
                qk[P + t_of[u]] = hik[i] - lok[i]
        y = np.empty(p)
        wzero = np.zeros(p, dtype=np.int8)
        status[k], pivots[k] = _lemke(Mk, qk, np.ones(p), y, wzero, tol, max_iter)
        for i in range(n):
            x[k, i] = a[i]
        for u in range(P):
            x[k, row[u]] += sign[u] * y[u]
            if t_of[u] >= 0 and wzero[P + t_of[u]]:  # hi - x nonbasic: exactly at hi
                x[k, row[u]] = hik[row[u]]
        for i in range(n):  # y >= 0 and s <= hi - lo hold up to round-off; no answer on failure
            x[k, i] = min(max(x[k, i], lok[i]), hik[i]) if status[k] == SOLVED else np.nan
    return x, status, pivots


def max_pivots(p, max_iter):
    """The pivot limit for an LCP of size ``p``: ``max_iter``, by default ``50 p + 1000``."""
    return 50 * p + 1000 if max_iter is None else int(max_iter)


class Lemke:
    """The ``lemke`` backend: box LCPs of any square ``D`` through the standard LCP of the
    module docstring (given equilibrated, see :mod:`.scaling`)."""

    capabilities = Capabilities(symmetric_only=False, pivoting=True)
    options = {"tol": None, "max_iter": None}

    def __init__(self, name="lemke"):
        self.name = name

    def solve(self, D, c, lo, hi, tol=1e-11, max_iter=None):
        """``tol``: relative pivot tolerance; ``max_iter`` (pivots) defaults to ``100 n + 1000``."""
        x, code, pivots = solve_box_batch(D, c, lo, hi, float(tol), max_pivots(2 * c.shape[1], max_iter))
        return BackendOutput(x, code, STATUS_TEXT, {"iterations": pivots})

    def solve_lcp(self, M, q, tol=DEFAULT_TOL, max_iter=None):
        """The standard LCPs ``(M, q)`` (batch arrays, :func:`solve_lcp_batch`): ``(z, code, messages,
        info)``; an answer of Lemke-Howson is solved again on its support (:func:`_resolve_support`)
        and lost where an error above 1e-9 in some row's own units remains."""
        z, code, pivots, howson = solve_lcp_batch(M, q, bimatrix_split(M), float(tol), max_pivots(q.shape[1], max_iter))
        for k in np.flatnonzero(howson & (code == SOLVED)):
            z[k], err = _resolve_support(M[k * M.shape[0] // len(q)], q[k], z[k])
            if err > 1e-9:
                code[k], z[k] = LOST, np.nan
        return z, code, STATUS_TEXT, {"iterations": pivots, "lemke_howson": howson}


def _componentwise_error(M, q, z):
    """``max_i |min(z_i, w_i)| / (|q_i| + sum_j |M_ij z_j|)``: the error of each row in its own units."""
    w = M @ z + q
    return np.max(np.abs(np.minimum(z, w)) / (np.abs(q) + np.abs(M) @ np.abs(z)))


def _resolve_support(M, q, z):
    """``z`` solved again from the data on its support ``S`` (``M_SS z_S = -q_S``): pivoting on
    games whose payoffs span many orders of magnitude loses digits that one solve restores.
    Returns the answer with the smaller componentwise error, and that error."""
    err = _componentwise_error(M, q, z)
    S = z > 0
    try:
        zS = np.linalg.solve(M[np.ix_(S, S)], -q[S])
    except np.linalg.LinAlgError:
        return z, err
    new = np.zeros_like(z)
    new[S] = zS
    new_err = _componentwise_error(M, q, new) if zS.min() > 0 else np.inf
    return (new, new_err) if new_err < err else (z, err)


def make(name="lemke"):
    return Lemke(name)
