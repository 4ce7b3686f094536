"""Box rows and 2-D Coulomb cone rows in one complementarity problem (docs/model.md section 9).

``w = D lambda + c`` with two kinds of rows:

* box rows ``i``: ``lo_i <= lambda_i <= hi_i`` (bounds 0, finite or infinite), ``w_i >= 0`` at
  ``lo_i``, ``w_i <= 0`` at ``hi_i``, ``w_i = 0`` strictly inside (the box LCP of
  :func:`frictionwrench.solve_box_lcp`);
* cone pairs ``(n_j, t_j)`` with ``mu_j > 0``: ``0 <= lambda_n _|_ w_n >= 0``,
  ``|lambda_t| <= mu lambda_n``, ``lambda_t = +mu lambda_n`` only if ``w_t <= 0``,
  ``lambda_t = -mu lambda_n`` only if ``w_t >= 0``, ``w_t = 0`` strictly inside.

One standard LCP holds both (:func:`lcp_of`): box rows as in :mod:`.lemke` (``lambda = lo + y``
with a multiplier ``s >= 0 _|_ hi - lo - y >= 0`` for a finite upper bound, ``lambda = hi - y``
for only an upper one, ``lambda = y_+ - y_-`` for a free row), cone pairs as in
:mod:`.fc2d.lemke` (``lambda_t = b_+ - b_-`` and a sliding multiplier ``l``). Lemke's method
solves it; the answer is then solved again exactly on its pattern (each box row at ``lo``, at
``hi`` or inside; each cone separated, stick, slide+ or slide-: one linear system), and checked
by the row-wise residual :func:`mixed_residual` (each row against its own terms, at any ``mu``).
Where Lemke ends on a ray or the residual stays above ``tol``, every pattern of a small problem is
tried (``enumerate``), so no problem is given up while one of its patterns solves it; otherwise
the failure is reported with the residual.
"""

import itertools

import numpy as np

from ..errors import InputError
from . import lemke as _lemke
from .cone import coulomb_box
from .result import rows_relative

#: pattern codes of a box row (cone rows use the codes of :mod:`.fc2d._core`: 0 separated,
#: 1 stick, 2 slide+, 3 slide-)
INSIDE, AT_LO, AT_HI = 0, 1, 2
#: largest number of patterns the enumeration fallback tries per problem
MAX_PATTERNS = 1 << 14


def _box_rows(n, normal, tangent):
    box = np.ones(n, dtype=bool)
    box[normal] = box[tangent] = False
    return np.flatnonzero(box)


def lcp_of(D, c, lo, hi, normal, tangent, mu):
    """The standard LCP ``v = M z + q`` of the mixed problem and the map ``lambda = a + E z``.

    ``D`` (G, n, n), ``c`` (N, n) with G dividing N, ``lo``, ``hi`` (G, n) whose finite entries
    lie at the same rows in every problem. Returns ``M`` (G, p, p), ``q`` (N, p), ``a`` (G, n),
    ``E`` (n, p).
    """
    G, n = lo.shape
    box = _box_rows(n, normal, tangent)
    fin_lo, fin_hi = np.isfinite(lo[0]), np.isfinite(hi[0])
    if np.any(np.isfinite(lo[:, box]) != fin_lo[box]) or np.any(np.isfinite(hi[:, box]) != fin_hi[box]):
        raise InputError("the problems of one batch must have finite bounds at the same rows (one LCP layout)")
    cols, signs, uppers = [], [], []       # force variables: row of lambda, sign; finite-upper y's
    for i in box:
        if fin_lo[i]:
            cols.append(i), signs.append(1.0)
            if fin_hi[i]:
                uppers.append(len(cols) - 1)
        elif fin_hi[i]:
            cols.append(i), signs.append(-1.0)
        else:
            cols += [i, i]
            signs += [1.0, -1.0]
    first_cone = len(cols)
    for j_n, j_t in zip(normal, tangent):
        cols += [j_n, j_t, j_t]
        signs += [1.0, 1.0, -1.0]
    P, T, L = len(cols), len(uppers), len(normal)
    p = P + T + L
    E = np.zeros((n, p))
    E[cols, np.arange(P)] = signs
    a = np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi, 0.0))
    a[:, normal] = a[:, tangent] = 0.0
    M = np.zeros((G, p, p))
    M[:, :P, :P] = E[:, :P].T @ D @ E[:, :P]
    for k, u in enumerate(uppers):          # y_u + ... : s_k >= 0 _|_ hi - lo - y_u >= 0
        M[:, u, P + k] = 1.0
        M[:, P + k, u] = -1.0
    for j in range(L):                      # l_j >= 0 _|_ mu r_n - b_+ - b_- >= 0
        r_n, b_p, b_m = first_cone + 3 * j, first_cone + 3 * j + 1, first_cone + 3 * j + 2
        M[:, b_p, P + T + j] = M[:, b_m, P + T + j] = 1.0
        M[:, P + T + j, r_n] = mu[j]
        M[:, P + T + j, b_p] = M[:, P + T + j, b_m] = -1.0
    N = c.shape[0]
    g = N // G
    Da = np.repeat(np.einsum("gij,gj->gi", D, a), g, axis=0)
    q = np.zeros((N, p))
    q[:, :P] = (Da + c) @ E[:, :P]
    if T:
        rows = [cols[u] for u in uppers]
        q[:, P:P + T] = np.repeat(hi[:, rows] - lo[:, rows], g, axis=0)
    return M, q, a, E


