"""Scenario 2 maxima of ``Psi`` and ``Omega`` by branch and bound on the piecewise quadratics.

``Psi(tau) = lambda^T D lambda`` and ``Omega(tau) = a^T I_obj a`` (eqs. 32-33, W/s) are maximized over
the torque ellipsoid (eq. 34) in ball coordinates ``x``, ``lambda(x)`` the box LCP's solution:
cells of the sphere and the ball with certified upper bounds (:mod:`._cells`), local ascents that
make the found values exact local maxima (:mod:`._ascent`), the exact ``Omega_max`` of a rank-one
object wrench (:mod:`..linear_max`). The structure used and the algorithm, step by step, are in
docs/algorithms.md ("The piecewise method"); each fact is checked by ``tests/test_piecewise.py``.
Accuracy and cost: ``benchmarks/maxima_scaling.py``.
"""

import numpy as np

from ...errors import InputError
from ..linear_max import exact_omega
from ..problem import MaximaProblem
from ..quadratic import sphere_trs
from ..result import Maxima
from ._ascent import _ascend, _distinct_starts, _simple_patterns
from ._cells import _Cells, _cell_bounds, _rank_within
from ._region import BOUND_SAFETY, INITIAL_CELLS, METRICS, STARTS, Region

def _check(name, a, shape):
    a = np.asarray(a, dtype=float)
    if a.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {a.shape}")
    if np.any(np.isnan(a)) or (name not in ("lo", "hi") and not np.all(np.isfinite(a))):
        raise InputError(f"{name} must be finite" + (" (no NaN)" if name in ("lo", "hi") else ""))
    return np.ascontiguousarray(a)



def _search(prob, which, ball, rtol, budget):
    """Branch and bound of metric ``which`` (0: Psi, 1: Omega) for every configuration:
    ``(values, their x, certified upper bounds)``."""
    spent0 = prob.evaluations.copy()
    cells, ub, bx, bf = _start(prob, which, ball, rtol)
    pruned = np.zeros(prob.K)
    while True:
        thresh = bf * (1 + rtol) + 1e-300
        open_ = ub > thresh[cells.k]
        np.maximum.at(pruned, cells.k[~open_], ub[~open_])
        cells, ub = cells.take(np.flatnonzero(open_)), ub[open_]
        left = budget - (prob.evaluations - spent0)
        if cells.k.size == 0:
            break
        go = _rank_within(cells.k, ub) < left[cells.k] // 2
        if not go.any():
            np.maximum.at(pruned, cells.k, ub)                             # budget spent: their bounds stand
            break
        stay_k, stay_ub = cells.k[~go], ub[~go]
        cells, ub = _split_round(prob, which, cells.take(np.flatnonzero(go)), (stay_k, stay_ub), pruned, bx, bf, ball,
                                 rtol)
        if stay_k.size:
            # cells left unsplit for lack of budget: their bounds stand
            np.maximum.at(pruned, stay_k, stay_ub)
    upper = np.maximum(pruned, bf * (1 + BOUND_SAFETY))     # the value itself carries round-off
    return bf, bx, upper


def _start(prob, which, ball, rtol):
    """The first cells and their bounds, and the incumbent: the best of the local ascents from the best
    cell centres and the proposals of the patterns seen. Returns ``(cells, bounds, x, values)``."""
    K, m = prob.K, prob.m
    cells = _Cells.initial(K, m, ball)
    while cells.k.size < INITIAL_CELLS * K and cells.radii().max() > 0:
        cells = cells.split()
    x = cells.centres()
    f, lam, act = prob.evaluate(which, cells.k, x)
    ub = _cell_bounds(prob, which, cells, x, f, lam, act, np.full(K, -np.inf))
    # every pattern seen, the pattern with every row free and its neighbours with one row at a
    # bound propose the maximizer of their quadratic on the sphere (exact where it lies in the
    # pattern's region); the incumbent is the best of the local ascents from the best points
    seen = _distinct_starts(cells.k, f, act, INITIAL_CELLS)
    extra_k, extra_a = _simple_patterns(prob)
    jk = np.concatenate([cells.k[seen], extra_k])
    ja = np.concatenate([act[seen], extra_a])
    H, h, q0, *_ = prob.model(which, jk, ja)
    # both signs of the top eigenvector where the quadratic is (nearly) even: one may lie outside
    xj = np.concatenate([sphere_trs(H, h, np.ones(jk.size), sgn * np.ones((jk.size, m)))[0] for sgn in (1, -1)])
    jk = np.concatenate([jk, jk])
    fj, lj, aj = prob.evaluate(which, jk, xj)
    pk, px = np.concatenate([cells.k, jk]), np.concatenate([x, xj])
    pf, pl, pa = np.concatenate([f, fj]), np.concatenate([lam, lj]), np.concatenate([act, aj])
    top = _distinct_starts(pk, pf, pa, STARTS, fill=True)
    bound = np.full(K, -np.inf)
    np.maximum.at(bound, cells.k, ub)
    ax, af, _, _ = _ascend(prob, which, pk[top], px[top], pf[top], pl[top], pa[top], ball, bound / (1 + rtol))
    best = np.flatnonzero(_rank_within(pk[top], af) == 0)
    best = best[np.argsort(pk[top][best])]
    return cells, ub, ax[best], af[best]


