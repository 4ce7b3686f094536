"""The friction continuation: ``Psi_max(mu_s)``, ``Omega_max(mu_s)`` and ``mu_crit`` (eqs. 11, 32-34,
docs/model.md section 4).

``mu_s = 0`` is scenario 1; from the critical friction coefficient ``mu_crit`` on, no
wheel reaches its bound anywhere on the torque ellipsoid ``tau^T W tau <= 1`` and
scenario 2 equals scenario 3 for every torque.

``mu_crit`` is exact. In scenario 3 (no external wrench) the forces are linear in
``tau`` on each contact pattern: ``lambda = K_P tau`` with ``K_P = -D_PP^-1 C_P`` on
the half-space where that pattern holds (contact active: ``lambda_c >= 0``; separated:
``w_c >= 0``). The largest ``|g^T tau|`` over the ellipsoid is ``sqrt(g^T W^-1 g)``,
attained at ``+-W^-1 g / sqrt(g^T W^-1 g)``; one of the two lies in the half-space, so
the restriction does not lower it. The scenario 3 solution is the scenario 2 solution
exactly when it satisfies the bounds, hence
``mu_crit = max_{P, k} sqrt(g_Pk^T W^-1 g_Pk) / (m_k g)``.
"""

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from ..contact.system import ContactSystem
from ..errors import InputError
from ..metrics.maxima import Maxima, maxima
from .friction_path import friction_path


@dataclass
class CriticalFriction:
    """``mu_crit`` and where it is attained.

    Attributes
    ----------
    mu_crit : float
        Smallest ``mu_s`` with scenario 2 = scenario 3 on the whole torque ellipsoid.
    wheel_link : int or None
        0-based link of the wheel that reaches its bound last (None without wheels).
    contact : str
        The contact pattern at that torque, ``"active"`` or ``"separated"``.
    tau : ndarray, (n_a,)
        The torque (N m, on the ellipsoid's boundary) at which that wheel's scenario 3
        force ``|lambda_k| = mu_crit m_k g``.
    per_wheel : ndarray
        The same coefficient for each wheel alone (max over the patterns).
    """

    mu_crit: float
    wheel_link: object
    contact: str
    tau: np.ndarray
    per_wheel: np.ndarray

    def to_dict(self):
        return {"mu_crit": float(self.mu_crit), "wheel_link": self.wheel_link, "contact": self.contact,
                "tau": self.tau.tolist(), "per_wheel": self.per_wheel.tolist()}


def critical_friction(system: ContactSystem):
    """The exact critical friction coefficient of a scenario 2 or 3 system (see module doc).

    Needs ``external_wrench = 0`` (then ``lambda`` is homogeneous in ``tau``) and one
    configuration (``system[k]`` of a batch).
    """
    system.require_single("critical_friction")
    if system.scenario == 1:
        raise InputError("critical_friction needs the wheel rows: pass a scenario 2 or 3 system")
    if np.any(np.asarray(system.task.external_wrench) != 0):
        raise InputError("critical_friction needs external_wrench = 0 (lambda is then homogeneous in tau)")
    n, n_a = system.n_rows, system.W.shape[0]
    b = system.task.friction_bounds(1.0)
    chol = cho_factor(system.W)
    per_wheel = np.zeros(n - 1)
    best = (0.0, None, "active", np.zeros(n_a))
    for S, contact in ((np.arange(n), "active"), (np.arange(1, n), "separated")):
        K = -np.linalg.solve(system.D[np.ix_(S, S)], system.C[S])       # lambda_S = K tau
        for row in range(1, n):
            g = K[np.flatnonzero(S == row)[0]]
            Winv_g = cho_solve(chol, g)
            value = float(np.sqrt(max(g @ Winv_g, 0.0))) / b[row - 1]
            per_wheel[row - 1] = max(per_wheel[row - 1], value)
            if value > best[0]:
                tau = Winv_g / max(np.sqrt(g @ Winv_g), 1e-300)
                if contact == "active":
                    holds = K[0] @ tau >= 0                              # lambda_c >= 0
                else:
                    holds = system.C[0] @ tau + system.D[0, S] @ (K @ tau) >= 0   # w_c >= 0
                best = (value, system.task.wheel_links[row - 1], contact, tau if holds else -tau)
    return CriticalFriction(best[0], best[1], best[2], best[3], per_wheel)


@dataclass
class FrictionCurves:
    """``Psi_max`` and ``Omega_max`` (W/s) against ``mu_s``, with the scenario 1 and 3 levels.

    ``tau_psi_max``, ``tau_omega_max`` (N, n_a) are the maximizing torques (N m); ``method``
    per point is ``"eigen"`` (``mu_s = 0`` or ``mu_s >= mu_crit``: exact) or ``"sampled"``.
    """

    mu: np.ndarray
    psi_max: np.ndarray
    omega_max: np.ndarray
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    method: list
    critical: CriticalFriction
    s1: Maxima
    s3: Maxima

    @property
    def mu_crit(self):
        return self.critical.mu_crit

    def to_dict(self):
        """The ``frictionwrench continuation --json`` keys."""
        return {"mu": self.mu.tolist(), "psi_max": self.psi_max.tolist(), "omega_max": self.omega_max.tolist(),
                "mu_crit": float(self.mu_crit),
                "psi_max_s1": float(self.s1.psi_max), "omega_max_s1": float(self.s1.omega_max),
                "psi_max_s3": float(self.s3.psi_max), "omega_max_s3": float(self.s3.omega_max),
                "method": self.method, "critical_wheel_link": self.critical.wheel_link,
                "critical_tau": self.critical.tau.tolist()}


