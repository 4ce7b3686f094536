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
the restriction does not lower it (a bilateral point contact has one pattern, every
torque). The scenario 3 solution is the scenario 2 solution
exactly when it satisfies the bounds, hence
``mu_crit = max_{P, k} sqrt(g_Pk^T W^-1 g_Pk) / (m_k g)``.
"""

from dataclasses import dataclass

import numpy as np

from ..contact.system import ContactSystem
from ..errors import InputError
from ..metrics import Maxima, maxima
from .friction_path import friction_path
from .ground_critical import ground_critical_friction


@dataclass
class CriticalFriction:
    """``mu_crit`` and where it is attained, for one configuration or a batch of K.

    Attributes
    ----------
    mu_crit : float, or (K,)
        Smallest ``mu_s`` with scenario 2 = scenario 3 on the whole torque ellipsoid.
    wheel_link : int or None, or (K,) int with -1 for none
        0-based link of the wheel that reaches its bound last (None without wheels).
    contact : str, or (K,) str
        The contact pattern at that torque, ``"active"`` or ``"separated"`` (``"bilateral"``
        for a point contact).
    tau : ndarray, (n_a,) or (K, n_a)
        The torque (N m, on the ellipsoid's boundary) at which that wheel's scenario 3
        force ``|lambda_k| = mu_crit m_k g``.
    per_wheel : ndarray, (n_w,) or (K, n_w)
        The same coefficient for each wheel alone (max over the patterns).
    """

    mu_crit: object
    wheel_link: object
    contact: object
    tau: np.ndarray
    per_wheel: np.ndarray

    def to_dict(self):
        """JSON-ready dict of one configuration's result."""
        return {"mu_crit": float(self.mu_crit), "wheel_link": self.wheel_link, "contact": self.contact,
                "tau": self.tau.tolist(), "per_wheel": self.per_wheel.tolist()}


def critical_friction(system: ContactSystem):
    """The exact critical friction coefficient of a scenario 2 or 3 system, or of a batch (see module doc);
    with a coulomb or limit-surface ground, the search of :mod:`.ground_critical`.

    Needs ``external_wrench = 0`` (then ``lambda`` is homogeneous in ``tau``). The contact
    patterns are active and separated for the normal contact, the one bilateral pattern
    for a point contact.
    """
    if system.scenario == 1:
        raise InputError("critical_friction needs the wheel rows: pass a scenario 2 or 3 system")
    if np.any(np.asarray(system.task.external_wrench) != 0):
        raise InputError("critical_friction needs external_wrench = 0 (lambda is then homogeneous in tau)")
    if system.task.ground is not None:            # a search (docs/model.md section 10)
        if system.has_cones:
            raise InputError("critical_friction of a ground with friction at the object is not computed: the "
                             "problem is not convex")
        if not system.is_batch:
            return ground_critical_friction(system)
        parts = [ground_critical_friction(ContactSystem.assemble(system.task, q, system.scenario)) for q in system.q]
        field = lambda f: np.array([getattr(p, f) for p in parts])  # noqa: E731
        return CriticalFriction(field("mu_crit"), field("wheel_link"), field("contact"), field("tau"),
                                field("per_wheel"))
    if system.has_cones or len(system.task.contacts) > 1:
        return _critical_friction_patterns(system)
    batch = system.as_batch()
    D, C, W = batch.D, batch.C, batch.W
    (K, n, n_a), k0 = C.shape, system.n_contact_rows
    b = system.task.friction_bounds(1.0)                                  # (n_w,) N per unit mu_s
    wheels = np.array(system.task.wheel_links, dtype=int)
    per_wheel = np.zeros((K, b.size))
    best = [np.zeros(K), np.full(K, -1), np.full(K, "active" if k0 == 1 else "bilateral"), np.zeros((K, n_a))]
    rows = np.arange(n)
    patterns = [(rows, "active" if k0 == 1 else "bilateral")] + ([(rows[1:], "separated")] if k0 == 1 else [])
    Winv = np.linalg.inv(W)
    for S, contact in (patterns if b.size else []):     # no wheels: mu_crit = 0
        Kmat = -np.linalg.solve(D[:, S[:, None], S], C[:, S])           # lambda_S = Kmat tau, (K, |S|, n_a)
        g = Kmat[:, S >= k0]                                              # the wheel rows, (K, n_w, n_a)
        Winv_g = np.einsum("kab,kwb->kwa", Winv, g)
        g2 = np.maximum(np.einsum("kwa,kwa->kw", g, Winv_g), 0.0)
        value = np.sqrt(g2) / b
        per_wheel = np.maximum(per_wheel, value)
        j = np.argmax(value, axis=1)
        top = value[np.arange(K), j]
        tau = Winv_g[np.arange(K), j] / np.maximum(np.sqrt(g2[np.arange(K), j]), 1e-300)[:, None]
        if contact == "active":         # lambda_c >= 0
            holds = np.einsum("ka,ka->k", Kmat[:, 0], tau) >= 0
        elif contact == "separated":    # w_c = C_c tau + D_cS lambda_S >= 0
            holds = (np.einsum("ka,ka->k", C[:, 0], tau)
                     + np.einsum("ki,ki->k", D[:, 0, S], np.einsum("kia,ka->ki", Kmat, tau))) >= 0
        else:                           # a bilateral contact holds for every torque
            holds = np.ones(K, dtype=bool)
        better = top > best[0]
        best[0] = np.where(better, top, best[0])
        best[1] = np.where(better, wheels[j], best[1])
        best[2] = np.where(better, contact, best[2])
        best[3] = np.where(better[:, None], np.where(holds[:, None], tau, -tau), best[3])
    if system.is_batch:
        return CriticalFriction(best[0], best[1], best[2], best[3], per_wheel)
    link = int(best[1][0])
    return CriticalFriction(float(best[0][0]), None if link < 0 else link, str(best[2][0]), best[3][0], per_wheel[0])


@dataclass
class FrictionCurves:
    """``Psi_max`` and ``Omega_max`` (W/s) against ``mu_s``, with the scenario 1 and 3 levels.

    ``maxima`` is the batch :class:`~frictionwrench.Maxima` of the points ``mu`` (N,), whose fields
    the curves also have: ``psi_max``, ``omega_max`` (N,) W/s, the maximizing torques
    ``tau_psi_max``, ``tau_omega_max`` (N, n_a) N m; ``method`` per point is ``"eigen"``
    (``mu_s = 0`` or ``mu_s >= mu_crit``: exact) or the searched maxima's ``"piecewise"``
    (``"sampled"`` where contacts have friction cones).
    """

    mu: np.ndarray
    maxima: Maxima
    method: list
    critical: CriticalFriction
    s1: Maxima
    s3: Maxima

    def __getattr__(self, name):
        if name in ("psi_max", "omega_max", "tau_psi_max", "tau_omega_max"):   # the fields of the maxima
            return getattr(self.maxima, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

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
    """Maxima at each ``mu``: exact at 0 and from ``mu_crit`` on, searched in between."""
    out = {}
    inner = [m for m in mus if 0 < m < mu_crit]
    if inner:
        searched = maxima(ContactSystem.stack([ContactSystem.assemble(task, q, 2, mu=m) for m in inner]),
                         **sampling)
        out.update((m, searched[k]) for k, m in enumerate(inner))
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
    wheels = system.n_contact_rows == 1 and task.ground is None
    for i, m in enumerate(grid if wheels else []):   # breakpoints of the maximizers' paths
        # next to where they maximize (friction_path follows the paper's one frictionless contact only)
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
        Options of :func:`frictionwrench.maxima` (its method ``"piecewise"``) for ``0 < mu_s < mu_crit``.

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
    field = lambda f: np.array([getattr(m, f) for m in ms])  # noqa: E731
    curve = Maxima(field("psi_max"), field("omega_max"), field("tau_psi_max"), field("tau_omega_max"), "continuation",
                   0, field("psi_max_upper"), field("omega_max_upper"))
    return FrictionCurves(mus, curve, [m.method for m in ms], critical, s1, s3)


# -- several contacts, friction at them (docs/model.md section 9) ---------------------------
def _pattern_names(task, arrays):
    """The name of each contact pattern (in :func:`frictionwrench.metrics.contact_patterns`' order):
    one state per contact of ``task``, joined by ``","``."""
    from ..metrics import contact_patterns, pattern_layout

    names = {0: "separated", 1: "stick", 2: "slide+", 3: "slide-"}
    n_u, _ = pattern_layout(arrays)
    out = []
    for codes in contact_patterns(arrays):
        it_u, it_c = iter(codes[:n_u]), iter(codes[n_u:])
        out.append(",".join(names[next(it_c)] if ct.mu > 0 else ("active" if next(it_u) else "separated")
                            for ct in task.contacts))
    return np.array(out)


def _critical_friction_patterns(system):
    """:func:`critical_friction` for several contacts or cone rows: over every contact pattern
    (frictionless contacts active or separated; cones separated, stick, slide+, slide-), the wheel
    forces of scenario 3 are linear in ``tau`` on a polyhedral cone of torques, and the largest
    ``|lambda_k|`` on it is found exactly (:func:`frictionwrench.metrics.maxima.row_reach`).
    ``contact`` names the pattern, one state per contact joined by ``","``."""
    from ..metrics import MaximaProblem, row_reach

    s3 = system if system.scenario == 3 else ContactSystem.assemble(system.task, system.q, 3)
    arrays = MaximaProblem.of(s3)
    K, n, n_a = arrays.C.shape
    b = system.task.friction_bounds(1.0)
    if not b.size:
        best = [np.zeros(K), np.full(K, -1), np.full(K, ""), np.zeros((K, n_a))]
        per_wheel = np.zeros((K, 0))
    else:
        reach = row_reach(arrays, system.n_contact_rows + np.arange(b.size))
        per_wheel = reach.value / b
        w, k = np.argmax(per_wheel, axis=1), np.arange(K)
        pattern = reach.pattern[k, w]
        best = [per_wheel[k, w], np.where(per_wheel[k, w] > 0, np.array(system.task.wheel_links)[w], -1),
                np.where(pattern >= 0, _pattern_names(system.task, arrays)[pattern], ""), reach.tau[k, w]]
    if system.is_batch:
        return CriticalFriction(best[0], best[1], best[2], best[3], per_wheel)
    link = int(best[1][0])
    return CriticalFriction(float(best[0][0]), None if link < 0 else link, str(best[2][0]), best[3][0], per_wheel[0])
