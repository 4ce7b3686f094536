"""Contact forces of a ContactSystem for given joint torques (docs/model.md section 3).

The box LCP ``w = D lambda + c``, ``0 <= lambda_c _|_ w_c >= 0``, wheels in
``[-b_k, b_k]`` (scenario 2) or free (scenario 3), is solved by
:func:`frictionwrench.solve_box_lcp`; the accelerations follow from eq. 14.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp
from .system import ContactSystem


@dataclass
class ContactSolution:
    """Contact forces and motion for one torque, or many (the leading axes of the torques).

    ``lam`` (N), ``w`` (constraint accelerations), ``qdd`` (snake), ``a_obj`` (object,
    ``[ax, ay, alpha]`` at its COM in {N}), the invariant lengths (W/s), ``contact``
    (``"active"`` when ``lambda_c > 0``, ``"bilateral"`` for a point contact), ``wheels``
    (``"stick"``, ``"slide+"``: ``lambda_k = +b_k``, the link slides along ``+t_k``,
    ``"slide-"``), the natural-map ``kkt_residual`` (N, the largest ``|lam_i - clip(lam_i - w_i, lo_i,
    hi_i)|``) and the ``relative_residual`` that accepted the answer (dimensionless: each row against
    its own terms, :func:`frictionwrench.solvers.row_residuals`). With several contacts, friction or
    obstacles (docs/model.md section 9) ``contact`` is a list with one state per contact
    (``"separated"``, ``"stick"``, ``"slide+"``: ``lambda_t = +mu lambda_n``, ``w_t <= 0``,
    ``"slide-"`` for ``mu > 0``; ``"active"`` or ``"separated"`` for a frictionless contact).
    With a ground of coulomb or limit-surface friction (docs/model.md section 10) ``wheels`` is
    empty and ``ground`` holds one state per ground contact, ``"stick"`` or ``"slide"`` (None for
    wheels); ``lam`` then has the object contact rows, then ``f_t, f_n`` (N) and, for limit
    surfaces, ``m`` (N m) of each ground contact in link order (:attr:`ContactSystem.row_names`).
    """

    lam: np.ndarray
    w: np.ndarray
    qdd: np.ndarray
    a_obj: np.ndarray
    lambda_norm2: object
    a_obj_norm2: object
    f_norm2: object
    contact: object
    wheels: object
    kkt_residual: object
    status: object
    solver: str
    relative_residual: object = None
    ground: object = None

    def to_dict(self):
        """JSON-ready dict of a single solution (the ``frictionwrench solve --json`` keys)."""
        return {
            "lambda": np.asarray(self.lam).tolist(),
            "a_obj": np.asarray(self.a_obj).tolist(),
            "lambda_norm2": float(self.lambda_norm2),
            "a_obj_norm2": float(self.a_obj_norm2),
            "f_norm2": float(self.f_norm2),
            "contact": self.contact if isinstance(self.contact, str) else list(map(str, self.contact)),
            "wheels": list(self.wheels),
            **({} if self.ground is None else {"ground": list(self.ground)}),
            "kkt_residual": float(self.kkt_residual),
            "relative_residual": float(self.relative_residual),
            "status": self.status,
            "solver": self.solver,
        }


def _wheel_states(lam, w, lo, hi, scale):
    """'stick' inside the box or at a bound with zero sliding acceleration, else the slide sign."""
    at_bound = (lam <= lo) | (lam >= hi)
    sliding = at_bound & (np.abs(w) > 1e-9 * scale)
    return np.where(~sliding, "stick", np.where(w < 0, "slide+", "slide-"))


def solve_contact(system: ContactSystem, tau, solver="exact", *, fallback=True, **options):
    """Contact forces for torques ``tau`` (N m), docs/model.md section 3.

    ``tau``: (n_a,) or (N, n_a) for one system; (K, n_a) or (K, N, n_a) for a batch of K
    (one or N torques per configuration). The results have the leading axes of ``tau``.
    A backend whose answer is not accepted (status not ``"solved"``) is replaced by
    ``exact`` when ``fallback`` is true; if that fails too, :class:`SolverError` is raised
    with the status and residual, so a wrong answer is never returned silently.

    A system with ground friction (scenario 2 with a coulomb or limit-surface ground,
    ``system.has_ground``, docs/model.md section 10) is solved as a cone program
    (:func:`frictionwrench.solvers.socp.solve_socp`; ``solver`` one of its backends, ``"exact"``
    by default), with friction at the object as well by its fixed point on the normal forces.

    A system with friction at a contact (``system.has_cones``, docs/model.md section 9) is
    solved as one mixed problem of box rows and cone rows (:func:`frictionwrench.solvers.mixed.
    solve_mixed`): ``solver`` ``"exact"`` (default) or ``"lemke"`` for Lemke's method on its LCP
    followed by the exact pattern solve, ``"enumerate"`` for every state pattern;
    ``kkt_residual`` and ``relative_residual`` are then those of the box rows and the cone rows
    together, a cone row judged as a box row with the bounds ``[-mu lambda_n, mu lambda_n]``
    (:mod:`frictionwrench.solvers.cone`).
    """
    if not isinstance(system, ContactSystem):
        raise InputError(f"system must be a ContactSystem, got {type(system).__name__}")
    tau = system.check_tau(tau)
    if system.has_ground:
        return _solve_with_ground(system, tau, solver, fallback, options)
    if system.has_cones:
        return _solve_with_cones(system, tau, solver, options)
    c = system.c(tau)
    n = system.n_rows
    per = system.is_batch and tau.ndim == 3          # N torques per configuration: share D and bounds
    c2 = c.reshape(-1, n) if per else c
    res = solve_box_lcp(system.D, c2, system.lo, system.hi, solver=solver, **options)
    if not res.found and fallback and solver != "exact":
        res = solve_box_lcp(system.D, c2, system.lo, system.hi, solver="exact")
    if not res.found:
        bad = np.flatnonzero(~np.atleast_1d(res.success))
        first = bad[0]
        raise SolverError(f"solver {res.solver!r} failed on {bad.size} problem(s), first: status "
                          f"'{np.atleast_1d(res.status)[first]}', natural-map residual "
                          f"{np.atleast_1d(res.residual)[first]:.3g}",
                          status=res.status, residual=res.residual)
    lead = c.shape[:-1]
    lam, w = res.lam.reshape(lead + (n,)), res.w.reshape(lead + (n,))
    scale = np.max(np.abs(c), axis=-1, initial=0.0)[..., None] + 1e-300
    contact = _contact_state(system, lam, w, scale, lead)
    return _solution(system, tau, lam, w, scale, contact, np.reshape(res.residual, lead),
                     np.reshape(res.relative_residual, lead), np.reshape(res.status, lead), res.solver)


def _contact_state(system, lam, w, scale, lead):
    """The object contact's state (the paper's one contact: ``"active"``/``"separated"``, or
    ``"bilateral"`` for a point contact), or each contact's where there are several, obstacles or
    friction (:func:`contact_states`, docs/model.md section 9)."""
    task = system.task
    if system.has_cones or len(task.contacts) > 1 or task.contacts[0].touches != "object":
        return contact_states(task, lam, w, scale)
    if system.n_contact_rows == 1:
        return np.where(lam[..., 0] > 0, "active", "separated")
    return np.full(lead, "bilateral")


def _solution(system, tau, lam, w, scale, contact, residual, rel, status, solver, ground=None):
    """The :class:`ContactSolution` of ``lam`` and ``w`` (the leading axes of the torques ``tau``): the
    accelerations, the invariant lengths, the wheels' states (each contact's given; ``ground``: the
    ground contacts' states, given where they have limit sets, else every contact sticks)."""
    per = system.is_batch and tau.ndim == 3
    k = system.n_contact_rows
    if system.task.ground is not None:
        wheels = np.empty(lam.shape[:-1] + (0,), dtype="<U6")
        if ground is None:
            count = len(system.task.ground_contacts().links) if system.scenario == 3 else 0
            ground = np.full(lam.shape[:-1] + (count,), "stick")
    else:
        bounds_lo = system.lo[:, None, k:] if per else system.lo[..., k:]
        bounds_hi = system.hi[:, None, k:] if per else system.hi[..., k:]
        wheels = _wheel_states(lam[..., k:], w[..., k:], bounds_lo, bounds_hi, scale)
    qdd, a_obj = system.accelerations(tau, lam)
    single = lam.ndim == 1
    if single:
        contact = str(contact) if np.ndim(contact) == 0 else list(map(str, contact))
        wheels, residual, rel, status = list(map(str, wheels)), float(residual), float(rel), str(status)
        ground = None if ground is None else list(map(str, ground))
    return ContactSolution(lam=lam, w=w, qdd=qdd, a_obj=a_obj, lambda_norm2=system.lambda_norm2(lam),
                           a_obj_norm2=system.a_obj_norm2(a_obj), f_norm2=system.f_norm2(tau), contact=contact,
                           wheels=wheels, kkt_residual=residual, status=status, solver=solver, relative_residual=rel,
                           ground=ground)


