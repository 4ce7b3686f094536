"""Method "sampled": maxima by sampling and refinement, for any system (friction cones included), no bound.

The box LCP (or, with friction cones at the contacts, the mixed box-and-cone problem) is solved at
torque samples over the whole ellipsoid (rings of radii ``1/n_radii .. 1`` in the metric of ``W``,
interior included); the best samples climb by the exact quadratic of their region
(:mod:`.quadratic`), and the best of those are polished by a compass search that halves its step
down to ``min_step``. Without an external wrench and cones, ``lambda(tau)`` is the D-metric
projection of the linear ``-D^-1 C tau`` onto the box of bounds, a convex set containing 0, so
``||lambda||^2`` does not decrease along any ray from 0 (tested): ``Psi`` is then searched on the
boundary of the ellipsoid only; ``Omega`` (interior maxima occur with 4 joints) in the whole ball.
Systems whose finite bounds are reached nowhere on the ellipsoid (:func:`.patterns.never_binding`)
get the exact maxima of the opened system instead.
"""

import inspect

import numpy as np

from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp
from ..solvers.mixed import identify, solve_mixed, solve_patterns
from .eigen import eigen
from .patterns import never_binding
from .quadratic import metric_quadratic, pattern_map, sphere_trs
from .result import Maxima


class Samples:
    """The systems of a :class:`~.problem.MaximaProblem` evaluated together at points ``x`` (K, S, n_a)
    of the unit ball (``tau = T x``), counting the solves."""

    def __init__(self, problem, solver):
        self.problem, self.solver, self.evaluations = problem, solver, 0

    def take(self, rows):
        """The samples of the systems ``rows`` (an index array over K), counting their own solves."""
        return type(self)(self.problem.take(rows), self.solver)

    def forces(self, x):
        """``(lambda (K, S, n), pattern)`` at ``x``: the box LCPs, the active bounds as the pattern."""
        p = self.problem
        K, S = x.shape[:2]
        c = x @ np.swapaxes(p.CT, 1, 2) + p.c_ext[:, None]                   # C T x + c_ext
        n = c.shape[-1]
        res = solve_box_lcp(p.D, c.reshape(K * S, n), p.lo, p.hi, solver=self.solver)
        if not res.found:
            bad = np.flatnonzero(~res.success)[0]
            raise SolverError(f"box LCP failed during the maxima search: {res.status[bad]}",
                              status=res.status[bad], residual=res.residual[bad])
        return res.lam.reshape(K, S, n), res.active.reshape(K, S, n)

    def evaluate(self, x, patterns=False):
        """``(psi, omega)`` at ``x``, each (K, S); with ``patterns`` also ``lambda`` and the pattern."""
        lam, pattern = self.forces(x)
        self.evaluations += lam.shape[0] * lam.shape[1]
        psi, omega = self.problem.metric(0, lam), self.problem.metric(1, lam)
        return (psi, omega, lam, pattern) if patterns else (psi, omega)

    def local_quadratic(self, which, lam, pattern):
        """``H`` (K, S, n_a, n_a), ``h`` (K, S, n_a) of metric ``which`` on the region of each sample's
        pattern (:func:`.quadratic.pattern_map`)."""
        K, S, n = lam.shape
        P, p = self._pattern_map(lam, pattern)
        rep = lambda a: np.repeat(a, S, axis=0)  # noqa: E731
        pr = self.problem
        H, h, _ = metric_quadratic(which, P, p, rep(pr.D), rep(pr.G), pr.Ioi, pr.f_obj)
        return H.reshape(K, S, *H.shape[1:]), h.reshape(K, S, -1)

    def _pattern_map(self, lam, pattern):
        K, S, n = lam.shape
        pr = self.problem
        rep = lambda a: np.repeat(a, S, axis=0)  # noqa: E731
        return pattern_map(rep(pr.D), rep(pr.CT), rep(pr.c_ext), rep(pr.lo), rep(pr.hi), pattern.reshape(K * S, n))


