"""Compiled pieces of one Moreau-Jean step (docs/simulation.md, section 3).

The step from ``t_k`` to ``t_k + dt`` at the velocity level: with ``M``, ``h`` and the rows ``A``
evaluated at ``(q_k, v_k)``,

    v_free = v_k + dt M^-1 (B tau(t_k + theta dt) - h(q_k, v_k)),   V_free = V_k + dt I_obj^-1 f_obj
    u = A [v; V] = W P + c,   W = A I^-1 A^T (the Delassus matrix of docs/model.md eq. 20),
    c = A [v_free; V_free] (+ e A [v_k; V_k] on the closing contacts' normal rows, Newton's law)
    v_k+1 = v_free + M^-1 A_s^T P,   V_k+1 = V_free + I_obj^-1 A_o^T P
    q_k+1 = q_k + dt ((1 - theta) v_k + theta v_k+1)

with ``P`` the impulses (N s) of the contact problem of the step: the rows of docs/model.md
(``A = [-J_s, G^T]``) on velocities instead of accelerations. Rows, in this order: for each closing
slot (:mod:`._geometry`: gap predicted at ``g + gamma dt dg/dt <= eps``, ``eps`` the round-off of
the gaps, ``1e-12`` times the snake's length) its normal row and, with
friction, its tangential row ``t = (n_y, -n_x)``; the wheels' lateral rows (eq. 10); the object's
ground rows (world x, y at its COM) where ``mu_ground > 0``. Blocks (``btype``): 0 a box row
``lo <= P <= hi`` (a frictionless contact ``[0, inf)``, a wheel ``[-dt b_k, dt b_k]``), 1 a Coulomb
pair (normal, tangent; ``bpar`` = mu), 2 a disk pair ``|P| <= bpar`` (isotropic ground friction).
A ground model of another kind adds its rows after these and a block type of its own.
"""

import numpy as np

from ..solvers.jit import njit
from ._geometry import KERNEL_SOURCES, BODY, GAP, LINK, NX, NY, XB, XL, YB, YL, detect

BOX_ROW, CONE, DISK_PAIR = 0, 1, 2


@njit(depends=KERNEL_SOURCES)
def kinematics(q, links, base_point):
    """Link directions ``u`` (n_l, 2) and tails ``P`` (n_l + 1, 2, the last the head tip) in {N}."""
    n_l = links.shape[0]
    u = np.empty((n_l, 2))
    P = np.empty((n_l + 1, 2))
    th = q[2]
    for i in range(n_l):
        if i > 0:
            th += q[2 + i]
        u[i, 0], u[i, 1] = np.cos(th), np.sin(th)
    P[0, 0], P[0, 1] = q[0] - base_point * u[0, 0], q[1] - base_point * u[0, 1]
    for i in range(n_l):
        P[i + 1, 0] = P[i, 0] + links[i, 0] * u[i, 0]
        P[i + 1, 1] = P[i, 1] + links[i, 0] * u[i, 1]
    return u, P


@njit(inline="always")
def point_row(row, q, P, link, x, y, dx, dy):
    """``row`` (n_s) = d . Jp(x) of the point (x, y) fixed on ``link``: its velocity along d."""
    row[:] = 0.0
    row[0], row[1] = dx, dy
    row[2] = -dx * (y - q[1]) + dy * (x - q[0])
    for k in range(link):                              # joint k at the tail of link k + 1
        row[3 + k] = -dx * (y - P[k + 1, 1]) + dy * (x - P[k + 1, 0])


@njit(depends=KERNEL_SOURCES)
def mass_and_bias(q, v, links, u, P):
    """``M_s`` (n_s, n_s) and ``h(q, v)`` (n_s) of :mod:`frictionwrench.model.dynamics`."""
    n_l, n = links.shape[0], q.shape[0]
    M = np.zeros((n, n))
    h = np.zeros(n)
    Jx, Jy = np.empty(n), np.empty(n)
    omega = np.empty(n_l)
    w = q[2] * 0.0 + v[2]
    for i in range(n_l):
        if i > 0:
            w += v[2 + i]
        omega[i] = w
    for i in range(n_l):
        cx, cy = P[i, 0] + links[i, 3] * u[i, 0], P[i, 1] + links[i, 3] * u[i, 1]
        point_row(Jx, q, P, i, cx, cy, 1.0, 0.0)
        point_row(Jy, q, P, i, cx, cy, 0.0, 1.0)
        bx, by = -links[i, 3] * omega[i] ** 2 * u[i, 0], -links[i, 3] * omega[i] ** 2 * u[i, 1]
        bx += omega[0] ** 2 * (q[0] - P[0, 0])            # the base point's lever, base_point u_0
        by += omega[0] ** 2 * (q[1] - P[0, 1])
        for j in range(i):
            bx -= links[j, 0] * omega[j] ** 2 * u[j, 0]
            by -= links[j, 0] * omega[j] ** 2 * u[j, 1]
        m = links[i, 1]
        for a in range(n):
            h[a] += m * (Jx[a] * bx + Jy[a] * by)
            for b in range(n):
                M[a, b] += m * (Jx[a] * Jx[b] + Jy[a] * Jy[b])
        for a in range(n):                             # angular row: theta_1 and the joints below link i
            ra = 1.0 if (a == 2 or (3 <= a < 3 + i)) else 0.0
            if ra != 0.0:
                for b in range(n):
                    rb = 1.0 if (b == 2 or (3 <= b < 3 + i)) else 0.0
                    M[a, b] += links[i, 2] * ra * rb
    return M, h


