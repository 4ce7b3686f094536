"""Posture optimization: the joint angles, within the joint range, that maximize ``Psi_max`` or ``Omega_max``.

Multi-start local search: a scrambled Sobol design of the joint range (seeded) is
swept (:func:`~frictionwrench.sweep`, the sweep's maxima settings); its ``starts``
best samples, at least :data:`SPACING` apart, start bounded Nelder-Mead searches
(``scipy.optimize.minimize``; derivative free and local: the maxima are only
piecewise smooth in the joints, eqs. 32-34, with many local maxima), one task each
on Dask when a client is given. The value at the best posture found is then
recomputed exactly as ``frictionwrench maxima`` does
(:func:`~frictionwrench.maxima` of the assembled system, default settings), and that
is the value reported. The end of every search and the best design sample are ranked
by that value, so the result is never below the value ``maxima`` gives any of them.
"""

from dataclasses import dataclass

import numpy as np

from ..contact import ContactSystem
from ..errors import InputError
from ..io.grid import MAX_CONFIGURATIONS
from ..metrics import maxima
from ..model.task import check_scenario
from .sampling import SampleSource, joint_limits
from .sweep import sweep

OBJECTIVES = ("psi", "omega")

#: smallest distance between starts, in units of the joint range (see :func:`diverse_best`)
SPACING = 0.25

#: edge of the initial simplex of a local search, in units of the joint range
INITIAL_STEP = 0.05


@dataclass
class PostureOptimum:
    """``joints_deg`` (n_a,) deg; ``value`` of ``objective`` (W/s) and both maxima (W/s) there, as
    :func:`~frictionwrench.maxima` gives them; ``evaluations``: configurations evaluated;
    ``starts``: per local search, its start, end (deg) and objective there (sweep settings)."""

    joints_deg: np.ndarray
    value: float
    objective: str
    psi_max: float
    omega_max: float
    evaluations: int
    starts: list

    def to_dict(self):
        return {"joints": [float(v) for v in self.joints_deg], "value": float(self.value),
                "objective": self.objective, "psi_max": float(self.psi_max), "omega_max": float(self.omega_max),
                "evaluations": int(self.evaluations)}


def design_size(design, starts):
    """The number of design samples: ``design``, default ``max(64, 16 starts)``; at most
    :data:`~frictionwrench.io.grid.MAX_CONFIGURATIONS` (the design is swept in one batch, held in
    memory) and at least ``starts`` (each search starts from a design sample)."""
    for name, v in (("starts", starts), ("design", design)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1):
            raise InputError(f"{name} must be a positive integer, got {v!r}")
    size = max(64, 16 * int(starts)) if design is None else int(design)
    if size > MAX_CONFIGURATIONS:
        raise InputError(f"the design has {size:.3g} samples ({'--design' if design else '16 --starts'}): at most "
                         f"{MAX_CONFIGURATIONS:.0e} are swept in one batch; give fewer")
    if starts > size:
        raise InputError(f"starts={starts} local searches need as many design samples, the design has {size}")
    return size


def _objective_values(problem, scenario, mu, objective, joints):
    r = sweep(problem, scenario, mu=mu, configurations=np.atleast_2d(joints))
    return r.psi_max if objective == "psi" else r.omega_max


def diverse_best(points, values, k, lower, upper, spacing=SPACING):
    """Indices of up to ``k`` best points, each at least ``spacing`` (in units of the joint range)
    from the better ones taken (the nearest better points lie in the same basin), best first;
    the rest of the ``k`` by value if too few are that far apart."""
    order = np.argsort(-values, kind="stable")
    u = (points - lower) / np.where(upper > lower, upper - lower, 1.0)
    taken = []
    for i in order:
        if len(taken) == k:
            break
        if all(np.linalg.norm(u[i] - u[j]) >= spacing for j in taken):
            taken.append(i)
    taken += [i for i in order if i not in taken][:k - len(taken)]
    return np.array(taken)


