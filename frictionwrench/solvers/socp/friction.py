"""Coulomb friction at the object's contacts as well: a fixed point on their normal forces, one cone
program per step (docs/socp.md, "Friction at the object").

A contact with friction has two box rows, normal ``n`` and tangential ``t`` (the conventions of
:mod:`frictionwrench.solvers.mixed`): ``0 <= lam_n _|_ w_n >= 0``, ``|lam_t| <= mu lam_n``,
``lam_t = +mu lam_n`` only if ``w_t <= 0``, ``lam_t = -mu lam_n`` only if ``w_t >= 0``, ``w_t = 0``
strictly inside. With ``lam_n`` given, the tangential row is a box row ``|lam_t| <= mu lam_n``: the
program is a cone program again (convex), and its answer's ``lam_n`` is the next step's, from the
frictionless contact (``lam_t = 0``). A fixed point is a solution of the non-convex problem; where
a single contact's steps converge slowly or oscillate, a secant step on ``lam_n -> Phi(lam_n) - lam_n``
(safeguarded: kept ``>= 0``, taken only where it does not move ``lam_n`` further than the plain step
would twice) speeds them up. The answer is judged by the cone programs' residual on every other row
and, on the pairs, by the 2-D Coulomb residual of :mod:`frictionwrench.solvers.fc2d` (each contact
against its own terms); a problem whose steps do not converge in ``max_steps`` is reported with its
residual, never as solved.
"""

import numpy as np

from ...errors import InputError
from .._inputs import count
from ._layout import Layout

MAX_STEPS = 200  #: fixed-point steps per problem
STEP_TOL = 1e-14  #: change of lam_n, relative to its row's force scale, at which the steps stop
NOT_CONVERGED = "object friction: the fixed point on the normal forces did not converge"
#: states of a contact with friction (as ``fc2d``): 0 separated, 1 stick, 2 slide+, 3 slide-


def check_cones(cones, L):
    """``cones = (normal, tangent, mu)`` checked against the layout: rows of box rows, distinct,
    ``mu >= 0`` finite (one value or one per contact)."""
    try:
        normal, tangent, mu = cones
    except (TypeError, ValueError):
        raise InputError(f"cones must be (normal rows, tangent rows, mu), got {cones!r}") from None
    normal, tangent = np.atleast_1d(np.asarray(normal)), np.atleast_1d(np.asarray(tangent))
    if normal.dtype.kind not in "iu" or tangent.dtype.kind not in "iu" or normal.shape != tangent.shape \
            or normal.ndim != 1:
        raise InputError(f"cones: normal and tangent must be equal-length integer rows, got {normal!r}, {tangent!r}")
    mu = np.broadcast_to(np.asarray(mu, dtype=float), normal.shape).copy() if np.ndim(mu) <= 1 else None
    if mu is None or not np.all(np.isfinite(mu)) or np.any(mu < 0):
        raise InputError(f"cones: mu must be finite and >= 0, one value or one per contact, got {cones[2]!r}")
    rows = np.concatenate([normal, tangent])
    n = L.n
    in_block = {r for b in L.blocks for r in b}
    if rows.size and (rows.min() < 0 or rows.max() >= n or len(set(rows.tolist())) != rows.size
                      or in_block & set(rows.tolist())):
        raise InputError(f"cones: rows must be distinct box rows in 0..{n - 1} outside the blocks, got "
                         f"normal={normal.tolist()}, tangent={tangent.tolist()}")
    return normal.astype(np.int64), tangent.astype(np.int64), mu


def solve_with_cones(L, cones, solve_layout, max_steps=MAX_STEPS):
    """The fixed point of the module docstring for a :class:`._layout.Layout` ``L``; ``solve_layout(L)``
    solves one cone program (an :class:`.result.SOCPResult` of a batch). Returns ``(result of the last
    step, lam_n steps per problem, converged)``."""
    normal, tangent, mu = check_cones(cones, L)
    max_steps = count("max_steps", max_steps)
    N = L.c.shape[0]
    lo, hi = L.per_problem(L.lo).copy(), L.per_problem(L.hi).copy()
    lo[:, tangent] = hi[:, tangent] = 0.0
    step = _with_bounds(L, lo, hi)
    res = solve_layout(step)
    lam_n = np.where(res.success[:, None], res.lam[:, normal], 0.0)
    scale = _force_scale(L, res, normal)
    done = np.zeros(N, dtype=bool)
    steps = np.zeros(N, dtype=np.int64)
    prev, g_prev = None, None
    out = res
    for it in range(max_steps):
        todo = np.flatnonzero(~done)
        if not todo.size:
            break
        lo[todo[:, None], tangent] = -mu * lam_n[todo]
        hi[todo[:, None], tangent] = mu * lam_n[todo]
        sub = solve_layout(_with_bounds(L.subset(todo), lo[todo], hi[todo]))
        out = _merge(out, sub, todo) if it else _merge(res, sub, todo)
        new = np.where(sub.success[:, None], sub.lam[:, normal], lam_n[todo])
        change = np.abs(new - lam_n[todo]).max(axis=1) / np.maximum(scale[todo].max(axis=1), 1e-300)
        steps[todo] += 1
        conv = (change <= STEP_TOL) | ~sub.success
        if normal.size == 1 and prev is not None:   # secant on g = Phi(lam) - lam, one contact
            new = _secant(lam_n[todo], new, prev[todo], g_prev[todo])
        if prev is None:
            prev, g_prev = lam_n.copy(), np.zeros_like(lam_n)
        prev[todo], g_prev[todo] = lam_n[todo], (np.where(sub.success[:, None], sub.lam[:, normal], lam_n[todo])
                                                  - lam_n[todo])
        lam_n[todo] = np.maximum(new, 0.0)
        done[todo[conv]] = True
    return out, steps, done


