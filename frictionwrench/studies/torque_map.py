"""``||lambda||^2`` and ``||a_obj||^2`` over the torque ellipse of one configuration (Fig. 1(d)-(e)).

For a 2-joint snake, the torques ``tau = (tau_1, tau_2)`` (N m) on a regular grid covering
the ellipse ``tau^T W tau <= 1`` (eq. 34) are solved with the box LCP; grid points
outside the ellipse get NaN.
"""

from dataclasses import dataclass

import numpy as np

from ..contact import ContactSystem, solve_contact
from ..errors import InputError


@dataclass
class TorqueMap:
    """Values on a grid: ``tau_1`` (n,), ``tau_2`` (n,) in N m; ``lambda_norm2`` and
    ``a_obj_norm2`` (n, n) in W/s (rows along ``tau_2``), NaN outside the ellipse ``tau^T W tau <= 1``
    (``W`` (2, 2), eq. 34)."""

    scenario: int
    tau_1: np.ndarray
    tau_2: np.ndarray
    lambda_norm2: np.ndarray
    a_obj_norm2: np.ndarray
    W: np.ndarray


def torque_map(task, joints_deg, scenario, n=201):
    """Fig. 1(d)-(e) data for ``task`` at joint angles ``joints_deg`` (deg), base pose zero."""
    if task.snake.n_joints != 2:
        raise InputError(f"torque maps need a 2-joint snake (a plane of torques), got {task.snake.n_joints} joints")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise InputError(f"n must be an integer >= 3 (grid points per axis), got {n!r}")
    q = task.snake.configuration(np.radians(joints_deg))
    system = ContactSystem.assemble(task, q, scenario)
    half = np.sqrt(np.diag(np.linalg.inv(system.W)))         # extent of the ellipse along each axis
    t1 = np.linspace(-half[0], half[0], n)
    t2 = np.linspace(-half[1], half[1], n)
    T1, T2 = np.meshgrid(t1, t2)
    tau = np.stack([T1.ravel(), T2.ravel()], axis=1)
    inside = np.einsum("si,ij,sj->s", tau, system.W, tau) <= 1
    lam2 = np.full(tau.shape[0], np.nan)
    aobj2 = np.full(tau.shape[0], np.nan)
    sol = solve_contact(system, tau[inside])
    lam2[inside], aobj2[inside] = sol.lambda_norm2, sol.a_obj_norm2
    return TorqueMap(scenario, t1, t2, lam2.reshape(n, n), aobj2.reshape(n, n), system.W)
