"""The compiled time loop: :func:`advance` runs steps of :mod:`._step` solved by :mod:`._nsgs`.

One call advances one simulation by ``n_steps`` (all its state in arrays updated in place, so a
caller can stop and resume: a Python torque callback calls it one step at a time, a failed step
returns to Python to be solved by the reference solver). ``nogil``: a batch runs on threads.

Energy (docs/simulation.md, section 4), accumulated per step from its own formula, with
``v_theta = (1 - theta) v_k + theta v_k+1`` and ``D = v_k+1 - v_k`` (snake and object):
work ``dt (tau . B^T v_theta + f_obj . V_theta)``; dissipated at the contacts ``-P . A v_theta``;
scheme ``(theta - 1/2) ||D||_I^2``; velocity terms ``dt h . v_theta - 0.5 v_k+1^T (M_k+1 - M_k) v_k+1``.
Then ``work = (T - T_0) + dissipated + scheme + velocity terms`` holds to round-off.
"""

import numpy as np

from ..solvers.jit import njit
from ._geometry import KERNEL_SOURCES, RECORD
from ._nsgs import solve_step
from ._step import CONE, delassus, kinematics, mass_and_bias, rows

#: columns of the energy record: kinetic, work, dissipated, scheme, velocity terms (J)
KINETIC, WORK, DISSIPATED, SCHEME, VELOCITY_TERMS = range(5)
#: state codes (as :mod:`frictionwrench.solvers.fc2d`), and ACTIVE for a closed frictionless contact
SEPARATED, STICK, SLIDE_POS, SLIDE_NEG, ACTIVE = range(5)


@njit(inline="always")
def _torque(tt, tv, t, out):
    """Linear interpolation of the torque table at ``t`` (held constant outside it)."""
    for a in range(tv.shape[1]):
        out[a] = np.interp(t, tt, tv[:, a])


@njit(inline="always")
def _kinetic(M, v, body, V):
    return 0.5 * (v @ (M @ v)) + 0.5 * (body[0] * (V[0] ** 2 + V[1] ** 2) + body[1] * V[2] ** 2)


@njit(depends=KERNEL_SOURCES)
def _states(R, btype, bpar, lo, hi, rslot, P, n_slots, n_w, st, lam, wh, gr, dt):
    """Per slot, wheel and ground row: its state code and force (impulse / dt)."""
    st[:] = SEPARATED
    lam[:] = 0.0
    wh[:] = 0.0
    gr[:] = 0.0
    r = 0
    while r < R:
        s = rslot[r]
        if s >= 0:
            lam[s, 0] = P[r] / dt
            if btype[r] == CONE:
                lam[s, 1] = P[r + 1] / dt
                if P[r] > 0:
                    st[s] = STICK if abs(P[r + 1]) < bpar[r] * P[r] * (1 - 1e-12) else (
                        SLIDE_POS if P[r + 1] > 0 else SLIDE_NEG)
                r += 2
                continue
            st[s] = ACTIVE if P[r] > 0 else SEPARATED
        elif s > -1000:
            k = -1 - s
            wh[k] = P[r] / dt
            st[n_slots + k] = SLIDE_POS if P[r] >= hi[r] else (SLIDE_NEG if P[r] <= lo[r] else STICK)
        else:
            gr[0], gr[1] = P[r] / dt, P[r + 1] / dt
            st[n_slots + n_w] = STICK if np.hypot(P[r], P[r + 1]) < bpar[r] * (1 - 1e-12) else SLIDE_POS
            r += 2
            continue
        r += 1


@njit(inline="always")
def _rows_times(A, R, v, V):
    """``A[:R] [v; V]``, the rows' velocities."""
    n = v.shape[0]
    out = np.empty(R)
    for r in range(R):
        acc = 0.0
        for j in range(n):
            acc += A[r, j] * v[j]
        out[r] = acc + A[r, n] * V[0] + A[r, n + 1] * V[1] + A[r, n + 2] * V[2]
    return out


@njit(depends=KERNEL_SOURCES)
def workspace(n, n_slots, n_w):
    """Scratch arrays of one simulation's steps (module functions fill them)."""
    m = 2 * n_slots + n_w + 2
    return (np.zeros((m, n + 3)), np.zeros(m, np.int64), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m, np.int64),
            np.zeros(m), np.empty((n_slots, RECORD)), np.zeros(n - 3), np.zeros(m))


@njit(depends=KERNEL_SOURCES)
def begin(state, t, dt, theta, gamma, tt, tv, links, misc, wheels, body, obstacles, warm, ws, ghost):
    """The contact problem of the step from ``state`` at ``t``: ``(R, W, c, MiAt, vf, Vf, M, h)``;
    ``ws[9]`` (P) holds the warm start, ``ws[8]`` the torques at ``t + theta dt``."""
    A, btype, bpar, lo, hi, rslot, e_row, slots, tau, P = ws
    n = links.shape[0] + 2
    n_slots = slots.shape[0]
    n_w = wheels.shape[0]
    q, v, X, V = state[:n], state[n:2 * n], state[2 * n:2 * n + 3], state[2 * n + 3:]
    u, Pj = kinematics(q, links, misc[0])
    M, h = mass_and_bias(q, v, links, u, Pj)
    _torque(tt, tv, t + theta * dt, tau)
    rhs = -h.copy()
    rhs[3:] += tau
    vf = v + dt * np.linalg.solve(M, rhs)
    Vf = V + dt * body[10:13] / np.array([body[0], body[0], body[1]])
    R = rows(q, X, u, Pj, links, misc, wheels, body, obstacles, dt, gamma, v, V, slots, A, btype, bpar, lo, hi,
             rslot, e_row, ghost)
    u_prev = _rows_times(A, R, v, V)
    W, c, MiAt = delassus(A, R, M, body, vf, Vf, u_prev, e_row)
    for r in range(R):                                 # warm start from the last step's impulses
        s = rslot[r]
        k = 1 if (r > 0 and rslot[r - 1] == s and btype[r] != 0) else 0
        P[r] = warm[s, k] if s >= 0 else (warm[n_slots - 1 - s, 0] if s > -1000 else warm[n_slots + n_w, k])
    return R, W, c, MiAt, vf, Vf, M, h


