"""``enumerate``: every state pattern of a small problem, hence every solution.

Each of the ``4^n`` patterns (separated, stick, slide+, slide- per contact) fixes ``2 n``
linear equations (``_core.pattern_rows``, built here for a batch of patterns); their solution
is kept where it satisfies the Coulomb conditions (``_core.coulomb_residual`` at most ``tol``).
Distinct solutions are collected (``extras["solutions"]``), so the answer says whether the
solution is unique and proves that none exists when none is found. A singular pattern's
solutions form a polyhedron (its affine set within its inequalities), searched by linear
programs: a segment of solutions means infinitely many (``unique`` False); a consistent
pattern that the programs leave undecided makes ``unique`` None and "no solution" undecided. Dense or sparse ``M`` (made dense); at most
``max_contacts`` contacts (default 8: 65536 patterns).
"""

import itertools

import numpy as np
import scipy.sparse as sp

from ...errors import InputError
from ._core import SEPARATED, SLIDE_MINUS, SLIDE_PLUS, STICK, coulomb_residual, exact_rows, residuals

OPTIONS = {"tol": 1e-10, "max_contacts": 8}
CHUNK = 4096


def _batch_errors(M, q, mu, R):
    """Coulomb residual (``_core.coulomb_residual``, row by row) of each row of ``R`` (P, 2n); a pattern
    whose answer leaves the cones gets ``inf``."""
    with np.errstate(over="ignore", invalid="ignore"):
        return residuals(R, R @ M.T + q, np.abs(q) + np.abs(R) @ np.abs(M).T, np.diag(M), mu)


def _systems(M, q, mu, codes):
    """Stacked pattern systems ``(A (P, m, m), b (P, m))`` (``_core.pattern_rows`` for a batch)."""
    P, n = codes.shape
    eq_u = np.empty((P, 2 * n), dtype=bool)
    eq_u[:, 0::2] = codes != SEPARATED
    eq_u[:, 1::2] = codes == STICK
    A = np.where(eq_u[:, :, None], M[None], 0.0)
    b = np.where(eq_u, -q, 0.0)
    p, i = np.nonzero(codes == SEPARATED)
    A[p, 2 * i, 2 * i] = 1.0
    A[p, 2 * i + 1, 2 * i + 1] = 1.0
    for state, sign in ((SLIDE_PLUS, 1.0), (SLIDE_MINUS, -1.0)):
        p, i = np.nonzero(codes == state)
        A[p, 2 * i + 1, 2 * i + 1] = 1.0
        A[p, 2 * i + 1, 2 * i] = -sign * mu[i]
    return A, b


def _exact_rows(R, mu, codes):
    """:func:`_core.exact_rows` for a batch, in place."""
    sep = codes == SEPARATED
    R[:, 0::2][sep] = 0.0
    R[:, 1::2][sep] = 0.0
    rn = R[:, 0::2]
    R[:, 1::2] = np.where(codes == SLIDE_PLUS, mu * rn, np.where(codes == SLIDE_MINUS, -mu * rn, R[:, 1::2]))


def _inequalities(M, q, mu, codes):
    """``(G, h)`` of the pattern's inequalities ``G r <= h``: ``u_n >= 0`` separated; ``r_n >= 0``
    and ``|r_t| <= mu r_n`` stick; ``r_n >= 0`` and ``u_t <= 0`` (slide+) or ``u_t >= 0`` (slide-)."""
    G, h = [], []
    for i, c in enumerate(codes):
        n, t = 2 * i, 2 * i + 1
        e = np.zeros((3, q.size))
        if c == SEPARATED:
            G.append(-M[n]), h.append(q[n])
            continue
        e[0, n] = -1.0                                   # r_n >= 0
        G.append(e[0]), h.append(0.0)
        if c == STICK:
            e[1, t], e[1, n], e[2, t], e[2, n] = 1.0, -mu[i], -1.0, -mu[i]
            G += [e[1], e[2]]
            h += [0.0, 0.0]
        else:
            sign = 1.0 if c == SLIDE_PLUS else -1.0      # slide+: u_t <= 0; slide-: -u_t <= 0
            G.append(sign * M[t]), h.append(-sign * q[t])
    return np.array(G), np.array(h)


