"""Many simulations in one call: postures, torque profiles and friction coefficients (docs/simulation.md).

``engine="compiled"``: each simulation's loop is one compiled call that releases the GIL, so
``workers`` threads run the batch on as many cores. ``engine="reference"``: the batch advances
step by step together, every step's contact problems solved in one batched call of
:func:`frictionwrench.solve_box_lcp` (the members with the same rows grouped), the vectorized path
of the instantaneous solver. Either way member ``k`` equals ``simulate`` of its own inputs.
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp
from . import _loop
from ._nsgs import residual as step_residual
from ._step import BOX_ROW
from .simulate import _Run, solve_reference


def simulate_batch(task, q0, torques, duration, dt, *, mu=None, v0=None, workers=2, engine="compiled",
                   progress=None, **options):
    """Simulate ``K`` pushes: ``q0`` (K, n_s); ``torques`` one profile for all, or a Python list of K
    profiles, one per member (each as :func:`frictionwrench.simulate` takes it); ``mu`` None, a float or
    (K,) wheel friction coefficients
    (scenario 2); ``v0`` None or (K, n_s). Other keywords as :func:`frictionwrench.simulate`.
    Returns a list of K :class:`~frictionwrench.simulation.Trajectory`."""
    q0 = task.snake.check_q(q0, "q0")
    q0 = q0[None] if q0.ndim == 1 else q0
    K = len(q0)
    if isinstance(torques, list) and len(torques) == K and not any(np.isscalar(t) for t in torques):
        per_torque = torques
    else:
        per_torque = [torques] * K
    mus = np.broadcast_to(np.asarray(task.mu if mu is None else mu, dtype=float), (K,))
    v0s = [None] * K if v0 is None else list(task.snake.check_q(v0, "v0").reshape(K, -1))
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    runs = [_Run(task.with_(mu=float(mus[k])), q0[k], per_torque[k], duration, dt, v0s[k],
                 options.get("scenario", 2), options.get("theta", 1.0), options.get("restitution", 0.0),
                 options.get("geometry"), options.get("object_velocity"), options.get("gamma", 0.5),
                 options.get("record_every", 1), engine, options.get("tol", 1e-12), options.get("max_iter", 5000))
            for k in range(K)]
    if engine == "compiled":
        done = [0]

        def one(run):
            run.go()
            done[0] += 1
            return run

        if workers == 1 or K == 1:
            for run in runs:
                one(run)
                if progress is not None:
                    progress(done[0], K)
        else:
            with ThreadPoolExecutor(workers) as pool:
                for _ in pool.map(one, runs):
                    if progress is not None:
                        progress(done[0], K)
    else:
        _reference_batch(runs, progress)
    return [run.trajectory() for run in runs]


def _reference_batch(runs, progress):
    """All members step by step; each step's box problems solved together per row layout."""
    n_steps = runs[0].n_steps
    for g in range(n_steps):
        begun = [_begin(run) for run in runs]
        groups = {}
        for k, b in enumerate(begun):
            R, btype = b[0], b[-1]
            groups.setdefault((R, tuple(btype[:R])), []).append(k)
        solved = {}
        for (R, layout), members in groups.items():
            if R and all(t == BOX_ROW for t in layout):
                D = np.stack([begun[k][1] for k in members])
                c = np.stack([begun[k][2] for k in members])
                lo = np.stack([runs[k].ws[3][:R] for k in members])
                hi = np.stack([runs[k].ws[4][:R] for k in members])
                P = solve_box_lcp(D, c, lo, hi, solver="exact").lam
                for i, k in enumerate(members):
                    ws = runs[k].ws
                    solved[k] = (P[i], step_residual(begun[k][1], begun[k][2], R, ws[1], ws[2], ws[3], ws[4],
                                                     np.nan_to_num(P[i], nan=np.inf)))
            else:
                for k in members:
                    ws = runs[k].ws
                    solved[k] = solve_reference(begun[k][1], begun[k][2], R, ws[1], ws[2], ws[3], ws[4], runs[k].tol)
        for k, run in enumerate(runs):
            P, err = solved[k]
            if not err <= run.tol * 1e3:
                raise SolverError(f"member {k}: the contact problem of step {g} has no accepted solution: residual "
                                  f"{err:.3g}", status="failed", residual=err)
            run.finish_step(begun[k], P, err)
        if progress is not None:
            progress(g + 1, n_steps)


def _begin(run):
    sc, dt = run.scene, run.dt
    tt, tv = run._tables()
    run.ws = _loop.workspace(run.n, sc.n_slots, sc.n_wheels)
    out = _loop.begin(run.state, run.done * dt, dt, run.theta, run.gamma, tt, tv, sc.links, sc.misc, sc.wheels,
                      sc.body, sc.obstacles, run.warm, run.ws, run.ghost)
    return out + (run.ws[1],)