def mixed_residual(D, c, lo, hi, normal, tangent, mu, lam):
    """``(lam, residual)``: ``lam`` (N, n) put into the feasible set and its row-wise relative
    residual (N,) (:func:`.cone.coulomb_box`: each row against its own terms, invariant under any
    positive scaling of a row and under the units of a contact, at any ``mu``; 0 exactly at the
    solutions, ``inf`` where ``lam`` is not finite). ``D``, ``lo``, ``hi`` (G, n...) are shared by
    consecutive blocks of N / G problems."""
    N, n = lam.shape
    G = D.shape[0]
    g = N // G
    finite = np.all(np.isfinite(lam), axis=1)
    lam, lo_k, hi_k = coulomb_box(np.where(finite[:, None], lam, 0.0), np.repeat(lo, g, axis=0),
                                  np.repeat(hi, g, axis=0), normal, tangent, mu)
    L = lam.reshape(G, g, n)
    with np.errstate(over="ignore", invalid="ignore"):
        w = np.einsum("kij,ksj->ksi", D, L).reshape(N, n) + c
        terms = np.einsum("kij,ksj->ksi", np.abs(D), np.abs(L)).reshape(N, n) + np.abs(c)
    diag = np.repeat(np.diagonal(D, axis1=1, axis2=2), g, axis=0)
    rel = rows_relative(w, terms, diag, lam, lo_k, hi_k).max(axis=1, initial=0.0)
    return np.where(finite[:, None], lam, np.nan), np.where(finite & np.isfinite(rel), rel, np.inf)


def identify(D, c, lo, hi, normal, tangent, mu, lam):
    """The pattern ``(box codes (N, n_box), cone codes (N, n_cones))`` an approximate ``lam`` points to
    (each side of a complementarity compared in acceleration units through ``D_ii``)."""
    N, n = lam.shape
    g = N // D.shape[0]
    Dk = np.repeat(D, g, axis=0)
    w = np.einsum("nij,nj->ni", Dk, lam) + c
    diag = np.abs(np.diagonal(Dk, axis1=1, axis2=2)) + 1e-300
    box = _box_rows(n, normal, tangent)
    lo_, hi_ = np.repeat(lo, g, axis=0)[:, box], np.repeat(hi, g, axis=0)[:, box]
    x, wb, db = lam[:, box], w[:, box], diag[:, box]
    codes_b = np.where(np.isfinite(lo_) & ((x - lo_) * db <= wb), AT_LO,
                       np.where(np.isfinite(hi_) & ((hi_ - x) * db <= -wb), AT_HI, INSIDE))
    rn, rt, wn, wt = lam[:, normal], lam[:, tangent], w[:, normal], w[:, tangent]
    dn, dt = diag[:, normal], diag[:, tangent]
    slide_dir = np.where(wt != 0, -wt, rt)
    codes_c = np.where(slide_dir >= 0, 2, 3)
    codes_c = np.where((mu * rn - np.abs(rt)) * dt > np.abs(wt), 1, codes_c)
    codes_c = np.where(rn * dn <= wn, 0, codes_c)
    return codes_b.astype(np.int8), codes_c.astype(np.int8)