@njit(depends=KERNEL_SOURCES)
def finish(state, dt, theta, R, ws, MiAt, vf, Vf, M, h, links, misc, wheels, body, warm, acc, st, lam, wh, gr,
           slip):
    """Apply the impulses ``ws[9][:R]``: the new state, energies (module docstring), forces, states."""
    A, btype, bpar, lo, hi, rslot, e_row, slots, tau, P = ws
    n = links.shape[0] + 2
    n_slots, n_w = slots.shape[0], wheels.shape[0]
    q, v, X, V = state[:n], state[n:2 * n], state[2 * n:2 * n + 3], state[2 * n + 3:]
    Io = np.array([body[0], body[0], body[1]])
    Pr = P[:R].copy()
    v1 = vf + MiAt @ Pr
    V1 = Vf + (np.ascontiguousarray(A[:R, n:]).T @ Pr) / Io
    vt, Vt = (1 - theta) * v + theta * v1, (1 - theta) * V + theta * V1
    dv, dV = v1 - v, V1 - V
    acc[WORK] += dt * (tau @ vt[3:] + body[10:13] @ Vt)
    acc[DISSIPATED] -= Pr @ _rows_times(A, R, vt, Vt)
    acc[SCHEME] += (theta - 0.5) * (dv @ (M @ dv) + Io @ (dV * dV))
    hv = dt * (h @ vt)
    T_pred = _kinetic(M, v1, body, V1)
    _states(R, btype, bpar, lo, hi, rslot, Pr, n_slots, n_w, st, lam, wh, gr, dt)
    u_new = -_rows_times(A, R, v1, np.zeros(3))        # t_k . v_k+1 on the wheel rows of the step
    for r in range(R):
        if rslot[r] < 0 and rslot[r] > -1000:
            slip[-1 - rslot[r]] = u_new[r]
    q += dt * vt
    X += dt * Vt
    v[:] = v1
    V[:] = V1
    u, Pj = kinematics(q, links, misc[0])
    M1, _ = mass_and_bias(q, v, links, u, Pj)
    acc[KINETIC] = _kinetic(M1, v, body, V)
    acc[VELOCITY_TERMS] += hv - (acc[KINETIC] - T_pred)
    warm[:] = 0.0
    warm[:n_slots] = lam * dt
    warm[n_slots:n_slots + n_w, 0] = wh * dt
    warm[n_slots + n_w] = gr * dt


@njit(nogil=True, depends=KERNEL_SOURCES)
def advance(state, t0, dt, theta, gamma, n_steps, start, every, tt, tv, links, misc, wheels, body, obstacles,
            warm, acc, ghost, tol, max_iter, rec, rec_lam, rec_wh, rec_slip, rec_st, rec_E, rec_res):
    """Advance ``state = [q (n_s), v (n_s), X (3), V (3)]`` by up to ``n_steps`` steps from step ``start``
    (at time ``t0 + start dt``).

    Row ``j`` of the records holds the time and state after step ``j * every`` (row 0 is the caller's)
    and the forces of that step. ``warm`` (n_slots + n_w + 1, 2) holds the last impulses per slot,
    wheel and ground; ``acc`` (5) the energy accumulators; ``ghost`` the slots without rows
    (:func:`._step.rows`). Returns ``(steps done, last residual)``:
    fewer steps than asked where a step's residual exceeds ``accept = tol * 1e3`` (that step is not
    taken: the caller solves it otherwise).
    """
    n = links.shape[0] + 2
    n_w = wheels.shape[0]
    n_slots = warm.shape[0] - n_w - 1
    ws = workspace(n, n_slots, n_w)
    st = np.zeros(n_slots + n_w + 1, np.int8)
    lam, wh, gr, slip = np.zeros((n_slots, 2)), np.zeros(n_w), np.zeros(2), np.zeros(n_w)
    err = 0.0
    for i in range(n_steps):
        g = start + i
        R, W, c, MiAt, vf, Vf, M, h = begin(state, t0 + g * dt, dt, theta, gamma, tt, tv, links, misc, wheels, body,
                                            obstacles, warm, ws, ghost)
        err, _ = solve_step(W, c, R, ws[1], ws[2], ws[3], ws[4], ws[9], tol, max_iter)
        if not err <= tol * 1e3:
            return i, err
        finish(state, dt, theta, R, ws, MiAt, vf, Vf, M, h, links, misc, wheels, body, warm, acc, st, lam, wh, gr,
               slip)
        if (g + 1) % every == 0:
            j = (g + 1) // every
            rec[j, 0] = t0 + (g + 1) * dt
            rec[j, 1:] = state
            rec_lam[j, :, :2] = lam
            rec_wh[j, :n_w] = wh
            rec_wh[j, n_w:] = gr
            rec_slip[j] = slip
            rec_st[j] = st
            rec_E[j] = acc
            rec_res[j] = err
    return n_steps, err
