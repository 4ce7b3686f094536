"""Reachable sets of contact forces, object wrenches and object accelerations.

For one :class:`frictionwrench.ContactSystem` (a configuration and a scenario) and one
output map (``"lambda"``, ``"object-wrench"`` ``w_obj = G lambda``,
``"object-acceleration"`` ``a_obj``; see :mod:`.maps`):

* :func:`compute_ellipsoid`: image of the torque ellipsoid ``tau^T W tau <= 1``
  (``W = B^T M_s^-1 B``, eq. 34) under the linear map of one contact pattern
  (scenarios 1 and 3). Its largest ``||y||^2`` is ``Psi_max`` / ``Omega_max`` (eqs. 32-33).
* :func:`compute_torque_polytope`: the outputs reached from the torque box
  ``tau_min <= tau <= tau_max``, exactly, as a union of polytopes over the contact
  patterns that occur in the box (``lambda(tau)`` is piecewise affine), and its hull.
* :func:`compute_static_polytope`: the wrenches the snake can hold against an
  immovable object without moving.
"""

from dataclasses import dataclass

import numpy as np

from .._checks import as_vector
from ..errors import InputError, SolverError
from .ellipsoid import Ellipsoid
from .maps import (check_map, linear_patterns, output_map, pattern_label, pattern_map, pattern_region,
                   patterns)
from .polytope import Polytope, PolytopeUnion

#: a pattern's torque region counts when its inscribed ball has a radius above this
#: fraction of the box size (lower-dimensional regions add nothing: lambda(tau) is continuous)
REGION_TOL = 1e-9


def check_torque_limits(n_a, *, tau_max, tau_min=None):
    """``(tau_min, tau_max)`` (N m) as vectors of ``n_a``; one value means every joint,
    a missing ``tau_min`` means ``-tau_max``. Requires ``tau_min < tau_max``."""
    if tau_max is None:
        raise InputError("tau_max is required (N m, one value or one per joint)")
    hi = as_vector("tau_max", tau_max)
    hi = np.full(n_a, hi[0]) if hi.size == 1 else as_vector("tau_max", hi, n_a)
    if tau_min is None:
        lo = -hi
    else:
        lo = as_vector("tau_min", tau_min)
        lo = np.full(n_a, lo[0]) if lo.size == 1 else as_vector("tau_min", lo, n_a)
    if np.any(lo >= hi):
        raise InputError(f"tau_min must be < tau_max for every joint, got tau_min={lo.tolist()} "
                         f"tau_max={hi.tolist()}")
    return lo, hi


def _box_rows_only(system, what):
    """Wrench sets know box rows only: refuse cone rows (friction at a contact, docs/model.md section 9)."""
    if system.has_cones:
        raise InputError(f"{what} handles box rows only; this task has friction at a contact (cone rows, "
                         "|lambda_t| <= mu lambda_n): use task.with_mu_object(0) or solve_contact / maxima")
    if system.has_ground:
        raise InputError(f"{what} handles box rows only; this task's ground of {system.task.ground.model} friction "
                         "has ellipse or ellipsoid limit sets (docs/model.md section 10): use solve_contact / maxima, "
                         "or scenarios 1 and 3")


def _torque_ellipsoid_generator(system):
    """``T`` with ``tau = T u`` mapping the unit ball onto ``tau^T W tau <= 1``: ``T = L^-T``, ``W = L L^T``."""
    return np.linalg.inv(np.linalg.cholesky(system.W)).T


