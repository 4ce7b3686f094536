"""What the explorer shows, computed by the library's public calls (docs/explore.md).

:class:`Explorer` holds a problem and turns page :class:`Settings` (joint angles, ``mu_s``,
``mu_o``, scenario, torque direction) into a :class:`View`: the maxima of the three scenarios
(:func:`frictionwrench.maxima`), ``mu_crit`` (:func:`frictionwrench.critical_friction`), the contact
forces on a grid over the torque ellipse ``tau^T W tau <= 1`` (eq. 34) and at the chosen torque
on its boundary (:func:`frictionwrench.solve_contact`), and the object wrench set of the scenario
(:func:`frictionwrench.compute_ellipsoid`). Nothing here draws; :mod:`.page` draws it with Bokeh.

The torque plane: for 2 joints the torques ``(tau_1, tau_2)`` (N m) themselves; for more, the
plane through the two maximizing torques of the chosen scenario, ``tau = a e_1 + b e_2`` with
``e_1`` the torque at ``Psi_max`` and ``e_2`` W-orthonormal to it, where the ellipse is the unit
disc. Results are cached per posture, so moving the torque direction solves one torque only.
"""

import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import ContactSystem, InputError, compute_ellipsoid, critical_friction, maxima, solve_contact
from ..model.task import check_scenario
from ..studies.sampling import joint_limits

#: the colourings of the torque ellipse: the invariant lengths of eqs. 20 and 30 (W/s)
COLOURS = {"lambda_norm2": "||lambda||^2", "a_obj_norm2": "||a_obj||^2"}

#: grid points per axis over the torque ellipse
GRID_POINTS = 61

#: postures kept in each cache
CACHE_SIZE = 64


@dataclass(frozen=True)
class Settings:
    """What the page's controls set: ``joints_deg`` (deg), ``scenario`` (1, 2, 3), ``mu`` (the
    wheels' ``mu_s``), ``mu_object`` (``mu_o`` at the object contacts), ``direction_deg`` (deg, the
    torque's direction in the torque plane; None: the torque at ``Psi_max``) and ``colour`` (a key
    of :data:`COLOURS`)."""

    joints_deg: tuple
    scenario: int = 2
    mu: float = 0.1
    mu_object: float = 0.0
    direction_deg: float = None
    colour: str = "lambda_norm2"

    @classmethod
    def of(cls, problem, **changes):
        """The problem's example posture, its ``mu_s`` and ``mu_o``, with ``changes``."""
        task = problem.task
        mu_o = max([ct.mu for ct in task.contacts if ct.touches == "object"], default=0.0)
        base = cls(tuple(float(v) for v in problem.example_deg), 2, float(task.mu), float(mu_o))
        return base.checked(task.snake.n_joints) if not changes else replace(base, **changes).checked(
            task.snake.n_joints)

    def checked(self, n_joints):
        """These settings validated (an :class:`~frictionwrench.InputError` names the setting)."""
        joints = np.asarray(self.joints_deg, dtype=float)
        if joints.shape != (n_joints,) or not np.all(np.abs(joints) <= 360):
            raise InputError(f"joints_deg must be {n_joints} angles in -360..360 deg, got {self.joints_deg!r}")
        for name in ("mu", "mu_object"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 <= value <= 1e6):
                raise InputError(f"{name} must be a friction coefficient in 0..1e6, got {value!r}")
        if self.direction_deg is not None and not np.isfinite(self.direction_deg):
            raise InputError(f"direction_deg must be finite (deg) or None, got {self.direction_deg!r}")
        if self.colour not in COLOURS:
            raise InputError(f"colour must be one of {sorted(COLOURS)}, got {self.colour!r}")
        return replace(self, joints_deg=tuple(float(v) for v in joints), scenario=check_scenario(self.scenario),
                       mu=float(self.mu), mu_object=float(self.mu_object))


@dataclass
class Posture:
    """The numbers of one posture that do not depend on the scenario or the torque."""

    q: np.ndarray                  #: (n_s,) configuration, base pose 0
    task: object                   #: the task with ``mu_s`` and ``mu_o`` applied
    maxima: dict                   #: scenario -> :class:`~frictionwrench.Maxima`
    critical: object               #: :class:`~frictionwrench.CriticalFriction`, None where it is not defined
    critical_note: str             #: why ``critical`` is None ("" otherwise)


