"""The push of ``benchmarks/siconos_push.py`` in Siconos' own Moreau-Jean integrator.

Run by the system's Python (Debian's ``python3-siconos``: ``apt-get install -y python3-siconos``),
not by frictionwrench's: ``/usr/bin/python3 push_model.py spec.json out.npz``. It imports nothing
of frictionwrench: the snake's kinematics, mass matrix and velocity terms are written here again in
numpy (an independent implementation), and Siconos does the rest: ``MoreauJeanOSI`` (theta),
``TimeStepping``, one ``GenericMechanical`` problem per step with the disk contact as a
``NewtonImpactNSL`` row and each wheel as a ``RelayNSL`` row (the box ``|P| <= dt b`` on its impulse).

The snake is a ``LagrangianDS`` whose mass matrix and forces ``B tau - h(q_k, v_k)`` are set before
each step (the iteration matrix recomputed), its rows ``LagrangianLinearTIR`` whose ``C`` and ``e``
are set from the configuration at the step's start (``y = C q + e`` is the gap, so Siconos' own
activation test ``y + gamma dt dy/dt <= 0`` decides the contact), as frictionwrench evaluates them.
"""

import json
import sys
import time

import numpy as np
import siconos.kernel as sk
import siconos.numerics as sn


def chain(q, L, com, bp):
    n = len(L)
    th = q[2] + np.concatenate([[0.0], np.cumsum(q[3:])])
    u = np.stack([np.cos(th), np.sin(th)], 1)
    P = np.zeros((n + 1, 2))
    P[0] = q[:2] - bp * u[0]
    for i in range(n):
        P[i + 1] = P[i] + L[i] * u[i]
    return u, P


def point_jacobian(q, P, link, x):
    """(2, n_s): velocity of the point x fixed on ``link``."""
    J = np.zeros((2, q.size))
    J[:, 0:2] = np.eye(2)
    r = x - q[:2]
    J[:, 2] = [-r[1], r[0]]
    for k in range(link):
        r = x - P[k + 1]
        J[:, 3 + k] = [-r[1], r[0]]
    return J


def mass_and_bias(q, v, L, m, I, com, bp):
    n = len(L)
    u, P = chain(q, L, com, bp)
    omega = v[2] + np.concatenate([[0.0], np.cumsum(v[3:])])
    M = np.zeros((q.size, q.size))
    h = np.zeros(q.size)
    for i in range(n):
        c = P[i] + com[i] * u[i]
        J = point_jacobian(q, P, i, c)
        a = np.zeros(q.size)
        a[2] = 1.0
        a[3:3 + i] = 1.0
        # COM acceleration at qddot = 0: the centripetal terms of the links below and of link i
        bias = -com[i] * omega[i] ** 2 * u[i] - sum(L[j] * omega[j] ** 2 * u[j] for j in range(i))
        bias = bias + bp * omega[0] ** 2 * u[0]
        M += m[i] * J.T @ J + I[i] * np.outer(a, a)
        h += m[i] * J.T @ bias
    return M, h, u, P