def compute_ellipsoid(system, map="object-wrench", pattern="active"):
    """Image of the torque ellipsoid under the linear map of one contact pattern.

    ``E = { Y P tau : tau^T W tau <= 1 }`` with ``lambda = P tau`` the contact forces
    while the pattern holds (docs/model.md section 4), for scenarios 1 and 3 (or 2 with
    ``mu = 0``) and no external wrench. ``pattern="active"``: the contact pushes (on
    the half of the torque ellipsoid with ``lambda_c >= 0``, whose image is the half of
    ``E`` with ``lambda_c >= 0``); ``"separated"``: ``lambda_c = 0``, the wheels alone
    hold (scenario 3). ``E`` is symmetric, so ``max ||y||^2`` over it is also the
    maximum over the half that is reached: ``Psi_max`` for ``map="lambda"`` and
    ``Omega_max`` for ``"object-wrench"`` (metric ``I_obj^-1``) and
    ``"object-acceleration"`` (metric ``I_obj``), eqs. 32-33, taking the larger of
    the two patterns.

    Returns
    -------
    Ellipsoid
        Centred at 0, in the units of the map; often degenerate (a single normal
        contact gives an object wrench on the line of ``G``).
    """
    system.require_single("compute_ellipsoid")
    _box_rows_only(system, "compute_ellipsoid")
    check_map(map)
    lin = linear_patterns(system)
    if pattern not in lin:
        raise InputError(f"pattern must be one of {sorted(lin)} for this contact, got {pattern!r}")
    P, _ = pattern_map(system, lin[pattern])
    Y, _ = output_map(system, map)
    return Ellipsoid(np.zeros(Y.shape[0]), Y @ P @ _torque_ellipsoid_generator(system))


def _box(lo, hi):
    n = lo.size
    return np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo])


def _inscribed_radius(A, b):
    """Radius of the largest ball in ``{A x <= b}`` (Chebyshev centre LP, HiGHS); -1 if empty."""
    from scipy.optimize import linprog   # (here, not at import: see frictionwrench/__init__.py)

    norms = np.linalg.norm(A, axis=1)
    n = A.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=np.column_stack([A, norms]), b_ub=b, bounds=[(None, None)] * n + [(0, None)],
                  method="highs")
    if res.status == 2:
        return -1.0
    if res.status != 0:
        raise SolverError(f"Chebyshev-centre LP failed: {res.message}", status=res.status)
    return float(res.x[-1])


@dataclass
class TorqueLimitSet:
    """The outputs reached from a torque box, exactly (see :func:`compute_torque_polytope`).

    Attributes
    ----------
    union : PolytopeUnion
        One piece per contact pattern occurring in the box; ``union.hull`` its hull.
    regions : list of Polytope
        The torques (N m) where each pattern holds (its piece is their image).
    maps : list of (ndarray, ndarray)
        ``(K, k)``: output ``y = K tau + k`` on each region.
    zonotope : Polytope or None
        Scenarios 1 and 3: the image of the whole box under the contact-active map
        (a zonotope, which contains the part where the contact pushes); else None.
    """

    union: PolytopeUnion
    regions: list
    maps: list
    zonotope: Polytope = None

    @property
    def hull(self):
        return self.union.hull

    def attaining_torques(self):
        """For each vertex of :attr:`hull`, a torque in the box that produces it (N m).

        The vertices of each piece are images of vertices of its region; the hull's
        vertices are among them.
        """
        cand_tau = np.vstack([r.vertices for r in self.regions])
        cand_y = np.vstack([r.vertices @ K.T + k for r, (K, k) in zip(self.regions, self.maps)])
        d = np.linalg.norm(self.hull.vertices[:, None] - cand_y[None], axis=-1)
        return cand_tau[np.argmin(d, axis=1)]

    def to_dict(self):
        out = self.union.to_dict()
        if self.zonotope is not None:
            out["zonotope"] = {k: v for k, v in self.zonotope.to_dict().items() if k != "set"}
        return out