def refined_solve(A, b, steps=2):
    """``x`` with ``A x = b`` (batched), with ``steps`` of iterative refinement: LU alone leaves each
    row an error of round-off in the size of the whole system, which the row-wise acceptance sees
    in a row whose own terms are small (a contact whose forces are 1e-8 of its neighbours')."""
    x = np.linalg.solve(A, b[..., None])
    for _ in range(steps):
        x += np.linalg.solve(A, b[..., None] - A @ x)
    return x[..., 0]


def solve_patterns(D, c, lo, hi, normal, tangent, mu, codes_b, codes_c):
    """``lambda`` (N, n) of each problem's pattern (one linear system each, exact rows made exact);
    NaN where the system is singular (the answer of a nearly singular one is left to the natural-map
    check). ``D``, ``lo``, ``hi`` broadcast against the N patterns."""
    N = codes_b.shape[0]
    n = c.shape[-1]
    D = np.broadcast_to(D, (N, n, n))
    c, lo, hi = (np.broadcast_to(v, (N, n)) for v in (c, lo, hi))
    box = _box_rows(n, normal, tangent)
    eye = np.eye(n)
    A = D.copy()
    b = -np.array(c, dtype=float)
    for k, i in enumerate(box):
        at = codes_b[:, k] != INSIDE
        A[at, i] = eye[i]
        b[at, i] = np.where(codes_b[at, k] == AT_LO, lo[at, i], hi[at, i])
    for j, (i_n, i_t) in enumerate(zip(normal, tangent)):
        code = codes_c[:, j]
        sep, slide = code == 0, code >= 2
        A[sep, i_n], A[sep, i_t] = eye[i_n], eye[i_t]
        b[sep, i_n] = b[sep, i_t] = 0.0
        sign = np.where(code == 2, 1.0, -1.0)[slide]
        A[slide, i_t] = eye[i_t] - sign[:, None] * mu[j] * eye[i_n]
        b[slide, i_t] = 0.0
    lam = np.full((N, n), np.nan)
    try:        # (a nearly singular pattern's answer fails the row-wise check of the callers)
        lam[:] = refined_solve(A, b)
    except np.linalg.LinAlgError:   # some pattern exactly singular: solve the others
        ok = np.linalg.cond(A) < 1e13
        if ok.any():
            lam[ok] = refined_solve(A[ok], b[ok])
    for k, i in enumerate(box):                           # exact rows: bounds, separation, sliding
        lam[:, i] = np.where(codes_b[:, k] == AT_LO, lo[:, i], np.where(codes_b[:, k] == AT_HI, hi[:, i], lam[:, i]))
    for j, (i_n, i_t) in enumerate(zip(normal, tangent)):
        code = codes_c[:, j]
        lam[code == 0, i_n] = 0.0
        lam[:, i_t] = np.where(code == 0, 0.0, np.where(code == 2, mu[j] * lam[:, i_n],
                                                        np.where(code == 3, -mu[j] * lam[:, i_n], lam[:, i_t])))
    return lam


def _enumerate_one(D, c, lo, hi, normal, tangent, mu, tol):
    """Every pattern of one problem: the solution of smallest norm, its residual and the number of
    distinct solutions (``(None, inf, 0)`` without a solution, ``(None, inf, -patterns)`` where
    there are too many patterns)."""
    n = c.size
    box = _box_rows(n, normal, tangent)
    choices = [[INSIDE] + ([AT_LO] if np.isfinite(lo[i]) else []) + ([AT_HI] if np.isfinite(hi[i]) else [])
               for i in box]
    count = int(np.prod([len(ch) for ch in choices])) * 4 ** len(normal)
    if count > MAX_PATTERNS:
        return None, np.inf, -count
    pats = np.array(list(itertools.product(*choices, *[range(4)] * len(normal))), dtype=np.int8).reshape(count, -1)
    lam = solve_patterns(D, c, lo, hi, normal, tangent, mu, pats[:, :box.size], pats[:, box.size:])
    lam, res = mixed_residual(D[None], np.broadcast_to(c, (count, n)), lo[None], hi[None], normal, tangent, mu, lam)
    good = res <= tol
    if not good.any():
        return None, np.inf, 0
    lam, res = lam[good], res[good]
    order = np.argsort(np.linalg.norm(lam, axis=1))
    lam, res = lam[order], res[order]
    distinct = [lam[0]]
    for x in lam[1:]:
        if all(np.abs(x - s).max() > 1e-8 * (1 + np.abs(s).max()) for s in distinct):
            distinct.append(x)
    return lam[0], res[0], len(distinct)


