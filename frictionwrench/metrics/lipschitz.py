"""Method "lipschitz": maxima with certified upper bounds from the Lipschitz continuity of the forces.

The forces at a torque minimize ``1/2 lambda^T D lambda + c^T lambda`` over a convex set ``K`` (box
rows, the ground's ellipses and ellipsoids: docs/model.md sections 3 and 10), with ``D = A M^-1 A^T``
and ``c = A M^-1 b``, ``b = (B tau, f_obj)``. The objective is ``||z + M^-1/2 b||^2 / 2`` up to a
constant, ``z = M^-1/2 A^T lambda``, so ``z`` is the Euclidean projection of ``-M^-1/2 b`` onto the
convex set ``M^-1/2 A^T K``: nonexpansive. In the ball coordinates ``x`` of the torque ellipsoid
(``tau = T x``, ``||M_s^-1/2 B T dx|| = ||dx||``), ``z`` is therefore 1-Lipschitz, and so are
``sqrt(Psi) = ||z||`` and ``sqrt(Omega) = ||I_obj^-1/2 (G lambda + f_obj)||`` (the object's block of
``z`` shifted). For ``x`` in a cube of centre ``c`` and half-side ``h``, within the ball, and ``p``
the point of the ball nearest ``c``: ``||x - p|| <= ||x - c|| <= h sqrt(n_a)``, so
``sqrt(f(x)) <= sqrt(f(p)) + h sqrt(n_a)``. As the set contains 0, also ``||z|| <= ||M^-1/2 b||``:
``Psi <= ||x||^2 + phi^2`` and ``sqrt(Omega) <= sqrt(||x||^2 + phi^2) + phi``, ``phi^2 = f_obj^T I_obj^-1
f_obj``, which closes the plateaus where every contact sticks. Without an external wrench ``Psi`` does
not decrease along rays from 0 (:mod:`.sampled`), so only the cubes that meet the sphere are kept.

Branch and bound on such cubes: every cube whose bound exceeds the best value found by the relative
``rtol`` is split in ``2^n_a``; the search stops when none is left (the bound then within ``rtol``)
or after ``max_evaluations`` solves per configuration (the bound then what was reached). The best
points are polished by the compass search of :mod:`.sampled`. No object friction (its cone makes
the problem nonconvex: method "sampled").
"""

import numpy as np

from ..errors import InputError
from .result import Maxima
from .sampled import _refine, samples_of

#: relative round-off allowed to the a priori bounds (the computed metrics carry some)
ROUNDOFF = 1e-12


def lipschitz(problem, *, rtol=1e-3, max_evaluations=20000, solver="exact", min_step=1e-10):
    """Maxima with certified upper bounds (see the module doc), all systems of ``problem`` together.

    Parameters
    ----------
    rtol : float
        Relative gap ``(upper - found) / found`` at which a configuration's search stops.
    max_evaluations : int
        Largest number of solves per configuration and metric (the bound is then the one reached).
    solver : str
        Backend of each solve (``frictionwrench.solvers.socp`` with a ground, else the box-LCP ones).
    min_step : float
        Final step of the compass search that polishes the best points (ball coordinates).
    """
    if problem.cones[0].size:
        raise InputError("maxima method 'lipschitz' needs a convex problem; friction cones at the contacts make it "
                         "nonconvex: use method 'sampled'")
    stack = samples_of(problem, solver)
    K, n_a = problem.K, problem.n_joints
    out = Maxima.empty(K, n_a, "lipschitz")
    phi2 = float(problem.f_obj @ problem.Ioi @ problem.f_obj)
    for which, name in ((0, "psi"), (1, "omega")):
        best, x_best, upper, _ = _branch_and_bound(stack, which, K, n_a, rtol, max_evaluations, phi2)
        xr, fr = _refine(stack, which, x_best[:, None], best[:, None], 1.0 / 64, min_step=min_step)
        getattr(out, f"{name}_max")[:] = fr[:, 0]
        getattr(out, f"tau_{name}_max")[:] = np.einsum("kab,kb->ka", problem.T, xr[:, 0])
        getattr(out, f"{name}_max_upper")[:] = np.maximum(upper, fr[:, 0])
    out.evaluations = stack.evaluations // max(K, 1)
    return out


