"""The critical friction of a ground of coulomb or limit-surface friction (docs/model.md section 10).

``mu_crit`` is the smallest scale ``mu`` of the ground's coefficients (its largest ``mu_lat``, every
ratio kept) from which no torque of the ellipsoid ``tau^T W tau <= 1`` makes a ground contact slide:
scenario 2 then equals scenario 3. The limit sets scale with ``mu``, so for one torque every contact
sticks exactly when ``mu >= g(tau)``, ``g(tau)`` the least scale at which some sticking answer lies in
every set (where ``D`` is singular the sticking forces are not unique: the cone program finds one in
the sets whenever there is one, because it is then optimal). Without an external wrench ``g`` is
positively homogeneous, so its maximum over the ellipsoid lies on its boundary: ``g`` is found by
bisection on ``mu`` for torque directions on the boundary (all of them in one batched cone program
per step), and the largest is refined (2 joints: a golden-section search on the angle). Unlike the
wheels' closed form (:func:`.continuation.critical_friction`) this is a search: the value found is a
lower bound of ``mu_crit``, exact to the bisection's tolerance where the best direction is found.
"""

import numpy as np

from ..contact.system import ContactSystem
from ..solvers.socp import solve_socp

#: bisection steps on mu (relative precision 2^-STEPS of the bracket)
STEPS = 40


def ground_critical_friction(system, n_directions=None):
    """The :class:`~.continuation.CriticalFriction` of a task with a ground (see the module doc):
    ``wheel_link`` is then the ground link that slides last, ``per_wheel`` each ground contact's
    largest use of its set at ``mu_crit`` (``||S_k^-1 lambda_k||``, times ``mu_crit``)."""
    from .continuation import CriticalFriction

    task, q = system.task, system.q
    unit = ContactSystem.assemble(task.with_(mu=1.0), q, 2)
    n_a = unit.C.shape[-1]
    T = np.linalg.inv(np.linalg.cholesky(unit.W)).T
    if n_a == 1:
        x = np.array([[1.0], [-1.0]])
    elif n_a == 2:
        n = n_directions or 120
        angle = 2 * np.pi * np.arange(n) / n
        x = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    else:
        x = np.random.default_rng(0).normal(size=(n_directions or 200 * n_a, n_a))
        x /= np.linalg.norm(x, axis=1, keepdims=True)
    stuck = ContactSystem.assemble(task, q, 3)
    g = _least_scale(unit, x @ T.T, stuck)
    j = int(np.argmax(g))
    if n_a == 2:
        step = 2 * np.pi / len(x)
        a, b = np.arctan2(x[j, 1], x[j, 0]) - step, np.arctan2(x[j, 1], x[j, 0]) + step
        at = lambda t: np.array([[np.cos(t), np.sin(t)]]) @ T.T  # noqa: E731
        ratio = (np.sqrt(5) - 1) / 2
        for _ in range(40):
            m1, m2 = b - ratio * (b - a), a + ratio * (b - a)
            v = _least_scale(unit, np.concatenate([at(m1), at(m2)]), stuck)
            a, b = (m1, b) if v[1] >= v[0] else (a, m2)
        t = 0.5 * (a + b)
        best_x = np.array([np.cos(t), np.sin(t)])
        refined = float(_least_scale(unit, at(t), stuck)[0])
        if refined < g[j]:
            best_x, refined = x[j], float(g[j])
    else:
        best_x, refined = x[j], float(g[j])
    tau = T @ best_x
    sol = solve_socp(unit.D, unit.c(tau), unit.lo, unit.hi, unit.blocks, unit.semi_axes * refined)
    rows = np.array(unit.blocks)
    s = (unit.semi_axes * refined).reshape(rows.shape)
    use = np.linalg.norm(np.where(s > 0, sol.lam[rows] / np.where(s > 0, s, 1.0), 0.0), axis=1) * refined
    links = task.ground_contacts().links
    contact = "active" if unit.n_contact_rows == 1 and sol.lam[0] > 0 else (
        "separated" if unit.n_contact_rows == 1 else "bilateral")
    return CriticalFriction(refined, int(links[int(np.argmax(use))]), contact, tau, use)


def _least_scale(unit, tau, stuck):
    """``g(tau)`` (S,) for torques ``tau`` (S, n_a): the least scale of the unit system's limit sets at
    which every ground contact sticks, by bisection from the scale at which the sticking answer of
    scenario 3 (``stuck``, the same rows free) lies in every set (an upper bound of ``g``)."""
    from ..contact import solve_contact

    c = unit.c(tau)
    lam = solve_contact(stuck, tau).lam
    rows = np.array(unit.blocks)
    s = unit.semi_axes.reshape(rows.shape)
    x = np.where(s > 0, lam[:, rows] / np.where(s > 0, s, 1.0), 0.0)
    hi = np.linalg.norm(x, axis=2).max(axis=1) * (1 + 1e-9) + np.finfo(float).tiny

    def sticks(scale):     # (an answer not found counts as sliding: the value found can then only rise)
        res = solve_socp(unit.D, c, unit.lo, unit.hi, unit.blocks, unit.semi_axes[None] * scale[:, None],
                         rescue=False)
        return np.all(res.state == 0, axis=1) & res.success

    for _ in range(60):           # (the bound holds in exact arithmetic; round-off may want a little more)
        ok = sticks(hi)
        if ok.all():
            break
        hi = np.where(ok, hi, 1.01 * hi)
    lo = np.zeros(len(tau))
    for _ in range(STEPS):
        mid = 0.5 * (lo + hi)
        ok = sticks(mid)
        lo, hi = np.where(ok, lo, mid), np.where(ok, mid, hi)
    return hi
