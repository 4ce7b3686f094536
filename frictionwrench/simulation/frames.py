"""What a frame of a simulated push shows: the snake's points and the force arrows (world frame {N}).

Computed from a :class:`~.trajectory.Trajectory` row by the compiled detection (:mod:`._geometry`),
so the arrows sit where the step's contacts were; used by the animation
(:mod:`frictionwrench.plotting.simulation`).
"""

import numpy as np

from ._geometry import GAP, NX, NY, RECORD, XB, YB, detect
from ._step import kinematics


def snake_points(traj, j):
    """``{"links": (n_l + 1, 2) tails and head tip, "wheels": (n_w, 2), "lateral": (n_w, 2)}`` at row j."""
    sc = traj.scene
    u, P = kinematics(traj.q[j], sc.links, sc.misc[0])
    k = sc.wheels[:, 0].astype(int)
    wheels = P[k] + sc.wheels[:, 1:2] * u[k]
    return {"links": P, "wheels": wheels, "lateral": np.stack([-u[k, 1], u[k, 0]], 1)}


def contact_arrows(traj, j):
    """``[((x, y, fx, fy), colour), ...]``: each contact force on the object (at its point, red) and
    each wheel's lateral force on its link (green), N, at row j (the forces of the step ending then)."""
    sc = traj.scene
    slots = np.empty((sc.n_slots, RECORD))
    u, P = kinematics(traj.q[max(j - 1, 0)], sc.links, sc.misc[0])
    detect(P, traj.object_pose[max(j - 1, 0)], sc.misc[1], sc.body, sc.obstacles, slots)
    lam = traj.lam[j, :2 * sc.n_slots].reshape(-1, 2)
    out = []
    for s in range(sc.n_slots):
        if lam[s, 0] > 0 and np.isfinite(slots[s, GAP]):
            n = slots[s, [NX, NY]]
            f = lam[s, 0] * n + lam[s, 1] * np.array([n[1], -n[0]])
            out.append(((slots[s, XB], slots[s, YB], f[0], f[1]), "tab:red"))
    pts = snake_points(traj, j)
    wheel_force = traj.lam[j, 2 * sc.n_slots:2 * sc.n_slots + sc.n_wheels]
    for k in range(sc.n_wheels):
        # the row is -t_k . v_k, so the wheel's force on its link is -lambda_k t_k
        f = -wheel_force[k] * pts["lateral"][k]
        out.append(((pts["wheels"][k, 0], pts["wheels"][k, 1], f[0], f[1]), "tab:green"))
    return out


def force_scale(traj, length):
    """m per N so that the largest force of the run is drawn ``length`` m long."""
    largest = np.abs(traj.lam).max(initial=0.0)
    return length / largest if largest > 0 else 0.0