def _split_round(prob, which, cells, stay, pruned, bx, bf, ball, rtol):
    """One round: bisect ``cells``, bound the children, and climb from the child centre with the largest
    bound (where the maximum may be) and from the best child centre where it beats the best value (a
    basin not climbed yet), improving ``bx``, ``bf`` in place. Returns ``(children, their bounds)``."""
    K = prob.K
    children = cells.split()
    xc = children.centres()
    fc, lc, ac = prob.evaluate(which, children.k, xc)
    fc_best = np.full(K, -np.inf)
    np.maximum.at(fc_best, children.k, fc)
    ubc = _cell_bounds(prob, which, children, xc, fc, lc, ac, np.maximum(bf, fc_best) * (1 + rtol))
    live = ubc > bf[children.k] * (1 + rtol)
    st = np.flatnonzero(live)[_rank_within(children.k[live], ubc[live]) == 0]
    better = np.flatnonzero(fc > bf[children.k])
    st = np.union1d(st, better[_rank_within(children.k[better], fc[better]) == 0])
    if st.size:
        bound = np.full(K, -np.inf)
        np.maximum.at(bound, children.k, ubc)
        np.maximum.at(bound, *stay)
        ax, af, _, _ = _ascend(prob, which, children.k[st], xc[st], fc[st], lc[st], ac[st], ball,
                               np.maximum(bound, pruned) / (1 + rtol))
        kk = children.k[st]
        for i in np.argsort(af):     # ascending: the best of a configuration's two is written last
            if af[i] > bf[kk[i]]:
                bf[kk[i]], bx[kk[i]] = af[i], ax[i]
    return children, ubc


def _omega(prob, ball, rtol, budget):
    """``Omega_max``: exact by pattern enumeration where the object's wrench has rank one
    (:mod:`.linear_max`), by branch and bound on the other configurations."""
    done, f, x, upper = exact_omega(prob, rtol, BOUND_SAFETY)
    if done.all():
        return f, x, upper
    rest = np.flatnonzero(~done)
    sub = prob.take(rest)
    out = [np.empty(prob.K), np.empty((prob.K, prob.m)), np.empty(prob.K)]
    for o, a, b in zip(out, (f, x, upper), _search(sub, 1, ball, rtol, budget)):
        o[done], o[rest] = a, b
    prob.evaluations[rest] += sub.evaluations
    return tuple(out)



def check_metrics(metrics, name="metrics"):
    """``metrics`` (names of :data:`METRICS`, or one string of them joined by commas) as a tuple
    (at least one, no repeats)."""
    names = [m.strip() for m in metrics.split(",")] if isinstance(metrics, str) else metrics
    try:
        names = tuple(names)
    except TypeError:
        names = None
    if not names or len(set(names)) != len(names) or not set(names) <= set(METRICS):
        raise InputError(f"{name} must name one or both of {list(METRICS)}, got {metrics!r}")
    return names