def _branch_and_bound(stack, which, K, n_a, rtol, budget, phi2):
    """Best values (K,), their points (K, n_a), certified upper bounds (K,) and the solves per
    configuration, of metric ``which`` over the unit ball."""
    per_side = max(2, int(np.ceil(64 ** (1 / n_a))))           # about 64 first cubes (at least 2 per side)
    h0 = 1.0 / per_side
    axis = -1 + h0 * (2 * np.arange(per_side) + 1)
    centres = np.stack(np.meshgrid(*([axis] * n_a), indexing="ij"), axis=-1).reshape(-1, n_a)
    root = np.sqrt(n_a)
    owner = np.repeat(np.arange(K), len(centres))
    c = np.tile(centres, (K, 1))
    h = np.full(len(c), h0)
    best = np.full(K, -np.inf)
    x_best = np.zeros((K, n_a))
    closed = np.full(K, -np.inf)     # the largest bound of the cubes not split further
    used = np.zeros(K, dtype=np.int64)
    while True:
        norm = np.linalg.norm(c, axis=1)
        inside = norm - h * root <= 1.0                           # cubes that meet the ball
        if which == 0 and phi2 == 0:
            inside &= norm + h * root >= 1.0                      # (Psi: the sphere)
        owner, c, h = owner[inside], c[inside], h[inside]
        p = c / np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1.0)
        f = _evaluate(stack, which, owner, p, K)
        used += np.bincount(owner, minlength=K)
        better = np.full(K, -np.inf)
        np.maximum.at(better, owner, f)
        for k in np.flatnonzero(better > best):
            j = np.flatnonzero((owner == k) & (f == better[k]))[0]
            best[k], x_best[k] = f[j], p[j]
        reach2 = (np.minimum(1.0, norm[inside] + h * root) ** 2 + phi2) * (1 + ROUNDOFF)   # ||M^-1/2 b||^2 in the cube
        prior = reach2 if which == 0 else (np.sqrt(reach2) + np.sqrt(phi2)) ** 2
        bound = np.minimum((np.sqrt(np.maximum(f, 0.0)) + h * root) ** 2, prior)
        open_ = bound > best[owner] * (1 + rtol)
        # a configuration whose open cubes would exceed the budget stops: its bound is the one reached
        want = used + np.bincount(owner[open_], minlength=K) * 2 ** n_a
        split = open_ & (want <= budget)[owner]
        np.maximum.at(closed, owner[~split], bound[~split])
        if not split.any():
            return best, x_best, np.maximum(closed, best), used
        owner, c, h = owner[split], c[split], h[split] / 2
        signs = np.stack(np.meshgrid(*([[-1.0, 1.0]] * n_a), indexing="ij"), axis=-1).reshape(-1, n_a)
        c = (c[:, None] + h[:, None, None] * signs).reshape(-1, n_a)
        owner, h = np.repeat(owner, len(signs)), np.repeat(h, len(signs))


def _evaluate(stack, which, owner, p, K):
    """Metric ``which`` at the points ``p`` (P, n_a) of the configurations ``owner`` (P,), one solve
    call: the points grouped by configuration, padded to equal counts."""
    counts = np.bincount(owner, minlength=K)
    rows = np.flatnonzero(counts)
    width = counts.max()
    order = np.argsort(owner, kind="stable")
    slot = np.arange(len(p)) - np.repeat(np.cumsum(counts) - counts, counts)
    x = np.zeros((rows.size, width, p.shape[1]))
    where = np.searchsorted(rows, owner[order])
    x[where, slot] = p[order]
    sub = stack if rows.size == K else stack.take(rows)
    vals = sub.evaluate(x)[which]
    if sub is not stack:
        stack.evaluations += sub.evaluations
    f = np.empty(len(p))
    f[order] = vals[where, slot]
    return f