def solve_mixed(D, c, lo, hi, normal, tangent, mu, solver="lemke", tol=1e-10, pivot_tol=1e-11, max_iter=None,
                polish=True):
    """Solve the mixed box-and-cone problem of the module docstring for a batch.

    Parameters
    ----------
    D : (G, n, n) ; c : (N, n), G dividing N (consecutive blocks of N / G share ``D``, ``lo``, ``hi``)
    lo, hi : (G, n)
        Bounds of the box rows (the entries at cone rows are ignored).
    normal, tangent : int arrays (m,)
        Rows of each cone pair; ``mu`` (m,) > 0 their friction coefficients.
    solver : {"lemke", "enumerate"}
        ``"lemke"``: the LCP of :func:`lcp_of`, then the exact pattern solve, and the enumeration
        where that fails; ``"enumerate"``: every pattern (small problems), the smallest solution.
    tol : float
        Row-wise relative residual (:func:`mixed_residual`) at or below which an answer is a solution.
    polish : bool
        With ``"lemke"``: solve every answer again on its pattern, so that the rows at a bound,
        separated or sliding hold exactly (default); False: only the answers whose residual exceeds
        ``tol`` (a search that needs the values, not exact rows).

    Returns
    -------
    lam (N, n), residual (N,), status (N,) object array: ``"solved"``, ``"solved: one of K
    solutions"`` (enumeration found several), or the reason of failure (``lam`` NaN).
    """
    normal, tangent = np.asarray(normal, dtype=int), np.asarray(tangent, dtype=int)
    mu = np.asarray(mu, dtype=float)
    N, n = c.shape
    g = N // D.shape[0]
    status = np.full(N, "solved", dtype=object)
    if solver == "lemke":
        lam, res = _lemke_polished(D, c, lo, hi, normal, tangent, mu, tol, pivot_tol, max_iter, polish)
        retry = np.flatnonzero(~(res <= tol))
    elif solver == "enumerate":
        lam, res = np.full((N, n), np.nan), np.full(N, np.inf)
        retry = np.arange(N)
    else:
        raise InputError(f"solver must be 'lemke' or 'enumerate', got {solver!r}")
    for k in retry:
        x, res_k, count = _enumerate_one(D[k // g], c[k], lo[k // g], hi[k // g], normal, tangent, mu, tol)
        if x is None:
            first = "" if solver == "enumerate" else f"Lemke's answer has residual {res[k]:.3g} and "
            status[k] = ("no solution: none of the problem's state patterns solves it" if count == 0 else
                         f"failed: {first}the {-count} state patterns are too many to enumerate "
                         f"(at most {MAX_PATTERNS})")
            lam[k] = np.nan
            continue
        lam[k], res[k] = x, res_k
        if count > 1:
            status[k] = f"solved: one of {count} solutions"
    return lam, res, status


def _lemke_polished(D, c, lo, hi, normal, tangent, mu, tol, pivot_tol, max_iter, polish):
    """Lemke's answers (the LCP of :func:`lcp_of`), each replaced by the exact solve of the pattern it
    points to where that is at least as good (every answer with ``polish``, else those above ``tol``):
    ``(lam, residual)``."""
    g = c.shape[0] // D.shape[0]
    M, q, a, E = lcp_of(D, c, lo, hi, normal, tangent, mu)
    z, code, _, _ = _lemke.solve_lcp_batch(M, q, np.zeros(M.shape[0], dtype=np.int64), float(pivot_tol),
                                           _lemke.max_pivots(q.shape[1], max_iter))
    lam, res = mixed_residual(D, c, lo, hi, normal, tangent, mu, np.repeat(a, g, axis=0) + z @ E.T)
    ok = code == _lemke.SOLVED
    if not polish:
        ok &= ~(res <= tol)
    if ok.any():
        polished = np.full_like(lam, np.nan)
        idx = np.flatnonzero(ok)
        cb, cc = identify(D[idx // g], c[idx], lo[idx // g], hi[idx // g], normal, tangent, mu, lam[idx])
        polished[idx] = solve_patterns(D[idx // g], c[idx], lo[idx // g], hi[idx // g], normal, tangent, mu, cb, cc)
        polished, p_res = mixed_residual(D, c, lo, hi, normal, tangent, mu, polished)
        better = p_res <= np.maximum(res, tol)
        lam = np.where(better[:, None], polished, lam)
        res = np.where(better, p_res, res)
    return lam, res