def run(spec):
    L, m, I, com = (np.array(spec[k], float) for k in ("lengths", "masses", "inertias", "com"))
    bp = float(spec["base_point"])
    q0, v0 = np.array(spec["q0"], float), np.array(spec["v0"], float)
    X0 = np.array(spec["X0"], float)
    dt, steps, theta = float(spec["dt"]), int(spec["steps"]), float(spec["theta"])
    tau = np.array(spec["tau"], float)
    R, c_off = float(spec["radius"]), np.array(spec["centre_offset"], float)
    n = q0.size
    M0, _, _, _ = mass_and_bias(q0, v0, L, m, I, com, bp)
    snake = sk.LagrangianDS(q0, v0, M0)
    f_snake = np.zeros(n)
    snake.setFExtPtr(f_snake)
    obj = sk.LagrangianLinearTIDS(X0, np.zeros(3), np.diag([spec["object_mass"], spec["object_mass"],
                                                           spec["object_inertia"]]))
    nsds = sk.NonSmoothDynamicalSystem(0.0, dt * steps)
    nsds.insertDynamicalSystem(snake)
    nsds.insertDynamicalSystem(obj)
    contact_rel = sk.LagrangianLinearTIR(np.zeros((1, n + 3)), np.zeros(1))
    contact = sk.Interaction(sk.NewtonImpactNSL(0.0), contact_rel)
    nsds.link(contact, snake, obj)
    wheels = []
    for link, pos, b in zip(spec["wheel_links"], spec["wheel_positions"], spec["wheel_bounds"]):
        rel = sk.LagrangianLinearTIR(np.zeros((1, n)), np.array([-1e9]))      # always active
        inter = sk.Interaction(sk.RelayNSL(1, -dt * b, dt * b), rel)
        nsds.link(inter, snake)
        wheels.append((int(link), float(pos), rel, inter))
    def set_rows(q, X, u, P):
        """The contact row (its gap as ``y = C q + e``) and the wheels' lateral rows at (q, X)."""
        ca, sa = np.cos(X[2]), np.sin(X[2])
        centre = X[:2] + np.array([ca * c_off[0] - sa * c_off[1], sa * c_off[0] + ca * c_off[1]])
        a, bb = P[0], P[1]                         # the contact link, link 1
        s = np.clip((centre - a) @ (bb - a) / ((bb - a) @ (bb - a)), 0.0, 1.0)
        p = a + s * (bb - a)
        d = np.hypot(*(centre - p))
        nrm = (centre - p) / d
        xb = centre - R * nrm
        row = np.zeros(n + 3)
        row[:n] = -nrm @ point_jacobian(q, P, 0, p)
        row[n:n + 2] = nrm
        row[n + 2] = (xb[0] - X[0]) * nrm[1] - (xb[1] - X[1]) * nrm[0]
        contact_rel.jachq()[:, :] = row[None]
        contact_rel.e()[0] = (d - R) - row @ np.concatenate([q, X])
        for link, pos, rel, _ in wheels:
            x = P[link] + pos * u[link]
            t = np.array([-u[link, 1], u[link, 0]])
            rel.jachq()[:, :] = -(t @ point_jacobian(q, P, link, x))[None]

    _, _, u0, P0 = mass_and_bias(q0, v0, L, m, I, com, bp)
    set_rows(q0, X0, u0, P0)
    sim = sk.TimeStepping(nsds, sk.TimeDiscretisation(0.0, dt))
    osi = sk.MoreauJeanOSI(theta)
    sim.insertIntegrator(osi)
    osnspb = sk.GenericMechanical()
    osnspb.numericsSolverOptions().dparam[sn.SICONOS_DPARAM_TOL] = 1e-14
    osnspb.numericsSolverOptions().iparam[sn.SICONOS_IPARAM_MAX_ITER] = 100000
    sim.insertNonSmoothProblem(osnspb)
    out = {k: np.zeros((steps + 1, s)) for k, s in (("q", n), ("v", n), ("X", 3), ("V", 3), ("lam", 1 + len(wheels)))}
    out["q"][0], out["v"][0], out["X"][0] = q0, v0, X0
    t0 = time.perf_counter()
    for k in range(steps):
        q, v = snake.q().copy(), snake.velocity().copy()
        X = obj.q().copy()
        M, h, u, P = mass_and_bias(q, v, L, m, I, com, bp)
        snake.mass()[:, :] = M
        if k:                                      # (the first step builds W from M0 = M(q_0))
            osi.computeW(sim.nextTime(), snake, osi.W(snake))
        f_snake[:] = -h
        f_snake[3:] += tau
        snake.fExt()[:] = f_snake
        set_rows(q, X, u, P)
        osnspb.setHasBeenUpdated(False)
        sim.computeOneStep()
        sim.nextStep()
        out["q"][k + 1], out["v"][k + 1] = snake.q(), snake.velocity()
        out["X"][k + 1], out["V"][k + 1] = obj.q(), obj.velocity()
        out["lam"][k + 1] = [contact.lambda_(1)[0] / dt] + [w[3].lambda_(1)[0] / dt for w in wheels]
    out["seconds_per_step"] = np.array((time.perf_counter() - t0) / steps)
    return out


if __name__ == "__main__":
    spec = json.loads(open(sys.argv[1]).read())
    np.savez(sys.argv[2], **run(spec))
