"""``simulate``: Moreau-Jean time stepping of a push (docs/simulation.md).

Two engines solve the same step (:mod:`._step`): ``"compiled"`` (default) runs the whole loop in
compiled code with its own solver (:mod:`._nsgs`) and hands a step whose residual stays above the
acceptance back to the reference solver; ``"reference"`` solves every step's contact problem with
frictionwrench's instantaneous solvers (:func:`frictionwrench.solve_box_lcp` for box rows,
:func:`frictionwrench.solvers.mixed.solve_mixed` with Coulomb pairs), one Python step at a time.
"""

import numpy as np

from .._checks import as_scalar, as_vector
from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp
from ..solvers.mixed import solve_mixed
from . import _loop
from ._nsgs import residual as step_residual
from ._step import BOX_ROW, CONE, DISK_PAIR
from .scene import build_scene
from .torques import evaluate, torque_profile
from .trajectory import Trajectory

ENGINES = ("compiled", "reference")
#: steps per compiled call between two progress reports
CHUNK = 2000


def check_step(duration, dt, theta, record_every):
    """``(n_steps, dt, theta, every)`` checked: ``duration / dt`` steps (rounded to the nearest
    integer: a duration a whole number of steps to 1e-9), theta in [1/2, 1]."""
    duration = as_scalar("duration", duration, positive=True)
    dt = as_scalar("dt", dt, positive=True)
    theta = as_scalar("theta", theta)
    if not 0.5 <= theta <= 1.0:
        raise InputError(f"theta must lie in 0.5 .. 1 (1: implicit Euler, 0.5: the midpoint), got {theta}")
    n = int(round(duration / dt))
    if n < 1 or abs(n * dt - duration) > 1e-9 * duration:
        raise InputError(f"duration / dt must be a whole number of steps >= 1, got duration = {duration:g} s, "
                         f"dt = {dt:g} s ({duration / dt:g} steps)")
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InputError(f"record_every must be an integer >= 1, got {record_every!r}")
    if n % record_every:
        raise InputError(f"record_every = {record_every} must divide the {n} steps")
    return n, dt, theta, int(record_every)


def simulate(task, q0, torques, duration, dt, *, v0=None, scenario=2, theta=1.0, restitution=0.0, geometry=None,
             object_velocity=None, gamma=0.5, record_every=1, engine="compiled", tol=1e-12, max_iter=5000,
             progress=None):
    """Simulate ``task`` from ``q0`` under ``torques`` for ``duration`` s with steps of ``dt`` s.

    Parameters
    ----------
    task : PushingTask
    q0 : (n_s,) initial configuration (m, m, rad, rad ...); ``v0`` (n_s,) its velocities (default rest)
    torques : constant (n_a,), a table, or a callable ``tau(t, q, v)`` (:func:`.torques.torque_profile`), N m
    duration, dt : s; ``duration / dt`` a whole number of steps
    scenario : {1, 2, 3} the wheels of docs/model.md section 3
    theta : float in [1/2, 1], the theta-method's weight (1: Moreau-Jean's implicit Euler)
    restitution : Newton's coefficient at the object contacts, 0..1
    geometry : :class:`~frictionwrench.model.shapes.Geometry` (shape, link radius, obstacles, mu_ground)
    object_velocity : (3,) the object's initial twist (m/s, m/s, rad/s), default rest
    gamma : contacts close when ``g + gamma dt dg/dt <= 0`` (Siconos' default 1/2)
    record_every : keep every k-th step
    engine : ``"compiled"`` or ``"reference"`` (module docstring)
    tol, max_iter : the step solver's residual (per block, against its own terms) and sweep limit;
        a step is accepted at ``1e3 tol`` (else solved by the reference solver, else SolverError)
    progress : callable ``progress(done, total)`` or None

    Returns
    -------
    Trajectory
    """
    run = _Run(task, q0, torques, duration, dt, v0, scenario, theta, restitution, geometry, object_velocity,
               gamma, record_every, engine, tol, max_iter)
    run.go(progress)
    return run.trajectory()