class ConeSamples(Samples):
    """:class:`Samples` of systems with cone rows: each evaluation one mixed box-and-cone solve
    (:func:`frictionwrench.solvers.mixed.solve_mixed`), region quadratics from its patterns."""

    #: mixed problems solved in one call at most (its work arrays grow with them)
    BLOCK = 65536

    def __init__(self, problem, solver):
        super().__init__(problem, solver)
        self.mixed_solver = {"exact": "lemke", "lemke": "lemke", "enumerate": "enumerate"}.get(solver)
        if self.mixed_solver is None:
            raise InputError(f"solver {solver!r} solves box LCPs only; with friction at a contact (cone rows) "
                             "use 'exact', 'lemke' or 'enumerate'")

    def forces(self, x):
        """``lambda`` (K, S, n) at ``x`` and, as the pattern, ``c`` (K, S, n) (the pattern is identified
        again from it), whole systems per block: memory flat in K."""
        p = self.problem
        K, S, _ = x.shape
        c = x @ np.swapaxes(p.CT, 1, 2) + p.c_ext[:, None]
        n = c.shape[-1]
        lam = np.empty((K, S, n))
        step = max(1, self.BLOCK // S)
        for k in range(0, K, step):
            part = slice(k, k + step)
            out, res, status = solve_mixed(p.D[part], c[part].reshape(-1, n), p.lo[part], p.hi[part], *p.cones,
                                           solver=self.mixed_solver, polish=False)
            failed = [j for j in np.flatnonzero(status != "solved") if not status[j].startswith("solved")]
            if failed:
                bad = failed[0]
                raise SolverError(f"box-and-cone solve failed during the maxima search: {status[bad]}",
                                  status=status[bad], residual=res[bad])
            lam[part] = out.reshape(-1, S, n)
        return lam, c

    def _pattern_map(self, lam, c):
        """``lambda = P x + p`` of each sample's pattern: ``lambda`` is affine in ``c``, so the pattern's
        system at ``c = c_ext`` gives ``p`` and the columns of ``C T`` (bounds at 0) give ``P``."""
        K, S, n = lam.shape
        pr = self.problem
        g = K * S
        D = np.repeat(pr.D, S, axis=0)
        lo, hi = np.repeat(pr.lo, S, axis=0), np.repeat(pr.hi, S, axis=0)
        cb, cc = identify(pr.D, c.reshape(g, n), pr.lo, pr.hi, *pr.cones, lam.reshape(g, n))
        CT = np.repeat(pr.CT, S, axis=0)
        base = solve_patterns(D, np.repeat(pr.c_ext, S, axis=0), lo, hi, *pr.cones, cb, cc)
        zero = np.zeros_like(lo)
        cols = [solve_patterns(D, CT[:, :, a], np.where(np.isfinite(lo), zero, lo), np.where(np.isfinite(hi), zero, hi),
                               *pr.cones, cb, cc) for a in range(CT.shape[-1])]
        return np.nan_to_num(np.stack(cols, axis=-1)), np.nan_to_num(base)


class GroundSamples(Samples):
    """:class:`Samples` of systems with ground limit sets (docs/model.md section 10): each evaluation
    one cone program (:func:`frictionwrench.solvers.socp.solve_socp`). Their regions have no affine
    map (a sliding contact moves on its ellipse), so there is no region quadratic: no model ascent."""

    def __init__(self, problem, solver):
        from ..solvers.socp import available_socp_solvers

        super().__init__(problem, solver)
        if solver not in available_socp_solvers():
            raise InputError(f"solver {solver!r} does not solve cone programs; a ground with friction is solved "
                             f"by one of {available_socp_solvers()}")

    def forces(self, x):
        """``lambda`` (K, S, n) at ``x`` (the pattern: None)."""
        from ..solvers.socp import solve_socp

        p = self.problem
        K, S, _ = x.shape
        c = x @ np.swapaxes(p.CT, 1, 2) + p.c_ext[:, None]
        n = c.shape[-1]
        cones = p.cones if p.cones[0].size else None
        res = solve_socp(p.D, c.reshape(K * S, n), p.lo, p.hi, p.blocks, p.semi_axes, self.solver, cones=cones)
        if not np.all(res.success):
            bad = np.flatnonzero(~res.success)[0]
            raise SolverError(f"cone program failed during the maxima search: {res.status[bad]}",
                              status=res.status[bad], residual=res.residual[bad])
        return res.lam.reshape(K, S, n), None


def samples_of(problem, solver):
    """The :class:`Samples` kind that evaluates ``problem``'s systems."""
    if problem.has_ground:
        return GroundSamples(problem, solver)
    return (ConeSamples if problem.cones[0].size else Samples)(problem, solver)


def _ball_samples(n_a, n_directions, n_radii):
    """Points of the unit ball: ``n_directions`` unit vectors times radii ``1/n_radii .. 1``."""
    if n_a == 1:
        dirs = np.array([[1.0], [-1.0]])
    elif n_a == 2:
        ang = 2 * np.pi * np.arange(n_directions) / n_directions
        dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    else:
        dirs = np.random.default_rng(0).normal(size=(n_directions, n_a))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radii = np.arange(1, n_radii + 1) / n_radii
    return (radii[:, None, None] * dirs[None]).reshape(-1, n_a)



def _project_ball(x):
    r = np.linalg.norm(x, axis=-1, keepdims=True)
    return np.where(r > 1, x / np.maximum(r, 1e-300), x)



def _model_ascent(stack, which, x, f, iterations=8, sphere=False):
    """Move each start towards the maximizer of its region's exact quadratic while that improves.

    The maximizer ``x*`` of the region's quadratic on the sphere is tried with the points
    ``x + t (x* - x)``, ``t = 1, 1/2, .., 1/16`` (on the sphere with ``sphere``), so that a
    start also moves when ``x*`` lies beyond its region, up to the region's boundary.
    """
    ts = 0.5 ** np.arange(5)
    for _ in range(iterations):
        out = stack.evaluate(x, patterns=True)
        H, h = stack.local_quadratic(which, out[2], out[3])
        K0, P0, n0 = x.shape
        x_star = sphere_trs(H.reshape(-1, n0, n0), h.reshape(-1, n0), np.ones(K0 * P0), x.reshape(-1, n0))[0].reshape(x.shape)
        cand = x[:, :, None] + ts[:, None] * (x_star - x)[:, :, None]         # (K, P, T, n_a)
        if sphere:
            cand = cand / np.maximum(np.linalg.norm(cand, axis=-1, keepdims=True), 1e-300)
        K, P, T, n_a = cand.shape
        vals = stack.evaluate(cand.reshape(K, P * T, n_a))[which].reshape(K, P, T)
        j = np.argmax(vals, axis=2)
        f_new = np.take_along_axis(vals, j[..., None], axis=2)[..., 0]
        better = f_new > f
        if not better.any():
            break
        x = np.where(better[..., None], np.take_along_axis(cand, j[..., None, None], axis=2)[:, :, 0], x)
        f = np.where(better, f_new, f)
    return x, f



def _tangents(u):
    """The two tangents ``+-t`` (K, P, 2, 2) of the circle at the unit vectors ``u`` (K, P, 2)."""
    t = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    return np.stack([t, -t], axis=2)



def _ball_candidates(x, E, h, live):
    """Candidates (K, P, C, n_a) of a compass search of step ``h`` (K, P) in the unit ball from
    ``x`` (K, P, n_a), projected onto the ball, and which of them are exempt from the short-move
    rule of :func:`_refine` (K, P, C).

    From a point farther than ``h`` from the sphere: ``x + h e`` for the directions ``E`` (M, n_a)
    and the inward radius. From one within ``h`` of it, instead of ``E``, their parts along the
    sphere (normalized; a radial one has none: 0), the inward radius, and the point moved onto the
    sphere along its radius (exempt, and taken at most once: it is then on the sphere): outward
    moves of ``E`` would be projected away, and near an axis of ``E`` none would reach a better
    point of the sphere nearby. The last candidate of the others is ``x`` itself (never taken).
    For 2 joints the parts along the circle are the two tangents ``+-t``, whatever ``E``: those two
    (``C = 4`` where every ``live`` start (K, P) is near the circle, else ``C = M + 2``, the rest
    ``x``: the same candidates to take either way)."""
    r = np.linalg.norm(x, axis=-1, keepdims=True)
    u = x / np.maximum(r, 1e-300)
    near = 1 - r[..., 0] < h
    if x.shape[-1] == 2:                            # the parts along the circle: +-t
        along = _tangents(u)
        if (near | ~live).all():                    # (a start that no longer moves takes nothing)
            moves = along
        else:                                       # (moves of 0: x itself, never taken)
            along = np.concatenate([along, np.zeros((*x.shape[:2], len(E) - 2, 2))], axis=2)
            moves = np.where(near[..., None, None], along, E)
    else:
        along = E - np.einsum("mi,kpi->kpm", E, u)[..., None] * u[:, :, None, :]
        size = np.linalg.norm(along, axis=-1, keepdims=True)
        along = np.where(size > 1e-6, along / np.maximum(size, 1e-300), 0.0)
        moves = np.where(near[..., None, None], along, E)
    dirs = np.concatenate([moves, -u[:, :, None, :]], axis=2)
    snap = near & (1 - r[..., 0] > 1e-12)          # within a step of the sphere, not on it (round-off)
    onto = np.where(snap[..., None], u, x)
    cand = np.concatenate([x[:, :, None, :] + h[:, :, None, None] * dirs, onto[:, :, None, :]], axis=2)
    exempt = np.zeros(cand.shape[:3], dtype=bool)
    exempt[:, :, -1] = snap
    return _project_ball(cand), exempt



def _refine(stack, which, x0, f0, step, min_step=1e-10, max_iter=400, sphere=False):
    """Compass search from ``x0`` (K, P, n_a) maximizing metric ``which``, in the unit ball or,
    with ``sphere``, on the unit sphere (2 joints: along the circle).

    In the ball, a move that leaves it is projected back onto it, and from a point within a step of
    the sphere the moves are those along the sphere, the inward one and the one onto the sphere
    (:func:`_ball_candidates`). A move that changes the point by less than half the step is not
    tried (but the one onto the sphere): a nearly radial move, projected back, would let a start on
    the sphere creep towards the point where it is radial, by ever smaller gains that never halve
    the step (400 rounds where 60 suffice)."""
    K, P, n_a = x0.shape
    E = np.vstack([np.eye(n_a), -np.eye(n_a)])
    if n_a == 2 and not sphere:
        E = np.vstack([E, np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) / np.sqrt(2)])
    x, f = x0.copy(), f0.copy()
    h = np.full((K, P), step)
    for _ in range(max_iter):
        live = h > min_step
        if not live.any():
            break
        if not sphere:
            cand, exempt = _ball_candidates(x, E, h, live)
        else:
            if n_a == 2:            # the two tangent directions
                moves = _tangents(x)
            else:
                moves = np.broadcast_to(E, (K, P) + E.shape)
            cand = x[:, :, None, :] + h[:, :, None, None] * moves
            cand, exempt = cand / np.maximum(np.linalg.norm(cand, axis=-1, keepdims=True), 1e-300), False
        # only the systems with a live start are solved (the others' starts no longer move)
        rows = np.flatnonzero(live.any(axis=1))
        sub = stack if rows.size == K else stack.take(rows)
        vals = np.full(cand.shape[:3], -np.inf)
        vals[rows] = sub.evaluate(cand[rows].reshape(rows.size, -1, n_a))[which].reshape(rows.size, P, -1)
        if sub is not stack:
            stack.evaluations += sub.evaluations
        moved = np.linalg.norm(cand - x[:, :, None, :], axis=-1)
        vals = np.where((moved >= 0.5 * h[:, :, None]) | exempt, vals, -np.inf)
        j = np.argmax(vals, axis=2)
        fbest = np.take_along_axis(vals, j[..., None], axis=2)[..., 0]
        better = live & (fbest > f)
        x = np.where(better[..., None], np.take_along_axis(cand, j[..., None, None], axis=2)[:, :, 0], x)
        f = np.where(better, fbest, f)
        h = np.where(better | ~live, h, h / 2)
    return x, f