def local_search(problem, scenario, mu, objective, x0, lower, upper, max_evaluations):
    """One bounded Nelder-Mead search from ``x0`` (deg); returns ``(x, value, evaluations, status)``."""
    from scipy.optimize import minimize

    count = [0]

    def f(x):
        count[0] += 1
        return -float(_objective_values(problem, scenario, mu, objective, np.clip(x, lower, upper))[0])

    x0 = np.asarray(x0, float)
    step = INITIAL_STEP * (upper - lower)
    simplex = np.vstack([x0, x0 + np.diag(np.where(x0 + step <= upper, step, -step))])
    res = minimize(f, x0, method="Nelder-Mead", bounds=list(zip(lower, upper)),
                   options={"initial_simplex": simplex, "xatol": 1e-6, "fatol": 1e-15, "maxfev": max_evaluations})
    x = np.clip(res.x, lower, upper)
    return x, -float(res.fun), count[0], str(res.message)


def optimize_posture(problem, scenario, objective="psi", *, mu=None, starts=8, design=None, seed=0,
                     max_evaluations=None, client=None):
    """The posture maximizing ``Psi_max`` (``objective="psi"``) or ``Omega_max`` within the joint range.

    Parameters
    ----------
    problem : Problem
    scenario : {1, 2, 3}
    objective : {"psi", "omega"}
    mu : float, optional
        Overrides the problem's friction coefficient.
    starts : int
        Local searches, from the best samples of the design.
    design : int or array_like (S, n_a), optional
        Sobol samples of the joint range to sweep (default ``max(64, 16 starts)``), or
        explicit postures (deg).
    seed : int
        Seed of the Sobol design.
    max_evaluations : int, optional
        Objective evaluations per local search (default ``200 n_a``).
    client : distributed.Client, optional
        Run the local searches as Dask tasks.

    Returns
    -------
    PostureOptimum
    """
    scenario = check_scenario(scenario)
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if max_evaluations is not None and (isinstance(max_evaluations, bool) or
                                        not isinstance(max_evaluations, (int, np.integer)) or max_evaluations < 1):
        raise InputError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    mu = float(problem.task.mu if mu is None else mu)
    lower, upper = joint_limits(problem)
    max_evaluations = max_evaluations or 200 * lower.size
    points = _design_points(design, starts, seed, lower, upper)
    values = _objective_values(problem, scenario, mu, objective, points)
    order = diverse_best(points, values, starts, lower, upper)
    args = [(problem, scenario, mu, objective, points[i], lower, upper, max_evaluations) for i in order]
    if client is None:
        found = [local_search(*a) for a in args]
    else:
        found = client.gather([client.submit(local_search, *a, pure=False) for a in args])
    evaluations = len(points) + sum(f[2] for f in found)
    runs = [{"start": points[i].tolist(), "joints": x.tolist(), "value": v, "evaluations": e, "status": s}
            for i, (x, v, e, s) in zip(order, found)]
    # the candidates (every search's end and the best design sample) are ranked by the values
    # maxima gives them (the searches used the sweep's settings, which may rank them otherwise)
    candidates = np.vstack([x for x, _, _, _ in found] + [points[order[0]]])
    q = np.hstack([np.zeros((len(candidates), 3)), np.radians(candidates)])
    m = maxima(ContactSystem.assemble(problem.task.with_(mu=mu), q, scenario))
    j = int(np.argmax(m.psi_max if objective == "psi" else m.omega_max))
    return PostureOptimum(np.asarray(candidates[j], float), float(getattr(m, f"{objective}_max")[j]), objective,
                          float(m.psi_max[j]), float(m.omega_max[j]), evaluations + len(candidates), runs)


def _design_points(design, starts, seed, lower, upper):
    """The postures (S, n_a) in deg whose best start the searches: a Sobol design of ``design``
    samples (default :func:`design_size`), or the given postures (within the joint range)."""
    if design is None or isinstance(design, (int, np.integer)):
        size = design_size(design, starts)
        return SampleSource(size, "sobol", seed, lower, upper).configurations(0, size)
    points = np.atleast_2d(np.asarray(design, float))
    if points.shape[1] != lower.size or np.any(points < lower) or np.any(points > upper):
        raise InputError(f"design postures must have {lower.size} joint angles within {lower[0]}..{upper[0]} deg")
    return points