def _evaluate(task, q, mus, mu_crit, s1, s3, sampling):
    """Maxima at each ``mu``: exact at 0 and from ``mu_crit`` on, sampled in between."""
    out = {}
    inner = [m for m in mus if 0 < m < mu_crit]
    if inner:
        sampled = maxima(ContactSystem.stack([ContactSystem.assemble(task, q, 2, mu=m) for m in inner]),
                         **sampling)
        out.update((m, sampled[k]) for k, m in enumerate(inner))
    out.update({m: s1 for m in mus if m == 0})
    out.update({m: s3 for m in mus if m >= mu_crit and m > 0})
    return out


def _default_grid(task, q, mu_crit, s1, s3, n_initial, rounds, rtol, max_points, sampling):
    """Uniform start, the breakpoints of the maximizing torques' paths, then bisection where
    linear interpolation is off by more than ``rtol`` of the curve's range."""
    grid = np.linspace(0.0, mu_crit, n_initial)
    values = _evaluate(task, q, list(grid), mu_crit, s1, s3, sampling)
    system = ContactSystem.assemble(task, q, 2)
    kinks = []
    for i, m in enumerate(grid):   # breakpoints of the maximizers' paths next to where they maximize
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, n_initial - 1)]
        for tau in (values[m].tau_psi_max, values[m].tau_omega_max):
            bp = friction_path(system, tau).breakpoints
            kinks.extend(bp[(bp > lo) & (bp < hi)])
    kept = list(grid)
    for k in sorted(kinks):
        if np.min(np.abs(np.array(kept) - k)) > 1e-3 * mu_crit:
            kept.append(float(k))
    values.update(_evaluate(task, q, kept[n_initial:], mu_crit, s1, s3, sampling))
    mus = np.array(sorted(values))
    active = list(zip(mus[:-1], mus[1:]))
    for _ in range(rounds):
        if not active or len(values) >= max_points:
            break
        mids = [0.5 * (a + b) for a, b in active]
        values.update(_evaluate(task, q, mids, mu_crit, s1, s3, sampling))
        dev = np.zeros(len(active))
        for key in ("psi_max", "omega_max"):
            f = {m: getattr(v, key) for m, v in values.items()}
            span = max(np.ptp(list(f.values())), 1e-300)
            dev = np.maximum(dev, [abs(f[m] - 0.5 * (f[a] + f[b])) / span for (a, b), m in zip(active, mids)])
        active = [half for (a, b), m, e in zip(active, mids, dev) if e > rtol for half in ((a, m), (m, b))]
    return values


def friction_curves(task, q, mu=None, *, n_initial=17, rounds=3, rtol=2e-3, max_points=80, **sampling):
    """``Psi_max(mu_s)``, ``Omega_max(mu_s)`` for one configuration, from scenario 1 to scenario 3.

    Parameters
    ----------
    task : PushingTask
        With ``external_wrench = 0``.
    q : array_like, (n_s,)
        Configuration (m, rad).
    mu : array_like, optional
        Friction coefficients (>= 0). Default: from exactly 0 to ``mu_crit``: ``n_initial``
        uniform points, the breakpoints of the friction paths of the maximizing torques,
        then up to ``rounds`` bisections of the intervals where the curves bend by more
        than ``rtol`` of their range (at most about ``max_points`` points).
    **sampling
        Options of :func:`frictionwrench.maxima` (its method ``"sampled"``) for ``0 < mu_s < mu_crit``.

    Returns
    -------
    FrictionCurves
        At ``mu_s = 0`` and ``mu_s >= mu_crit`` the maxima are the exact scenario 1 and 3 ones.
    """
    if np.ndim(q) != 1:
        raise InputError(f"friction_curves takes one configuration q of shape (n_s,), got shape {np.shape(q)}")
    s3_system = ContactSystem.assemble(task, q, 3)
    critical = critical_friction(s3_system)       # first: it checks the task (no external wrench)
    s1 = maxima(ContactSystem.assemble(task, q, 1), method="eigen")
    s3 = maxima(s3_system, method="eigen")
    mu_crit = critical.mu_crit
    if mu is None:
        if mu_crit == 0:
            values = {0.0: s1}
        else:
            values = _default_grid(task, q, mu_crit, s1, s3, n_initial, rounds, rtol, max_points, sampling)
    else:
        mu = np.atleast_1d(np.asarray(mu, dtype=float))
        if mu.ndim != 1 or mu.size == 0 or not np.all(np.isfinite(mu)) or np.any(mu < 0):
            raise InputError(f"mu must be a non-empty list of finite values >= 0, got {mu.tolist()}")
        values = _evaluate(task, q, sorted(set(mu.tolist())), mu_crit, s1, s3, sampling)
    mus = np.array(sorted(values))
    ms = [values[m] for m in mus]
    return FrictionCurves(mus, np.array([m.psi_max for m in ms]), np.array([m.omega_max for m in ms]),
                          np.array([m.tau_psi_max for m in ms]), np.array([m.tau_omega_max for m in ms]),
                          [m.method for m in ms], critical, s1, s3)