class _Run:
    """The state, records and loop of one simulation."""

    def __init__(self, task, q0, torques, duration, dt, v0, scenario, theta, restitution, geometry, object_velocity,
                 gamma, record_every, engine, tol, max_iter):
        if engine not in ENGINES:
            raise InputError(f"engine must be one of {ENGINES}, got {engine!r}")
        if task.ground is not None and scenario != 1:
            raise InputError(f"the simulation models the paper's wheels only, not a ground of {task.ground.model} "
                             "friction (docs/model.md section 10): give the problem a [wheels] table, or simulate "
                             "scenario 1 (no ground friction)")
        self.scene = sc = build_scene(task, q0, scenario, geometry, restitution)
        self.n_steps, self.dt, self.theta, self.every = check_step(duration, dt, theta, record_every)
        n = task.snake.n_dof
        self.n = n
        q0 = task.snake.check_q(q0, "q0")
        v0 = np.zeros(n) if v0 is None else task.snake.check_q(v0, "v0")
        V0 = np.zeros(3) if object_velocity is None else as_vector("object_velocity", object_velocity, 3)
        if v0.ndim != 1:
            raise InputError(f"v0 must have shape ({n},), got {v0.shape}")
        self.tt, self.tv, self.callback = torque_profile(torques, task.snake.n_joints)
        self.engine, self.gamma = engine, as_scalar("gamma", gamma, nonnegative=True)
        self.tol, self.max_iter = as_scalar("tol", tol, positive=True), int(max_iter)
        self.state = np.concatenate([q0, v0, sc.X0, V0])
        S, W = sc.n_slots, sc.n_wheels
        rows = self.n_steps // self.every + 1
        self.rec = np.full((rows, 1 + 2 * n + 6), np.nan)
        self.rec_lam, self.rec_wh = np.zeros((rows, S, 2)), np.zeros((rows, W + 2))
        self.rec_slip, self.rec_st = np.zeros((rows, W)), np.zeros((rows, S + W + 1), np.int8)
        self.rec_E, self.rec_res = np.zeros((rows, 5)), np.zeros(rows)
        self.warm, self.acc = np.zeros((S + W + 1, 2)), np.zeros(5)
        self.ghost = sc.initial_penetration(q0).copy()
        self.rec[0, 0], self.rec[0, 1:] = 0.0, self.state
        self.acc[_loop.KINETIC] = _kinetic0(task, self.state, n)
        self.rec_E[0] = self.acc
        self.done = 0
        self.options = {"duration": float(duration), "dt": self.dt, "theta": self.theta, "scenario": sc.scenario,
                        "restitution": float(restitution), "gamma": self.gamma, "record_every": self.every,
                        "engine": engine, "steps": self.n_steps, "mu": task.mu,
                        "initially_inside": [name for name, g in zip(sc.slot_names(), self.ghost) if g]}

    def _tables(self):
        if self.callback is None:
            return self.tt, self.tv
        t = self.done * self.dt + self.theta * self.dt
        n = self.n
        tau = evaluate(self.callback, t, self.state[:n], self.state[n:2 * n], self.tv.shape[1])
        return np.zeros(1), tau[None]

    def _advance(self, count):
        sc = self.scene
        tt, tv = self._tables()
        return _loop.advance(self.state, 0.0, self.dt, self.theta, self.gamma, count, self.done, self.every, tt, tv,
                             sc.links, sc.misc, sc.wheels, sc.body, sc.obstacles, self.warm, self.acc, self.ghost,
                             self.tol,
                             self.max_iter, self.rec, self.rec_lam, self.rec_wh, self.rec_slip, self.rec_st,
                             self.rec_E, self.rec_res)

    def go(self, progress=None):
        while self.done < self.n_steps:
            if self.engine == "compiled":
                count = 1 if self.callback is not None else min(CHUNK, self.n_steps - self.done)
                taken, err = self._advance(count)
                self.done += taken
                if taken < count:
                    self.reference_step(err)
            else:
                self.reference_step(None)
            if progress is not None:
                progress(self.done, self.n_steps)

    def reference_step(self, compiled_error):
        """One step with the contact problem solved by the library's solvers, recorded as the loop does."""
        sc, dt = self.scene, self.dt
        tt, tv = self._tables()
        self.ws = _loop.workspace(self.n, sc.n_slots, sc.n_wheels)
        begun = _loop.begin(self.state, self.done * dt, dt, self.theta, self.gamma, tt, tv, sc.links, sc.misc,
                            sc.wheels, sc.body, sc.obstacles, self.warm, self.ws, self.ghost)
        ws = self.ws
        P, err = solve_reference(begun[1], begun[2], begun[0], ws[1], ws[2], ws[3], ws[4], self.tol)
        if not err <= self.tol * 1e3:
            extra = "" if compiled_error is None else f" (the compiled solver's residual: {compiled_error:.3g})"
            raise SolverError(f"the contact problem of step {self.done} (t = {self.done * dt:g} s) has no accepted "
                              f"solution: residual {err:.3g}{extra}", status="failed", residual=err)
        self.finish_step(begun, P, err)

    def finish_step(self, begun, P, err):
        """Apply the impulses ``P`` of the step ``begun`` (:func:`._loop.begin`'s output) and record it."""
        sc, dt, ws = self.scene, self.dt, self.ws
        R, W, c, MiAt, vf, Vf, M, h = begun[:8]
        ws[9][:R] = P
        S, nw = sc.n_slots, sc.n_wheels
        st, lam = np.zeros(S + nw + 1, np.int8), np.zeros((S, 2))
        wh, gr, slip = np.zeros(nw), np.zeros(2), np.zeros(nw)
        _loop.finish(self.state, dt, self.theta, R, ws, MiAt, vf, Vf, M, h, sc.links, sc.misc, sc.wheels, sc.body,
                     self.warm, self.acc, st, lam, wh, gr, slip)
        self.done += 1
        if self.done % self.every == 0:
            j = self.done // self.every
            self.rec[j, 0], self.rec[j, 1:] = self.done * dt, self.state
            self.rec_lam[j], self.rec_wh[j, :nw], self.rec_wh[j, nw:] = lam, wh, gr
            self.rec_slip[j], self.rec_st[j], self.rec_E[j], self.rec_res[j] = slip, st, self.acc, err

    def trajectory(self):
        n = self.n
        rec = self.rec
        return Trajectory(rec[:, 0], rec[:, 1:1 + n], rec[:, 1 + n:1 + 2 * n], rec[:, 1 + 2 * n:4 + 2 * n],
                          rec[:, 4 + 2 * n:], np.concatenate([self.rec_lam.reshape(len(rec), -1), self.rec_wh], 1),
                          self.rec_st, self.rec_slip, self.rec_E, self.rec_res, self.scene, self.options)