def _singular(M, q, mu, A, b, codes, tol):
    """Solutions of a singular pattern: its affine set ``r0 + N y`` (least-squares point, null
    space) intersected with its inequalities, searched by linear programs (HiGHS) rather than at
    the least-squares point alone (which misses solutions elsewhere on the set).

    Returns ``(r or None, continuum, undecided)``: ``r`` a point checked to be a solution;
    ``continuum`` where the set of solutions spans a segment; ``undecided`` where the system is
    consistent but neither a checked solution nor infeasibility came out."""
    from scipy.optimize import linprog

    r0, *_ = np.linalg.lstsq(A, b, rcond=None)
    if np.linalg.norm(A @ r0 - b) > 1e-12 * (1 + np.linalg.norm(b)):
        return None, False, False                        # inconsistent: no point at all
    _, s, Vt = np.linalg.svd(A)
    N = (Vt[s <= 1e-12 * s[0]] if s[0] > 0 else Vt).T
    G, h = _inequalities(M, q, mu, codes)
    if coulomb_residual(M, q, mu, exact_rows(r0, mu, codes)) <= tol:
        r = exact_rows(r0, mu, codes)
    else:
        lp = linprog(np.zeros(N.shape[1]), A_ub=G @ N, b_ub=h - G @ r0, bounds=(None, None), method="highs")
        if lp.status == 2:                               # infeasible: no solution in this pattern
            return None, False, False
        r = exact_rows(r0 + N @ lp.x, mu, codes) if lp.status == 0 else None
        if r is None or coulomb_residual(M, q, mu, r) > tol:
            return None, False, True
    width = 0.0                                          # extent of the set along each null direction
    for j in range(N.shape[1]):
        ends = [linprog(c, A_ub=G @ N, b_ub=h - G @ r0, bounds=(None, None), method="highs")
                for c in (N[:, j] @ N, -N[:, j] @ N)]
        if any(e.status == 3 for e in ends):
            width = np.inf
            break
        if all(e.status == 0 for e in ends):
            width = max(width, abs(ends[0].fun + ends[1].fun))
    return r, width > 1e-8 * (1 + np.abs(r).max()), False


def solve(M, q, mu, tol=1e-10, max_contacts=8):
    """``(r, status, extras, unique)``: the first solution found (smallest ``||r||``) and all."""
    n = mu.size
    if n > max_contacts:
        raise InputError(f"solver 'enumerate' checks 4^n state patterns: n = {n} contacts is above "
                         f"max_contacts = {max_contacts}; use another solver or raise max_contacts")
    M = M.toarray() if sp.issparse(M) else M
    found, continuum, unknown, singular = [], False, False, 0
    patterns = itertools.product(range(4), repeat=n)
    while True:
        codes = np.array(list(itertools.islice(patterns, CHUNK)), dtype=np.int8).reshape(-1, n)
        if not len(codes):
            break
        A, b = _systems(M, q, mu, codes)
        cond_ok = np.linalg.cond(A) < 1e13
        R = np.full(b.shape, np.nan)
        if cond_ok.any():
            R[cond_ok] = np.linalg.solve(A[cond_ok], b[cond_ok][..., None])[..., 0]
            _exact_rows(R, mu, codes)
        err = np.full(len(codes), np.inf)
        err[cond_ok] = _batch_errors(M, q, mu, R[cond_ok])
        for k in np.flatnonzero(err <= tol):
            found.append(R[k])
        for k in np.flatnonzero(~cond_ok):
            singular += 1
            r, cont, undecided = _singular(M, q, mu, A[k], b[k], codes[k], tol)
            unknown |= undecided
            if r is not None:
                found.append(r)
                continuum |= cont
    distinct = []
    for r in sorted(found, key=lambda r: np.linalg.norm(r)):
        if all(np.abs(r - s).max() > 1e-8 * (1 + np.abs(s).max()) for s in distinct):
            distinct.append(r)
    extras = {"patterns": 4 ** n, "singular_patterns": singular, "solutions": distinct,
              "continuum": continuum}
    extras["undecided_patterns"] = unknown
    if not distinct:
        status = ("undecided: no solution found, but a singular state pattern could not be decided" if unknown
                  else f"no solution: none of the 4^{n} state patterns solves the problem")
        return np.full(q.size, np.nan), status, extras, None
    unique = False if (len(distinct) > 1 or continuum) else (None if unknown else True)
    status = "solved" if len(distinct) == 1 and not continuum else \
        f"solved: one of {'infinitely many' if continuum else len(distinct)} solutions"
    return distinct[0], status, extras, unique