# -- box rows and cone rows together (docs/model.md section 9) ------------------------------
#: ``solve_contact``'s solver names with cone rows -> the mixed solver's
CONE_SOLVERS = {"exact": "lemke", "lemke": "lemke", "enumerate": "enumerate"}


def contact_states(task, lam, w, scale):
    """Per contact of ``task``: ``"separated"``/``"active"`` (frictionless) or ``"separated"``,
    ``"stick"``, ``"slide+"``, ``"slide-"`` (``mu > 0``) from ``lam``, ``w`` (..., n) (``scale``:
    acceleration scale (..., 1) of the problem). Returns an array (..., n_contacts)."""
    out, row = [], 0
    for ct in task.contacts:
        lam_n = lam[..., row]
        if ct.mu > 0:
            w_t = w[..., row + 1]
            sliding = np.abs(w_t) > 1e-9 * scale[..., 0]
            state = np.where(lam_n <= 0, "separated", np.where(~sliding, "stick", np.where(w_t < 0, "slide+",
                                                                                             "slide-")))
        else:
            state = np.where(lam_n > 0, "active", "separated")
        out.append(state)
        row += ct.n_rows
    return np.stack(out, axis=-1)


def _solve_with_cones(system, tau, solver, options):
    """:func:`solve_contact` for a system with cone rows: one mixed box-and-cone solve."""
    from ..solvers.cone import coulomb_box
    from ..solvers.mixed import solve_mixed
    from ..solvers.result import natural_map_residual

    if solver not in CONE_SOLVERS:
        raise InputError(f"solver {solver!r} solves box LCPs only; a task with friction at a contact (cone rows) "
                         f"is solved by one of {sorted(CONE_SOLVERS)}")
    unknown = set(options) - {"tol", "pivot_tol", "max_iter"}
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)} of the mixed box-and-cone solve; "
                         "allowed: ['max_iter', 'pivot_tol', 'tol']")
    batch = system.as_batch()
    c = system.c(tau)
    n = system.n_rows
    lead = c.shape[:-1]
    normal, tangent, mu = system.cones
    lam, rel, status = solve_mixed(batch.D, c.reshape(-1, n), batch.lo, batch.hi, normal, tangent, mu,
                                   solver=CONE_SOLVERS[solver], **options)
    failed = ~np.char.startswith(status.astype(str), "solved")
    if failed.any():
        first = np.flatnonzero(failed)[0]
        raise SolverError(f"the box-and-cone solve failed on {failed.sum()} problem(s), first: status "
                          f"'{status[first]}', relative residual {rel[first]:.3g}", status=status.reshape(lead),
                          residual=rel.reshape(lead))
    lam = lam.reshape(lead + (n,))
    w = system._apply(system.D, lam) + c
    scale = np.max(np.abs(c), axis=-1, initial=0.0)[..., None] + 1e-300
    per = system.is_batch and tau.ndim == 3
    lo_c, hi_c = (system.lo[:, None], system.hi[:, None]) if per else (system.lo, system.hi)
    _, lo_c, hi_c = coulomb_box(lam, lo_c, hi_c, normal, tangent, mu)
    return _solution(system, tau, lam, w, scale, contact_states(system.task, lam, w, scale),
                     natural_map_residual(lam, w, lo_c, hi_c), rel.reshape(lead), status.reshape(lead),
                     f"box-and-cone {CONE_SOLVERS[solver]}")