def solve_reference(W, c, R, btype, bpar, lo, hi, tol):
    """``(P, residual)`` of one step's problem by :func:`solve_box_lcp` or ``solve_mixed``; the residual
    is the step solver's (:func:`._nsgs.residual`), so both engines are judged alike."""
    if R == 0:
        return np.zeros(0), 0.0
    bt = btype[:R]
    if np.any(bt == DISK_PAIR):
        raise InputError("the reference engine has no solver for the object's ground friction (mu_ground > 0): "
                         "use engine='compiled'")
    if np.any(bt == CONE):
        normal = np.flatnonzero(_pair_start(bt))
        lam, _, _ = solve_mixed(W[None], c[None], lo[None, :R], hi[None, :R], normal, normal + 1,
                                     bpar[normal])
        P = lam[0]
    else:
        P = solve_box_lcp(W, c, lo[:R], hi[:R], solver="exact").lam
    return P, step_residual(W, c, R, btype, bpar, lo, hi, np.nan_to_num(P, nan=np.inf))


def _pair_start(bt):
    """True at the first row of each Coulomb pair (pairs are consecutive rows of type CONE)."""
    start = np.zeros(bt.size, bool)
    r = 0
    while r < bt.size:
        if bt[r] == BOX_ROW:
            r += 1
            continue
        start[r] = bt[r] == CONE
        r += 2
    return start


def _kinetic0(task, state, n):
    q, v, V = state[:n], state[n:2 * n], state[2 * n + 3:]
    return 0.5 * v @ task.snake.mass_matrix(q) @ v + 0.5 * V @ task.obj.inertia_matrix @ V