def sampled(problem, *, n_directions=None, n_radii=8, refine=3, polish=None, min_step=1e-10,
             polish_iterations=400, ascent_iterations=8, solver="exact"):
    """Maxima by sampling and refinement (see the module doc), all systems of ``problem`` together.

    Parameters
    ----------
    n_directions : int, optional
        Directions in the ball (default 180 for 2 joints, ``200 * n_a`` otherwise).
    n_radii : int
        Rings of radii ``1/n_radii, ..., 1`` (the interior is sampled too).
    refine : int
        Best samples refined per metric and system (by the region-quadratic ascent).
    polish : int, optional
        How many of the refined starts, the best ones, the compass search polishes
        (default all ``refine``).
    min_step : float
        Final step of the compass search, in the unit ball of ``x = L^T tau`` (``W = L L^T``).
    polish_iterations : int
        Largest number of compass-search iterations.
    ascent_iterations : int
        Largest number of region-quadratic ascent steps.
    solver : str
        Box-LCP backend (:func:`frictionwrench.available_solvers`).

    Systems whose finite bounds are reached nowhere on the ellipsoid (:func:`.patterns.never_binding`:
    ``mu_s >= mu_crit``) get the exact maxima of the opened system instead (method "eigen").
    """
    easy = never_binding(problem)
    if not easy.any():
        return _search(problem, n_directions, n_radii, refine, polish, min_step, polish_iterations, ascent_iterations,
                       solver)
    out = Maxima.empty(len(easy), problem.n_joints, "sampled")
    out.put(easy, eigen(problem.take(easy).opened()))
    if not easy.all():
        found = _search(problem.take(~easy), n_directions, n_radii, refine, polish, min_step, polish_iterations,
                        ascent_iterations, solver)
        out.put(~easy, found)
        out.evaluations = found.evaluations * int((~easy).sum()) // len(easy)
    return out