@dataclass
class Ellipse:
    """The torque ellipse of one posture and scenario, sampled on a grid of its plane."""

    system: object                 #: the :class:`~frictionwrench.ContactSystem`
    basis: np.ndarray              #: (n_a, 2) ``tau = basis @ p`` for plane coordinates ``p``
    metric: np.ndarray             #: (2, 2) ``p^T metric p <= 1`` is the ellipse
    axes: tuple                    #: the names of the plane's coordinates, with units
    x: np.ndarray                  #: (n,) grid coordinates along the first axis
    y: np.ndarray                  #: (n,) along the second
    images: dict                   #: colour key -> (n, n) values (W/s), rows along y, NaN outside
    boundary: np.ndarray           #: (m, 2) the ellipse
    markers: dict                  #: "Psi_max" / "Omega_max" -> (2,) plane coordinates of the maximizers
    force_max: float               #: largest contact or wheel force on the grid (N)
    wrenches: np.ndarray           #: (N, 3) object wrenches ``G lambda`` on the grid (N, N, N m)
    wrench_ellipsoid: object       #: :class:`~frictionwrench.Ellipsoid` (scenarios 1, 3, no cones) or None


@dataclass
class View:
    """Everything the page shows for one :class:`Settings`."""

    settings: Settings
    posture: Posture
    ellipse: Ellipse
    direction_deg: float           #: the direction used (deg)
    tau: np.ndarray                #: (n_a,) the chosen torque (N m), on the ellipse's boundary
    point: np.ndarray              #: (2,) its plane coordinates
    solution: object               #: :class:`~frictionwrench.ContactSolution` at ``tau``
    wrench: np.ndarray             #: (3,) ``G lambda`` at ``tau``
    seconds: float = 0.0           #: time of :meth:`Explorer.view` (s)
    extra: dict = field(default_factory=dict)


class _Cache(dict):
    """A dict that forgets its oldest entries beyond :data:`CACHE_SIZE`."""

    def get_or(self, key, make):
        if key not in self:
            if len(self) >= CACHE_SIZE:
                del self[next(iter(self))]
            self[key] = make()
        return self[key]


class Explorer:
    """Views of ``problem`` (a :class:`~frictionwrench.Problem`); ``name`` is how the command line
    names it (default ``problem.name``, for the commands the page copies)."""

    def __init__(self, problem, name=None, grid_points=GRID_POINTS):
        if problem.task.snake.n_joints < 2:
            raise InputError(f"the explorer needs a snake of at least 2 joints (a plane of torques), "
                             f"{problem.source} has {problem.task.snake.n_joints}")
        self.problem, self.name, self.grid_points = problem, name or problem.name, int(grid_points)
        self.limits = tuple(np.asarray(v, dtype=float) for v in joint_limits(problem))
        self._postures, self._ellipses = _Cache(), _Cache()

    def clear(self):
        """Forget the cached numbers (every view is computed again)."""
        self._postures.clear()
        self._ellipses.clear()

    def defaults(self, **changes):
        """The :class:`Settings` a page opens with."""
        return Settings.of(self.problem, **changes)

    def view(self, settings):
        """The :class:`View` of ``settings`` (validated)."""
        start = time.perf_counter()
        s = settings.checked(self.problem.task.snake.n_joints)
        posture = self._postures.get_or((s.joints_deg, s.mu, s.mu_object), lambda: self._posture(s))
        key = (s.joints_deg, s.scenario, s.mu if s.scenario == 2 else None, s.mu_object)
        ellipse = self._ellipses.get_or(key, lambda: self._ellipse(posture, s.scenario))
        direction = s.direction_deg
        if direction is None:
            p = ellipse.markers["Psi_max"]
            direction = float(np.degrees(np.arctan2(p[1], p[0]))) if np.all(np.isfinite(p)) else 0.0
        d = np.array([np.cos(np.radians(direction)), np.sin(np.radians(direction))])
        point = d / np.sqrt(d @ ellipse.metric @ d)
        tau = ellipse.basis @ point
        solution = solve_contact(ellipse.system, tau)
        wrench = ellipse.system.G @ solution.lam
        return View(s, posture, ellipse, direction, tau, point, solution, wrench, time.perf_counter() - start)

    def _posture(self, s):
        task = apply_friction(self.problem.task, s)
        q = task.snake.configuration(np.radians(s.joints_deg))
        found = {scenario: maxima(ContactSystem.assemble(task, q, scenario)) for scenario in (1, 2, 3)}
        try:
            critical, note = critical_friction(ContactSystem.assemble(task, q, 3)), ""
        except InputError as exc:       # an external wrench: lambda is not homogeneous in tau
            critical, note = None, str(exc)
        return Posture(q, task, found, critical, note)

    def _ellipse(self, posture, scenario):
        system = ContactSystem.assemble(posture.task, posture.q, scenario)
        basis, axes = torque_plane(system, posture.maxima[scenario])
        metric = basis.T @ system.W @ basis
        half = np.sqrt(np.diag(np.linalg.inv(metric)))
        x = np.linspace(-half[0], half[0], self.grid_points)
        y = np.linspace(-half[1], half[1], self.grid_points)
        P = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
        inside = np.einsum("si,ij,sj->s", P, metric, P) <= 1
        sol = solve_contact(system, P[inside] @ basis.T)
        images = {}
        for key in COLOURS:
            image = np.full(P.shape[0], np.nan)
            image[inside] = getattr(sol, key)
            images[key] = image.reshape(self.grid_points, self.grid_points)
        t = np.linspace(0, 2 * np.pi, 241)
        d = np.stack([np.cos(t), np.sin(t)], axis=1)
        boundary = d / np.sqrt(np.einsum("si,ij,sj->s", d, metric, d))[:, None]
        m = posture.maxima[scenario]
        markers = {name: plane_coordinates(basis, metric, system.W, tau)
                   for name, tau in (("Psi_max", m.tau_psi_max), ("Omega_max", m.tau_omega_max))}
        return Ellipse(system, basis, metric, axes, x, y, images, boundary, markers,
                       float(np.max(row_forces(system, sol.lam), initial=0.0)), sol.lam @ system.G.T,
                       wrench_ellipsoid(system))