def _secant(x, phi, x_prev, g_prev):
    """The secant step on ``g = phi - x`` where it stays within twice the plain step, else ``phi``."""
    g = phi - x
    with np.errstate(divide="ignore", invalid="ignore"):
        s = x - g * (x - x_prev) / (g - g_prev)
    ok = np.isfinite(s) & (np.abs(s - x) <= 2.0 * np.abs(g)) & (s >= 0)
    return np.where(ok, s, phi)


def _force_scale(L, res, rows):
    """The natural force scale of ``rows`` per problem: their terms over their diagonal entry of ``D``."""
    N = L.c.shape[0]
    d = np.repeat(np.einsum("kii->ki", L.D)[:, rows], N // L.D.shape[0], axis=0)
    w_terms = np.abs(L.c[:, rows])
    with np.errstate(invalid="ignore"):
        lam = np.nan_to_num(np.abs(res.lam[:, rows]))
    return w_terms / np.where(d > 0, d, 1.0) + lam


def _with_bounds(L, lo, hi):
    """``L`` with per-problem bounds ``lo``, ``hi`` (N, n)."""
    return Layout(L.D, L.c, np.ascontiguousarray(lo), np.ascontiguousarray(hi), L.scale, L.ball_ptr, L.ball_rows,
                  L.blocks, L.semi_axes, L.single)


def _merge(base, sub, rows):
    """``base`` (a batch result) with the problems ``rows`` replaced by ``sub``'s."""
    from dataclasses import replace
    fields = {}
    for name in ("lam", "w", "active", "state", "nu", "residual", "row_residuals"):
        arr = np.array(getattr(base, name), copy=True)
        arr[rows] = getattr(sub, name)
        fields[name] = arr
    messages = tuple(base.messages)
    code = np.array(base.code, dtype=np.int16, copy=True)
    for j, m in enumerate(sub.messages):
        if m not in messages:
            messages += (m,)
    lookup = np.array([messages.index(m) for m in sub.messages], dtype=np.int16)
    code[rows] = lookup[np.asarray(sub.code)]
    return replace(base, code=code.astype(np.int8), messages=messages, **fields)


def cone_check(L, res, cones, steps, done, accept):
    """The result of the fixed point judged on the pairs by the 2-D Coulomb residual (``fc2d``) and
    elsewhere by the cone programs' residual (:mod:`.residual`); the contacts' states in
    ``extras["cone_states"]`` (``fc2d.STATE_NAMES``), the steps in ``extras["cone_steps"]``."""
    from dataclasses import replace
    from ..fc2d._core import feasible, residuals
    from .residual import terms_of

    normal, tangent, mu = check_cones(cones, L)
    N = L.c.shape[0]
    lam, w = res.lam, res.w
    terms = terms_of(L, np.nan_to_num(lam))
    pair_r = np.empty((N, 2 * normal.size))
    pair_u, pair_t, pair_d = np.empty_like(pair_r), np.empty_like(pair_r), np.empty_like(pair_r)
    diag = L.per_problem(np.diagonal(L.D, axis1=1, axis2=2))
    pair_r[:, 0::2], pair_r[:, 1::2] = lam[:, normal], lam[:, tangent]
    pair_u[:, 0::2], pair_u[:, 1::2] = w[:, normal], w[:, tangent]
    pair_t[:, 0::2], pair_t[:, 1::2] = terms[:, normal], terms[:, tangent]
    pair_d[:, 0::2], pair_d[:, 1::2] = diag[:, normal], diag[:, tangent]
    q = np.empty((N, normal.size))
    for j in range(normal.size):
        with np.errstate(invalid="ignore"):
            pick = slice(2 * j, 2 * j + 2)
            pair_r[:, pick] = feasible(pair_r[:, pick], mu[j])     # into the cone: round-off on its boundary
            q[:, j] = residuals(pair_r[:, pick], pair_u[:, pick], pair_t[:, pick], pair_d[:, pick], mu[j])
    lam = lam.copy()
    lam[:, normal], lam[:, tangent] = pair_r[:, 0::2], pair_r[:, 1::2]
    rowq = np.array(res.row_residuals, copy=True)
    rowq[:, normal], rowq[:, tangent] = q, q
    rel = np.where(np.all(np.isfinite(lam), axis=1), np.nanmax(np.where(np.isnan(rowq), np.inf, rowq), axis=1),
                   np.nan)
    code = np.array(res.code, dtype=np.int16, copy=True)
    messages = tuple(res.messages)
    for bad, text in ((~done, NOT_CONVERGED), (~(rel <= accept), "inaccurate: relative residual above tolerance")):
        hit = (code == 0) & bad
        if hit.any():
            messages += (text,) if text not in messages else ()
            code[hit] = messages.index(text)
    tol = 1e-9
    sep = lam[:, normal] <= tol * np.maximum(np.abs(lam[:, normal]).max(axis=1, keepdims=True), 1e-300)
    plus = lam[:, tangent] >= mu * lam[:, normal] * (1 - tol)
    minus = lam[:, tangent] <= -mu * lam[:, normal] * (1 - tol)
    states = np.where(sep, 0, np.where(plus & (mu > 0), 2, np.where(minus & (mu > 0), 3, 1))).astype(np.int8)
    extras = dict(res.extras, cone_states=states, cone_steps=steps)
    return replace(res, lam=lam, residual=rel, row_residuals=rowq, code=code.astype(np.int8), messages=messages,
                   extras=extras)
