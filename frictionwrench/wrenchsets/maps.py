"""Affine maps from joint torques to contact forces, one per contact pattern (docs/model.md section 3).

A pattern says, for each constraint row, which bound of ``lambda`` holds, in the
convention of :class:`frictionwrench.BoxLCPResult` ``active``: ``0`` free (contact
active, wheel sticking), ``-1`` at the lower bound (contact separated, ``lambda_c = 0``;
wheel ``"slide-"``, ``lambda_k = -b_k``; a row with ``lo = hi`` is fixed there), ``+1``
at the upper bound (wheel ``"slide+"``). With ``F`` the free rows and ``B`` the others,
the box LCP ``w = D lambda + C tau + c_ext`` is solved on the torques where the pattern
holds by the affine map

    lambda_B = bound values,  lambda_F = -D_FF^-1 (C_F tau + c_ext_F + D_FB lambda_B),

and that set of torques is the polyhedron ``lo_F <= lambda_F <= hi_F``, ``w_i >= 0``
for rows at their lower bound, ``w_i <= 0`` at the upper bound (the complementarity
conditions of the table in docs/model.md, linear in ``tau``).

The outputs ``y = Y lambda + y0``: ``"lambda"`` (N), ``"object-wrench"`` ``w_obj =
G lambda`` (N, N, N m; at the object's COM, in {N}), ``"object-acceleration"``
``a_obj = I_obj^-1 (f_obj + G lambda)`` (m/s^2, m/s^2, rad/s^2, eq. 14).
"""

import itertools

import numpy as np

from ..errors import InputError

MAPS = ("lambda", "object-wrench", "object-acceleration")

_WHEEL_STATES = {0: "stick", 1: "slide+", -1: "slide-"}


def check_map(name):
    """Validate an output map name (see :data:`MAPS`)."""
    if name not in MAPS:
        raise InputError(f"map must be one of {MAPS}, got {name!r}")
    return name


def output_map(system, name):
    """``(Y, y0)`` with output ``y = Y lambda + y0`` for the map ``name``."""
    check_map(name)
    n = system.n_rows
    if name == "lambda":
        return np.eye(n), np.zeros(n)
    if name == "object-wrench":
        return system.G, np.zeros(3)
    Ioi = np.linalg.inv(system.I_obj)
    return Ioi @ system.G, Ioi @ np.asarray(system.task.external_wrench, dtype=float)


def coordinate_names(system, name):
    """Names with units of the output coordinates of the map ``name``."""
    check_map(name)
    if name == "lambda":
        return [f"lambda {r} [N]" for r in system.row_names]
    if name == "object-wrench":
        return ["f_x [N]", "f_y [N]", "m_z [N m]"]
    return ["a_x [m/s^2]", "a_y [m/s^2]", "alpha [rad/s^2]"]


def output_metric(system, name):
    """``M`` with the invariant length ``||y||^2 = y^T M y`` (W/s): ``D`` for lambda (eq. 20),
    ``I_obj^-1`` for the object wrench, ``I_obj`` for the object acceleration (eq. 30)."""
    check_map(name)
    return {"lambda": system.D, "object-wrench": np.linalg.inv(system.I_obj),
            "object-acceleration": system.I_obj}[name]


def row_states(system):
    """The states each row can take: 0 if ``lo < hi``, -1 if ``lo`` is finite, +1 if ``hi`` is."""
    out = []
    for lo, hi in zip(system.lo, system.hi):
        if lo == hi:
            out.append((-1,))
        else:
            out.append(tuple(s for s, ok in ((0, True), (-1, np.isfinite(lo)), (1, np.isfinite(hi))) if ok))
    return out


def patterns(system):
    """Every combination of row states (``2 * 3^n_wheels`` at most), as tuples."""
    return itertools.product(*row_states(system))


def linear_patterns(system):
    """The contact-active and contact-separated patterns of a system whose wheels have no
    finite, nonzero bound (scenarios 1 and 3, scenario 2 with ``mu = 0``): there
    ``lambda`` is linear in ``tau`` on each of the two halves of the torque space."""
    states = row_states(system)
    k = system.n_contact_rows
    if any(len(s) > 1 for s in states[k:]):
        raise InputError(f"scenario {system.scenario} with mu = {system.mu}: the wheels' friction is bounded, "
                         "so lambda(tau) is piecewise affine with many pieces (use the torque polytope); "
                         "ellipsoids need scenario 1, 3 or mu = 0")
    if np.any(np.asarray(system.task.external_wrench) != 0):
        raise InputError("an external wrench makes lambda(tau) affine, not linear: ellipsoids need "
                         "external_wrench = 0")
    wheels = tuple(s[0] for s in states[k:])
    return {label: c + wheels for label, c in (("active", (0,) * k), ("separated", (-1,) * k))
            if all(ci in s for ci, s in zip(c, states[:k]))}


def pattern_label(system, states):
    """Readable pattern: ``"contact active, wheel 1 stick, wheel 2 slide+"``."""
    k = system.n_contact_rows
    if k == 2:
        parts = ["contact bilateral"]
    else:
        parts = ["contact active" if states[0] == 0 else "contact separated"]
    for name, s, lo, hi in zip(system.row_names[k:], states[k:], system.lo[k:], system.hi[k:]):
        parts.append(f"{name} {'fixed' if lo == hi else _WHEEL_STATES[s]}")
    return ", ".join(parts)


def pattern_map(system, states):
    """``(P, p)`` with ``lambda = P tau + p`` on the region of the pattern ``states``.

    Raises :class:`InputError` if ``D_FF`` is singular (dependent free rows).
    """
    states = np.asarray(states)
    n, n_a = system.C.shape
    free = states == 0
    lam_B = np.where(states < 0, system.lo, np.where(states > 0, system.hi, 0.0))
    P, p = np.zeros((n, n_a)), lam_B.copy()
    if free.any():
        D_FF = system.D[np.ix_(free, free)]
        ev = np.linalg.eigvalsh(D_FF)
        if ev[0] <= 1e-12 * max(ev[-1], 1e-300):
            names = [system.row_names[i] for i in np.flatnonzero(free)]
            raise InputError(f"the Delassus matrix is singular on the rows {names} (dependent constraints): "
                             "the contact forces are not unique, the set computation needs independent rows")
        rhs_p = system.c_ext[free] + system.D[np.ix_(free, ~free)] @ lam_B[~free]
        P[free] = -np.linalg.solve(D_FF, system.C[free])
        p[free] = -np.linalg.solve(D_FF, rhs_p)
    return P, p


def pattern_region(system, states, P=None, p=None):
    """``(A, b)``: the torques where the pattern holds are ``{tau : A tau <= b}`` (no box)."""
    states = np.asarray(states)
    if P is None:
        P, p = pattern_map(system, states)
    Wt, w0 = system.D @ P + system.C, system.D @ p + system.c_ext       # w = Wt tau + w0
    rows, rhs = [], []
    for i, s in enumerate(states):
        lo, hi = system.lo[i], system.hi[i]
        if s == 0:
            if np.isfinite(lo):
                rows.append(-P[i]), rhs.append(p[i] - lo)                  # lambda_i >= lo
            if np.isfinite(hi):
                rows.append(P[i]), rhs.append(hi - p[i])                   # lambda_i <= hi
        elif lo != hi:
            rows.append(s * Wt[i]), rhs.append(-s * w0[i])                 # -1: w_i >= 0, +1: w_i <= 0
    n_a = system.C.shape[1]
    return np.array(rows).reshape(-1, n_a), np.array(rhs)