# -- ground friction: a cone program (docs/model.md section 10) -------------------------------
def _solve_with_ground(system, tau, solver, fallback, options):
    """:func:`solve_contact` for a system with ground limit sets: one cone program per torque
    (:func:`frictionwrench.solvers.socp.solve_socp`), with the object's Coulomb cones if any."""
    from ..solvers.socp import available_socp_solvers, solve_socp

    names = available_socp_solvers()
    if solver not in names:
        raise InputError(f"solver {solver!r} does not solve cone programs; a ground of "
                         f"{system.task.ground.model} friction is solved by one of {names}")
    c = system.c(tau)
    n = system.n_rows
    lead = c.shape[:-1]
    cones = system.cones if system.has_cones else None

    def run(name, **kw):
        return solve_socp(system.D, c.reshape(-1, n), system.lo, system.hi, system.blocks, system.semi_axes,
                          name, cones=cones, **kw)

    res = run(solver, **options)
    if not np.all(res.success) and fallback and solver != "exact":
        res = run("exact")
    if not np.all(res.success):
        bad = np.flatnonzero(~np.atleast_1d(res.success))
        raise SolverError(f"the cone program ({res.solver!r}) failed on {bad.size} problem(s), first: status "
                          f"'{np.atleast_1d(res.status)[bad[0]]}', relative residual "
                          f"{np.atleast_1d(res.residual)[bad[0]]:.3g}", status=res.status, residual=res.residual)
    lam, w = res.lam.reshape(lead + (n,)), res.w.reshape(lead + (n,))
    scale = np.max(np.abs(c), axis=-1, initial=0.0)[..., None] + 1e-300
    contact = _contact_state(system, lam, w, scale, lead)
    ground = np.asarray(res.block_states).reshape(lead + (len(system.blocks),))
    return _solution(system, tau, lam, w, scale, contact, _ground_natural_map(system, lam, w),
                     np.reshape(res.residual, lead), np.reshape(res.status, lead), f"socp {res.solver}", ground)


