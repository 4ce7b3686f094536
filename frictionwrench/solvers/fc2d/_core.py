"""What every 2-D friction-contact backend shares: input checks, the natural-map error,
contact states and the linear system of a state pattern (the exact answer of a pattern).

The problem (Siconos' form, ``tests/data/fc2d-siconos/README.md``): ``u = M r + q`` with
contact ``i`` at rows ``2i`` (normal) and ``2i + 1`` (tangential), and per contact

    0 <= u_n  _|_  r_n >= 0,   |r_t| <= mu r_n,
    u_t < 0  =>  r_t = +mu r_n,   u_t > 0  =>  r_t = -mu r_n,   |r_t| < mu r_n  =>  u_t = 0.

States (codes): ``separated`` (0: ``r = 0``, ``u_n >= 0``), ``stick`` (1: ``u_n = u_t = 0``,
``|r_t| <= mu r_n``), ``slide+`` (2: ``u_n = 0``, ``r_t = +mu r_n``, ``u_t <= 0``: the force
pushes along +t, the contact slides along -t), ``slide-`` (3: ``r_t = -mu r_n``, ``u_t >= 0``).
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._inputs import friction_problem
from ..cone import coulomb_box, project_cone
from ..result import rows_relative

SEPARATED, STICK, SLIDE_PLUS, SLIDE_MINUS = 0, 1, 2, 3
STATE_NAMES = ("separated", "stick", "slide+", "slide-")


def check_problem(M, q, mu):
    """``(M, q, mu)`` checked (:func:`.._inputs.friction_problem`, 2 rows per contact)."""
    return friction_problem(M, q, mu, 2, "normal, tangential")


def natural_map_error(M, q, mu, r):
    """De Saxce's natural-map error ``||r - P_C(r - (u + [mu |u_t|, 0]))||_2 / (1 + ||q||_2)``.

    Zero exactly at the solutions of the Coulomb problem; the measure Siconos' tests use
    (there with a tolerance of 1e-5). ``inf`` when ``r`` is not finite.
    """
    if not np.all(np.isfinite(r)):
        return np.inf
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging iterate gives inf, not a warning
        u = M @ r + q
        r_n, r_t, u_n, u_t = r[0::2], r[1::2], u[0::2], u[1::2]
        p_n, p_t = project_cone(r_n - u_n - mu * np.abs(u_t), r_t - u_t, mu)
        err = float(np.hypot(np.linalg.norm(r_n - p_n), np.linalg.norm(r_t - p_t)) / (1.0 + np.linalg.norm(q)))
    return err if np.isfinite(err) else np.inf


def feasible(r, mu):
    """``r`` put into the cones (``r_n >= 0``, ``|r_t| <= mu r_n``), as an answer is before it is
    judged (:func:`frictionwrench.solvers.cone.coulomb_box`)."""
    n = r.shape[-1] // 2
    return coulomb_box(r, 0.0, np.inf, 2 * np.arange(n), 2 * np.arange(n) + 1, mu)[0]


def coulomb_residual(M, q, mu, r):
    """Largest violation of Signorini's condition and Coulomb's law, row by row, each row
    against its own terms (dimensionless, scale-invariant; :mod:`frictionwrench.solvers.cone`).

    Each contact's rows are judged as box-LCP rows with the bounds ``[0, inf)`` (normal) and
    ``[-mu r_n, mu r_n]`` (tangential): the natural map of each row in its Jacobi-scaled variable
    against the row's terms ``|q_k| + sum_j |M_kj r_j|`` (so round-off in ``u`` counts as
    ``eps``). Unlike :func:`natural_map_error` (normalised by ``1 + ||q||``) it is unchanged by
    a positive scaling of any row of ``(M, q)`` (which leaves the solutions as they are), by the
    units of any contact, and loses no precision for a large ``mu |u_t|``. ``r`` is first put into
    the cones (:func:`feasible`); ``inf`` when ``r`` is not finite.
    """
    if not np.all(np.isfinite(r)):
        return np.inf
    r = feasible(r, mu)
    with np.errstate(over="ignore", invalid="ignore"):
        res = float(residuals(r, M @ r + q, np.abs(q) + abs(M) @ np.abs(r), M.diagonal(), mu))
    return res if np.isfinite(res) else np.inf


def residuals(r, u, terms, diag, mu):
    """:func:`coulomb_residual` of feasible answers ``r`` from ``u``, the rows' terms ``|q| + |M| |r|``
    and the diagonal of ``M``, over the last axis (a batch of answers in the rows of 2-D arrays)."""
    n = r.shape[-1] // 2
    _, lo, hi = coulomb_box(r, 0.0, np.inf, 2 * np.arange(n), 2 * np.arange(n) + 1, mu)
    with np.errstate(over="ignore", invalid="ignore"):
        worst = rows_relative(u, terms, diag, r, lo, hi).max(axis=-1, initial=0.0)
    return np.where(np.isfinite(worst), worst, np.inf)


def diagonal_blocks(M, n):
    """The 2x2 blocks ``W_ii`` of ``M`` (n, 2, 2)."""
    W = np.zeros((n, 2, 2))
    if sp.issparse(M):
        C = M.tocoo()
        own = C.row // 2 == C.col // 2
        np.add.at(W, (C.row[own] // 2, C.row[own] % 2, C.col[own] % 2), C.data[own])
        return W
    i = np.arange(n)
    for a in range(2):
        for b in range(2):
            W[:, a, b] = M[2 * i + a, 2 * i + b]
    return W


def identify(M, q, mu, r):
    """The state pattern (codes, (n,)) an approximate solution ``r`` points to.

    A contact separates where ``r_n W_nn <= u_n`` (the smaller side of the complementarity,
    both in velocity units); else it sticks where the cone's slack ``(mu r_n - |r_t|) W_tt``
    exceeds ``|u_t|``, and slides against ``u_t`` otherwise (along ``r_t`` if ``u_t = 0``).
    """
    n = q.size // 2
    u = M @ r + q
    W = diagonal_blocks(M, n)
    wn, wt = np.abs(W[:, 0, 0]) + 1e-300, np.abs(W[:, 1, 1]) + 1e-300
    r_n, r_t, u_n, u_t = r[0::2], r[1::2], u[0::2], u[1::2]
    slide_dir = np.where(u_t != 0, -u_t, r_t)
    codes = np.where(slide_dir >= 0, SLIDE_PLUS, SLIDE_MINUS)
    codes = np.where((mu * r_n - np.abs(r_t)) * wt > np.abs(u_t), STICK, codes)
    return np.where(r_n * wn <= u_n, SEPARATED, codes).astype(np.int8)


def pattern_rows(q, mu, codes):
    """The linear system of a pattern: which rows are ``u_k = 0`` (``eq_u``, (2n,) bool) and the
    ``r`` rows (``rows, cols, vals`` of ``C``): ``r_n = r_t = 0`` separated, ``r_t -+ mu r_n = 0``
    sliding. ``A = diag(eq_u) M + C``, right-hand side ``-q`` on the ``u`` rows, 0 elsewhere."""
    n = q.size // 2
    eq_u = np.zeros(2 * n, dtype=bool)
    sep, stick, plus, minus = (codes == s for s in range(4))
    eq_u[0::2] = ~sep
    eq_u[1::2] = stick
    i = np.arange(n)
    rows = [2 * i[sep], 2 * i[sep] + 1]
    cols = [2 * i[sep], 2 * i[sep] + 1]
    vals = [np.ones(sep.sum()), np.ones(sep.sum())]
    slide = plus | minus
    s = np.where(plus, 1.0, -1.0)[slide]
    rows += [2 * i[slide] + 1, 2 * i[slide] + 1]
    cols += [2 * i[slide] + 1, 2 * i[slide]]
    vals += [np.ones(slide.sum()), -s * mu[slide]]
    return eq_u, np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def solve_pattern(M, q, mu, codes):
    """``r`` solving the pattern's linear system (see :func:`pattern_rows`), or None where it is
    singular. Sparse ``M``: a sparse LU; dense: LAPACK."""
    eq_u, rows, cols, vals = pattern_rows(q, mu, codes)
    b = np.where(eq_u, -q, 0.0)
    m = q.size
    if sp.issparse(M):
        A = (sp.diags(eq_u.astype(float)) @ M + sp.csr_matrix((vals, (rows, cols)), shape=(m, m))).tocsc()
        try:
            r = spla.splu(A).solve(b)
        except RuntimeError:  # exactly singular
            return None
    else:
        A = np.where(eq_u[:, None], M, 0.0)
        np.add.at(A, (rows, cols), vals)
        try:
            r = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            return None
    if not np.all(np.isfinite(r)):
        return None
    return exact_rows(r, mu, codes)


def exact_rows(r, mu, codes):
    """``r`` with the pattern's ``r`` rows made exact: ``r = 0`` separated, ``r_t = +-mu r_n``
    sliding (the linear solve leaves round-off there)."""
    r = r.copy()
    sep = np.repeat(codes == SEPARATED, 2)
    r[sep] = 0.0
    plus, minus = codes == SLIDE_PLUS, codes == SLIDE_MINUS
    r[1::2][plus] = mu[plus] * r[0::2][plus]
    r[1::2][minus] = -mu[minus] * r[0::2][minus]
    return r


def polish(M, q, mu, r, tol):
    """The exact answer of the pattern ``r`` points to, when it solves the problem better
    (:func:`coulomb_residual`) than ``r``: ``(r, residual, polished)``."""
    res = coulomb_residual(M, q, mu, r)
    if not np.all(np.isfinite(r)):
        return r, res, False
    new = solve_pattern(M, q, mu, identify(M, q, mu, r))
    if new is None:
        return r, res, False
    new_res = coulomb_residual(M, q, mu, new)
    return (new, new_res, True) if new_res < res or new_res <= tol else (r, res, False)


def states(M, q, mu, r):
    """State name of each contact at the answer ``r`` (see the module docstring).

    Separated where ``r_n`` is at round-off (``<= 1e-12 max|r|``), else stick where
    ``|u_t| <= 1e-10 (|q|_inf + |M|_inf |r|_inf)``, else ``slide+`` (``u_t < 0``) or
    ``slide-`` (``u_t > 0``).
    """
    if not np.all(np.isfinite(r)):
        return []
    u = M @ r + q
    r_abs = np.abs(r).max(initial=0.0)
    m_abs = abs(M).max() if sp.issparse(M) else np.abs(M).max(initial=0.0)
    u_scale = np.abs(q).max() + m_abs * r_abs
    r_n, u_t = r[0::2], u[1::2]
    codes = np.where(u_t < 0, SLIDE_PLUS, SLIDE_MINUS)
    codes = np.where(np.abs(u_t) <= 1e-10 * u_scale, STICK, codes)
    codes = np.where(r_n <= 1e-12 * r_abs, SEPARATED, codes)
    return [STATE_NAMES[c] for c in codes]