def compute_torque_polytope(system, *, tau_max, tau_min=None, map="object-wrench"):
    """The outputs reached from the torque box ``tau_min <= tau <= tau_max`` (N m).

    ``{ y(lambda(tau)) : tau_min <= tau <= tau_max }`` with ``lambda(tau)`` the box-LCP
    solution (docs/model.md section 3), piecewise affine: for each contact pattern (contact
    active or separated, each wheel stick, slide+ or slide-) the torques where it holds
    form a polytope (:func:`.maps.pattern_region` intersected with the box) and the
    outputs there are its affine image. Patterns whose region has an interior are kept
    (HiGHS linear programs; up to ``2 * 3^n_wheels`` of them), their regions' vertices
    enumerated (pycddlib) and mapped. The union of the images is the exact set; its
    convex hull is ``hull``. In scenarios 1 and 3 there are two patterns, each linear.

    Returns
    -------
    TorqueLimitSet
    """
    system.require_single("compute_torque_polytope")
    _box_rows_only(system, "compute_torque_polytope")
    check_map(map)
    lo, hi = check_torque_limits(system.C.shape[1], tau_max=tau_max, tau_min=tau_min)
    A_box, b_box = _box(lo, hi)
    Y, y0 = output_map(system, map)
    size = float(np.max(hi - lo))
    pieces, labels, regions, maps = [], [], [], []
    for states in patterns(system):
        P, p = pattern_map(system, states)
        A, b = pattern_region(system, states, P, p)
        A, b = np.vstack([A, A_box]), np.concatenate([b, b_box])
        if _inscribed_radius(A, b) <= REGION_TOL * size:
            continue
        region = Polytope.from_halfspaces(A, b)
        K, k = Y @ P, Y @ p + y0
        pieces.append(Polytope(region.vertices @ K.T + k))
        labels.append(pattern_label(system, states))
        regions.append(region)
        maps.append((K, k))
    zonotope = None
    try:
        active = linear_patterns(system)["active"]
    except (InputError, KeyError):
        active = None
    if active is not None:
        corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(lo.size, -1).T
        zonotope = Polytope(corners @ (Y @ pattern_map(system, active)[0]).T)
    return TorqueLimitSet(PolytopeUnion(pieces, labels), regions, maps, zonotope)


def compute_static_polytope(system, *, tau_max, tau_min=None, map="object-wrench"):
    """The wrenches the snake can hold against an immovable object without moving.

    ``{ w_obj = G lambda : B tau = J_s^T lambda, lo <= lambda <= hi,
    tau_min <= tau <= tau_max }``: quasi-static equilibrium of the snake (eq. 14 with
    ``a = 0``; ``-J_s^T lambda`` is the reaction on the snake), with the system's bounds
    ``lo``, ``hi`` (``lambda_c >= 0``; scenario 2: ``|lambda_k| <= m_k g mu_s``; scenario
    3 unbounded wheels; scenario 1 no wheels). It is the projection of a polytope in
    ``(tau, lambda)``, whose vertices pycddlib enumerates. ``map="lambda"`` gives the
    contact forces instead. With a welded base and a point contact this is the classic
    force polytope ``{ f : tau = J^T f, tau_min <= tau <= tau_max }`` of a planar arm.

    Raises :class:`InputError` for ``map="object-acceleration"`` (the object does not
    move) and when the set is unbounded (a singular contact Jacobian with unbounded rows).
    """
    system.require_single("compute_static_polytope")
    _box_rows_only(system, "compute_static_polytope")
    check_map(map)
    if map == "object-acceleration":
        raise InputError("the static set is for an immovable object: map must be 'lambda' or 'object-wrench'")
    n_a, n = system.C.shape[1], system.n_rows
    lo, hi = check_torque_limits(n_a, tau_max=tau_max, tau_min=tau_min)
    A_box, b_box = _box(lo, hi)
    rows, rhs = [np.hstack([A_box, np.zeros((2 * n_a, n))])], [b_box]
    E, f = [np.hstack([system.B, -system.J_s.T])], [np.zeros(system.B.shape[0])]
    unit = np.eye(n_a + n)[n_a:]
    for i in range(n):
        if system.lo[i] == system.hi[i]:          # a fixed row is an equality, not two inequalities
            E.append(unit[i:i + 1]), f.append([system.lo[i]])
            continue
        for sign, bound in ((-1.0, system.lo[i]), (1.0, system.hi[i])):
            if np.isfinite(bound):
                rows.append(sign * unit[i:i + 1]), rhs.append([sign * bound])
    try:
        lifted = Polytope.from_halfspaces(np.vstack(rows), np.concatenate(rhs), np.vstack(E), np.concatenate(f))
    except InputError as exc:
        raise InputError(f"the static set cannot be computed: {exc}") from None
    Y, _ = output_map(system, map)
    return Polytope(lifted.vertices[:, n_a:] @ Y.T)