def _search(problem, n_directions, n_radii, refine, polish, min_step, polish_iterations, ascent_iterations, solver):
    """The sampling and refinement of :func:`_sampled` on every system of ``problem``."""
    K, n_a = problem.W.shape[:2]
    if n_directions is None:
        n_directions = 180 if n_a == 2 else 200 * n_a
    stack = samples_of(problem, solver)
    if problem.has_ground:
        ascent_iterations = 0
    samples = _ball_samples(n_a, n_directions, n_radii)
    on_sphere = np.isclose(np.linalg.norm(samples, axis=1), 1.0)
    x = np.broadcast_to(samples, (K,) + samples.shape)
    psi, omega = stack.evaluate(np.ascontiguousarray(x))
    step = 1.0 / n_radii if n_a == 1 else 2 * np.pi / n_directions if n_a == 2 else n_directions ** (-1 / (n_a - 1))
    # without an external wrench, lambda(x) = D-projection of the linear lambda_u(x) = -D^-1 C T x
    # onto the box, which contains 0, so ||lambda||_D grows along every ray: Psi_max is on the sphere
    radial = not np.any(problem.f_obj) and not problem.cones[0].size   # (the projection argument needs convex sets)
    best = {}
    for which, vals in ((0, psi), (1, omega)):
        sphere = which == 0 and radial
        if sphere:
            vals = np.where(on_sphere, vals, -np.inf)
        idx = np.argsort(-vals, axis=1)[:, :refine]
        x0 = np.take_along_axis(x, idx[..., None], axis=1)
        xm, fm = _model_ascent(stack, which, x0, np.take_along_axis(vals, idx, axis=1), ascent_iterations,
                               sphere=sphere)
        if polish is not None and polish < refine:
            keep = np.argsort(-fm, axis=1)[:, :polish]
            xm, fm = np.take_along_axis(xm, keep[..., None], axis=1), np.take_along_axis(fm, keep, axis=1)
        xr, fr = _refine(stack, which, xm, fm, step, min_step=min_step, max_iter=polish_iterations, sphere=sphere)
        j = np.argmax(fr, axis=1)
        best[which] = (fr[np.arange(K), j], np.einsum("kab,kb->ka", problem.T, xr[np.arange(K), j]))
    no_bound = np.full(K, np.nan)      # sampling certifies nothing
    return Maxima(best[0][0], best[1][0], best[0][1], best[1][1], "sampled", stack.evaluations // K, no_bound,
                  no_bound)


#: names of the options of the method "sampled" (the keyword arguments of its function)
SAMPLED_OPTIONS = tuple(inspect.signature(sampled).parameters)[1:]