def _ground_natural_map(system, lam, w):
    """The natural-map residual of a ground system's answer: the box rows' ``|lam - clip(lam - w)|``
    and, per ground contact, ``max(s) ||x - P(x - s w)||`` in the ellipsoid's unit-ball variables
    ``x = lam / s`` (``P`` the projection on the unit ball); zero exactly at a solution."""
    from ..solvers.cone import coulomb_box
    from ..solvers.result import natural_map_residual

    per = system.is_batch and lam.ndim == 3
    lo, hi = (system.lo[:, None], system.hi[:, None]) if per else (system.lo, system.hi)
    if system.has_cones:
        normal, tangent, mu = system.cones
        _, lo, hi = coulomb_box(lam, lo, hi, normal, tangent, mu)
    rows = np.concatenate(system.blocks)
    box = np.ones(lam.shape[-1], bool)
    box[rows] = False
    worst = natural_map_residual(lam[..., box], w[..., box], lo[..., box], hi[..., box])
    s = system.semi_axes[:, None] if per else system.semi_axes
    s = np.broadcast_to(s, lam.shape[:-1] + (rows.size,))
    on = s > 0
    safe = np.where(on, s, 1.0)
    x = np.where(on, lam[..., rows] / safe, 0.0)
    step = x - np.where(on, safe * w[..., rows], 0.0)
    width = len(system.blocks[0])
    shape = step.shape[:-1] + (len(system.blocks), width)
    step_b = step.reshape(shape)
    norm = np.linalg.norm(step_b, axis=-1, keepdims=True)
    proj = np.where(norm > 1, step_b / np.maximum(norm, 1e-300), step_b)
    e = np.linalg.norm(x.reshape(shape) - proj, axis=-1) * s.reshape(shape).max(axis=-1)
    return np.maximum(worst, e.max(axis=-1, initial=0.0))