def apply_friction(task, settings):
    """``task`` with the friction coefficients of ``settings``: the wheels' ``mu_s`` and ``mu_o`` at
    every object contact (the one place a page's friction controls act on the model)."""
    return task.with_(mu=settings.mu).with_mu_object(settings.mu_object)


def torque_plane(system, found):
    """``(basis, axis names)`` of the torque plane (see the module docstring)."""
    W, n_a = system.W, system.n_joints
    if n_a == 2:
        return np.eye(2), ("tau_1 [N m]", "tau_2 [N m]")
    candidates = [np.asarray(found.tau_psi_max, dtype=float), np.asarray(found.tau_omega_max, dtype=float)]
    candidates += list(np.eye(n_a))
    basis = []
    for v0 in candidates:
        if not np.all(np.isfinite(v0)):
            continue
        v = v0
        for e in basis:
            v = v - (e @ W @ v) * e
        norm = np.sqrt(max(v @ W @ v, 0.0))
        if norm > 1e-6 * np.sqrt(max(v0 @ W @ v0, 0.0)):     # not (nearly) in the span of the others
            basis.append(v / norm)
        if len(basis) == 2:
            break
    return np.column_stack(basis), ("a (tau = a e1 + b e2, e1: the torque at Psi_max)",
                                    "b (e2: towards the torque at Omega_max)")


def plane_coordinates(basis, metric, W, tau):
    """Plane coordinates of ``tau``: its W-orthogonal projection onto the plane (exact in the plane)."""
    tau = np.asarray(tau, dtype=float)
    if not np.all(np.isfinite(tau)):
        return np.full(2, np.nan)
    return np.linalg.solve(metric, basis.T @ W @ tau)


def row_forces(system, lam):
    """Magnitudes (N) of each contact's force (its normal and tangential rows together) and of each
    wheel's force, for forces ``lam`` (..., n_c): shape (..., contacts + wheels)."""
    lam = np.asarray(lam, dtype=float)
    out, row = [], 0
    for ct in system.task.contacts:
        out.append(np.linalg.norm(lam[..., row:row + ct.n_rows], axis=-1))
        row += ct.n_rows
    out += [np.abs(lam[..., k]) for k in range(row, system.n_rows)]
    return np.stack(out, axis=-1)


def wrench_ellipsoid(system):
    """The object-wrench ellipsoid of the active contact (:func:`frictionwrench.compute_ellipsoid`) where
    it is defined (scenarios 1 and 3, frictionless contacts, no external wrench), else None."""
    if system.scenario == 2 or system.has_cones or np.any(np.asarray(system.task.external_wrench) != 0):
        return None
    try:
        return compute_ellipsoid(system, "object-wrench", "active")
    except InputError:       # a contact pattern without an "active" map (a point contact)
        return None
