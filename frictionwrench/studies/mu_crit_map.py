"""The critical friction coefficient over a problem's joint grid (the case study's 784 configurations).

Each configuration is placed by the polar coordinates ``(|COM|, angle COM)`` of the
snake's COM relative to the contact point in the contact link's frame (Fig. 2, docs/model.md
section 5), computed for all configurations at once.
"""

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..contact.system import ContactSystem
from ..errors import InputError
from ..io.output import atomic_path
from .continuation import critical_friction


@dataclass
class MuCritMap:
    """``mu_crit`` per configuration.

    Attributes
    ----------
    joints : ndarray, (N, n_a)
        Joint angles (deg).
    com_r : ndarray, (N,)
        ``|COM|`` (m).
    com_angle : ndarray, (N,)
        ``angle COM`` (rad, in (-pi, pi]).
    mu_crit : ndarray, (N,)
    wheel_link : ndarray of int, (N,)
        0-based link of the wheel that needs ``mu_crit`` (-1 without wheels).
    contact : ndarray of str, (N,)
        Contact pattern at the torque that needs it (``"active"`` or ``"separated"``).
    """

    joints: np.ndarray
    com_r: np.ndarray
    com_angle: np.ndarray
    mu_crit: np.ndarray
    wheel_link: np.ndarray
    contact: np.ndarray


def mu_crit_map(problem, joints=None, base=(0.0, 0.0, 0.0)):
    """``mu_crit`` at every configuration of ``problem.grid()`` (or of ``joints``, deg, (N, n_a)).

    ``base`` is the base pose ``(x, y, theta)`` (m, m, rad); the values do not depend on it.
    """
    task = problem.task
    joints = problem.grid() if joints is None else np.atleast_2d(np.asarray(joints, dtype=float))
    n_a = task.snake.n_joints
    if joints.ndim != 2 or joints.shape[1] != n_a or not np.all(np.isfinite(joints)):
        raise InputError(f"joints must be finite with shape (N, {n_a}) in deg, got {joints.shape}")
    base = task.snake.configuration(np.zeros(n_a), base)[:3]
    q = np.hstack([np.broadcast_to(base, (len(joints), 3)), np.radians(joints)])
    crit = critical_friction(ContactSystem.assemble(task, q, 3))
    r, ang = task.com_polar(q)
    return MuCritMap(joints, r, ang, crit.mu_crit, crit.wheel_link, crit.contact)


def write_mu_crit_csv(result: MuCritMap, path):
    """Write the map as CSV (atomically: a temporary file in the same folder, then a rename).

    Columns, named as in the sweep CSVs (the unit ends the name): ``phi_1_deg .. phi_na_deg,
    com_r_m, com_angle_deg, mu_crit, wheel_link`` (the link number as problem files count
    it, 1..n_links; 0 without wheels), ``contact``.
    """
    n_a = result.joints.shape[1]
    header = [f"phi_{i + 1}_deg" for i in range(n_a)] + ["com_r_m", "com_angle_deg", "mu_crit", "wheel_link",
                                                        "contact"]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for j, r, a, m, k, c in zip(result.joints, result.com_r, result.com_angle, result.mu_crit,
                                    result.wheel_link, result.contact):
            writer.writerow([f"{x:g}" for x in j] + [f"{r:.9g}", f"{np.degrees(a):.9g}", f"{m:.12g}", int(k) + 1, c])
    return Path(path)


def mu_crit_summary(result: MuCritMap, mu_s):
    """One paragraph comparing a friction coefficient ``mu_s`` (the paper's 0.1) with the map."""
    mu = result.mu_crit
    n = mu.size
    enough = int(np.sum(mu <= mu_s))
    lo, med, hi = np.min(mu), np.median(mu), np.max(mu)
    i_lo, i_hi = int(np.argmin(mu)), int(np.argmax(mu))
    fmt = lambda i: ", ".join(f"{x:g}" for x in result.joints[i])  # noqa: E731
    return (f"The critical friction coefficient mu_crit (the smallest mu_s at which no wheel reaches its "
            f"friction bound anywhere on the torque ellipsoid, so that scenario 2 equals scenario 3) ranges "
            f"over the {n} configurations from {lo:.4g} (joints {fmt(i_lo)} deg) to {hi:.4g} (joints "
            f"{fmt(i_hi)} deg), median {med:.4g}. With mu_s = {mu_s:g}, {enough} of {n} configurations "
            f"({100 * enough / n:.1f} %) have mu_crit <= mu_s and behave exactly as with ideal wheels; in the "
            f"other {n - enough} some torque on the ellipsoid makes a wheel slide, so scenario 2 lies strictly "
            f"between scenarios 1 and 3 there. mu_crit refers to the torque region tau^T W tau <= 1 (eq. 34) and "
            f"scales with the torque: for the region scaled by s it is s mu_crit, since "
            f"lambda(s tau; mu_s) = s lambda(tau; mu_s / s).")