@njit(depends=KERNEL_SOURCES)
def rows(q, X, u, P, links, misc, wheels, body, obstacles, dt, gamma, v, V, slots, A, btype, bpar, lo, hi,
         rslot, e_row, ghost):
    """Detect the slots and fill the rows of the step (module docstring); returns the row count.

    ``A`` (max_rows, n_s + 3); per row its block type, parameter, bounds, slot (-1 - k wheel k, -1000
    ground) and restitution. ``slots`` (n_slots, RECORD) receives the detection. A slot with
    ``ghost[s]`` (a link inside the object at the start) has no row until its gap opens; then
    ``ghost[s]`` is cleared.
    """
    n = q.shape[0]
    detect(P, X, misc[1], body, obstacles, slots)
    tmp = np.empty(n)
    r = 0
    for s in range(slots.shape[0]):
        g = slots[s, GAP]
        if ghost[s]:
            if g > misc[2]:
                ghost[s] = False
            continue
        if not g < np.inf:
            continue
        j = int(slots[s, BODY])
        mu, e = (body[7], body[8]) if j < 0 else (obstacles[j, 6], obstacles[j, 7])
        nx, ny = slots[s, NX], slots[s, NY]
        for k in range(2 if mu > 0 else 1):
            dx, dy = (nx, ny) if k == 0 else (ny, -nx)
            point_row(tmp, q, P, int(slots[s, LINK]), slots[s, XL], slots[s, YL], dx, dy)
            A[r, :n] = -tmp
            A[r, n:] = 0.0
            if j < 0:
                A[r, n], A[r, n + 1] = dx, dy
                A[r, n + 2] = (slots[s, XB] - X[0]) * dy - (slots[s, YB] - X[1]) * dx
            if k == 0:
                un = np.dot(A[r, :n], v) + np.dot(A[r, n:], V)
                if g + gamma * dt * un > misc[2]:     # not closing (beyond the round-off of gaps): no row
                    break
            btype[r] = CONE if mu > 0 else BOX_ROW
            bpar[r], lo[r], hi[r] = mu, (0.0 if k == 0 else -np.inf), np.inf
            rslot[r], e_row[r] = s, (e if k == 0 else 0.0)
            r += 1
    for k in range(wheels.shape[0]):                   # lateral rows, eq. 10: -t_k . v_k
        i = int(wheels[k, 0])
        x, y = P[i, 0] + wheels[k, 1] * u[i, 0], P[i, 1] + wheels[k, 1] * u[i, 1]
        point_row(tmp, q, P, i, x, y, -u[i, 1], u[i, 0])
        A[r, :n] = -tmp
        A[r, n:] = 0.0
        btype[r], bpar[r], lo[r], hi[r] = BOX_ROW, 0.0, -dt * wheels[k, 2], dt * wheels[k, 2]
        rslot[r], e_row[r] = -1 - k, 0.0
        r += 1
    if body[9] > 0:                                    # the object's ground friction, world x and y
        for k in range(2):
            A[r, :] = 0.0
            A[r, n + k] = 1.0
            btype[r], bpar[r], lo[r], hi[r] = DISK_PAIR, dt * body[9], -np.inf, np.inf
            rslot[r], e_row[r] = -1000, 0.0
            r += 1
    return r


@njit(depends=KERNEL_SOURCES)
def delassus(A, R, M, body, v_free, V_free, u_prev, e_row):
    """``W = A I^-1 A^T`` (R, R), ``c`` (R) and ``Minv A_s^T`` (n_s, R) of the first R rows."""
    n = M.shape[0]
    As = np.ascontiguousarray(A[:R, :n])
    MiAt = np.linalg.solve(M, As.T.copy())
    W = As @ MiAt
    inv_o = np.array([1.0 / body[0], 1.0 / body[0], 1.0 / body[1]])
    c = np.empty(R)
    for a in range(R):
        for b in range(R):
            W[a, b] += A[a, n] * A[b, n] * inv_o[0] + A[a, n + 1] * A[b, n + 1] * inv_o[1] \
                + A[a, n + 2] * A[b, n + 2] * inv_o[2]
        c[a] = np.dot(A[a, :n], v_free) + np.dot(A[a, n:n + 3], V_free) + e_row[a] * min(u_prev[a], 0.0)
    for a in range(R):
        for b in range(a):
            W[a, b] = W[b, a] = 0.5 * (W[a, b] + W[b, a])
    return W, c, MiAt
