"""``enumerate``: every state pattern of a small problem, hence every solution.

Each of the ``4^n`` patterns (separated, stick, slide+, slide- per contact) fixes ``2 n``
linear equations (``_core.pattern_rows``, built here for a batch of patterns); their solution
is kept where it satisfies the Coulomb conditions (``_core.coulomb_residual`` at most ``tol``).
Distinct solutions are collected (``extras["solutions"]``), so the answer says whether the
solution is unique and proves that none exists when none is found. A singular pattern is solved by least squares; where its
solution set is a segment of solutions (a step along the null space keeps the error at
round-off), the problem has infinitely many solutions (``unique`` False); where only the
point is checked, uniqueness is unknown (None). Dense or sparse ``M`` (made dense); at most
``max_contacts`` contacts (default 8: 65536 patterns).
"""

import itertools

import numpy as np
import scipy.sparse as sp

from ...errors import InputError
from ._core import SEPARATED, SLIDE_MINUS, SLIDE_PLUS, STICK, coulomb_residual, residuals

OPTIONS = {"tol": 1e-10, "max_contacts": 8}
CHUNK = 4096


def _batch_errors(M, q, mu, R):
    """Coulomb residual (``_core.coulomb_residual``, scale-invariant) of each row of ``R`` (P, 2n)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return residuals(R, R @ M.T + q, np.abs(q) + np.abs(R) @ np.abs(M).T, mu)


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


def _singular(M, q, mu, A, b, tol):
    """Least-squares point of a singular pattern: ``(r or None, continuum: bool)``."""
    r, *_ = np.linalg.lstsq(A, b, rcond=None)
    if coulomb_residual(M, q, mu, r) > tol or np.linalg.norm(A @ r - b) > 1e-12 * (1 + np.linalg.norm(b)):
        return None, False
    _, s, Vt = np.linalg.svd(A)
    null = Vt[s <= 1e-12 * s[0]] if s[0] > 0 else Vt
    step = 1e-6 * (1 + np.abs(r).max())
    for v in null:
        for sign in (1.0, -1.0):
            if coulomb_residual(M, q, mu, r + sign * step * v) <= tol:
                return r, True
    return r, False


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
            r, cont = _singular(M, q, mu, A[k], b[k], tol)
            if r is not None:
                found.append(r)
                continuum |= cont
                unknown |= not cont
    distinct = []
    for r in sorted(found, key=lambda r: np.linalg.norm(r)):
        if all(np.abs(r - s).max() > 1e-8 * (1 + np.abs(s).max()) for s in distinct):
            distinct.append(r)
    extras = {"patterns": 4 ** n, "singular_patterns": singular, "solutions": distinct,
              "continuum": continuum}
    if not distinct:
        return np.full(q.size, np.nan), f"no solution: none of the 4^{n} state patterns solves the problem", \
            extras, None
    unique = False if (len(distinct) > 1 or continuum) else (None if unknown else True)
    status = "solved" if len(distinct) == 1 and not continuum else \
        f"solved: one of {'infinitely many' if continuum else len(distinct)} solutions"
    return distinct[0], status, extras, unique