def _checked(D, C, c_ext, lo, hi, G, I_obj, W, f_obj):
    """The arrays of :func:`piecewise_maxima` checked (shapes, bounds, definiteness) as a
    :class:`~..problem.MaximaProblem`, ``D`` and ``W`` symmetrized."""
    C = np.asarray(C, dtype=float)
    if C.ndim != 3 or C.shape[0] == 0 or C.shape[2] == 0:
        raise InputError(f"C must have shape (K, n, n_a) with K, n_a >= 1, got {C.shape}")
    K, n, m = C.shape
    C = _check("C", C, (K, n, m))
    D = _check("D", D, (K, n, n))
    c_ext = _check("c_ext", c_ext, (K, n))
    lo, hi = _check("lo", lo, (K, n)), _check("hi", hi, (K, n))
    G = _check("G", G, (K, 3, n))
    I_obj = _check("I_obj", I_obj, (3, 3))
    W = _check("W", W, (K, m, m))
    f_obj = _check("f_obj", f_obj, (3,))
    if np.any(lo > hi) or np.any(lo == np.inf) or np.any(hi == -np.inf):
        raise InputError("lo and hi must satisfy lo <= hi, lo < inf, hi > -inf in every row")
    for name, M in (("D", D), ("I_obj", I_obj[None])):
        if not np.all(np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, -1, -2)))[..., 0] > 0):
            raise InputError(f"{name} must be symmetric positive definite")
    return MaximaProblem(0.5 * (D + np.swapaxes(D, 1, 2)), C, c_ext, lo, hi, G, I_obj, 0.5 * (W + np.swapaxes(W, 1, 2)),
                         f_obj)


def piecewise_maxima(D, C, c_ext, lo, hi, G, I_obj, W, f_obj, *, rtol=1e-6, max_evaluations=600, solver="exact",
                     metrics=METRICS):
    """Scenario 2 maxima ``Psi_max``, ``Omega_max`` (eqs. 32-34) with certified upper bounds.

    Parameters
    ----------
    D : array_like, (K, n, n)
        Delassus matrices (eq. 20), symmetric positive definite.
    C : array_like, (K, n, n_a)
        Torque coupling: ``w = D lambda + c_ext + C tau``.
    c_ext : array_like, (K, n)
        External-wrench term of ``w``.
    lo, hi : array_like, (K, n)
        Bounds of ``lambda`` (may hold -inf / inf).
    G : array_like, (K, 3, n)
        Object wrench map: the object's wrench is ``G lambda + f_obj``.
    I_obj : array_like, (3, 3)
        Object inertia matrix (kg, kg m^2).
    W : array_like, (K, n_a, n_a)
        Torque metric ``B^T M_s^-1 B`` of the region ``tau^T W tau <= 1`` (eq. 34).
    f_obj : array_like, (3,)
        External wrench on the object (N, N, N m).
    rtol : float
        Relative gap ``(upper - value) / value`` at which a configuration's search stops.
    max_evaluations : int
        Box LCPs per configuration and metric after which the search stops (the upper
        bound then reports the remaining gap).
    solver : str
        Box-LCP backend (:func:`frictionwrench.solvers.solve_box_lcp`).
    metrics : sequence of {"psi", "omega"}
        The maxima to search (each is a search of its own, their costs compared in
        ``benchmarks/results/one_metric.md``); the others are NaN (values, torques and bounds).

    Returns
    -------
    Maxima
        A batch; ``evaluations`` (K,) the box LCPs of each configuration (every metric searched).
    """
    problem = _checked(D, C, c_ext, lo, hi, G, I_obj, W, f_obj)
    metrics = check_metrics(metrics)
    from ..maxima import check_options

    check_options("piecewise", {"rtol": rtol, "max_evaluations": max_evaluations})
    K, m = problem.K, problem.n_joints
    prob = Region(problem, solver)
    radial = not np.any(problem.c_ext)
    out = {}
    for which, name in enumerate(METRICS):
        ball = which == 1 or not radial
        if name not in metrics:
            out[which] = (np.full(K, np.nan), np.full((K, m), np.nan), np.full(K, np.nan))
        elif which == 1:
            out[which] = _omega(prob, ball, rtol, int(max_evaluations))
        else:
            out[which] = _search(prob, which, ball, rtol, int(max_evaluations))
    tau = {w: np.einsum("kab,kb->ka", prob.T, out[w][1]) for w in (0, 1)}
    return Maxima(out[0][0], out[1][0], tau[0], tau[1], "piecewise", prob.evaluations.copy(), out[0][2], out[1][2])


def certified(result, rtol):
    """(K, 2) bool: where the relative gap of ``Psi_max`` and ``Omega_max`` of a batch of
    :func:`piecewise_maxima` reached ``rtol`` (False for a metric not searched, whose values are NaN)."""
    return np.stack([upper <= value * (1 + rtol) * (1 + 2 * BOUND_SAFETY) + 1e-300 for value, upper in
                     ((result.psi_max, result.psi_max_upper), (result.omega_max, result.omega_max_upper))], axis=1)
