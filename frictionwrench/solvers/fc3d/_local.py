"""The one-contact 3-D problem ``u = W r + b`` solved exactly (compiled): every solution, or the
one a Gauss-Seidel sweep wants.

Its solutions are of three kinds (``_core``): separated (``r = 0``, valid where ``b_n >= 0``), stick
(``r = -W^-1 b``, valid where it lies in the cone) and slide. A sliding force is
``r = r_n d(th)`` with ``d(th) = (1, mu cos th, mu sin th)``; ``u_n = 0`` gives
``r_n = -b_n / (W_n . d)``, and ``u_t`` must be antiparallel to ``e(th) = (cos th, sin th)``.
Multiplied by ``W_n . d``, the tangential velocity is ``v(th) = -b_n (W d)_t + b_t (W_n . d)``,
affine in ``(cos th, sin th)``, so ``g(th) = v x e`` is a trigonometric polynomial of degree 2:
with ``z = exp(i th)``, ``z^2 g`` is a polynomial of degree 4 whose roots on the unit circle are
every candidate direction (at most four; companion-matrix eigenvalues, each refined by Newton's
method on ``g`` to round-off). A candidate is a solution where ``r_n > 0`` and ``u_t . e <= 0``.
"""

import numpy as np

from ..jit import njit

EPS = 1e-14
#: candidates kept by :func:`candidates`: separated, stick, four slides
MAX_CANDIDATES = 6


@njit()
def _coefficients(W, b, mu):
    """``(a0, a1, b1, a2, b2)`` with ``g = a0 + a1 cos + b1 sin + a2 cos 2th + b2 sin 2th``."""
    bn, b1, b2 = b[0], b[1], b[2]
    px, qx, rx = -bn * W[1, 0] + b1 * W[0, 0], mu * (-bn * W[1, 1] + b1 * W[0, 1]), mu * (-bn * W[1, 2] + b1 * W[0, 2])
    py, qy, ry = -bn * W[2, 0] + b2 * W[0, 0], mu * (-bn * W[2, 1] + b2 * W[0, 1]), mu * (-bn * W[2, 2] + b2 * W[0, 2])
    return (rx - qy) / 2, -py, px, -(qy + rx) / 2, (qx - ry) / 2


@njit()
def _refine(c, th):
    """Newton's method on ``g`` from ``th``: ``(th, |g|)`` at the end."""
    for _ in range(40):
        cs, sn, c2, s2 = np.cos(th), np.sin(th), np.cos(2 * th), np.sin(2 * th)
        g = c[0] + c[1] * cs + c[2] * sn + c[3] * c2 + c[4] * s2
        dg = -c[1] * sn + c[2] * cs - 2 * c[3] * s2 + 2 * c[4] * c2
        if dg == 0.0:
            break
        step = g / dg
        th -= step
        if abs(step) <= 1e-15 * (1 + abs(th)):
            break
    cs, sn = np.cos(th), np.sin(th)
    return th, abs(c[0] + c[1] * cs + c[2] * sn + c[3] * np.cos(2 * th) + c[4] * np.sin(2 * th))


@njit()
def _slide(W, b, mu, th, out):
    """The sliding force of direction ``th`` into ``out`` (3,); True where it is a solution."""
    cs, sn = np.cos(th), np.sin(th)
    den = W[0, 0] + mu * (W[0, 1] * cs + W[0, 2] * sn)
    if den == 0.0:
        return False
    rn = -b[0] / den
    if not rn > 0.0:
        return False
    out[0], out[1], out[2] = rn, mu * rn * cs, mu * rn * sn
    scale = abs(b[0]) + abs(b[1]) + abs(b[2])
    for a in range(3):
        scale += (abs(W[a, 0]) + mu * abs(W[a, 1]) + mu * abs(W[a, 2])) * rn
    ut1 = W[1, 0] * out[0] + W[1, 1] * out[1] + W[1, 2] * out[2] + b[1]
    ut2 = W[2, 0] * out[0] + W[2, 1] * out[1] + W[2, 2] * out[2] + b[2]
    return ut1 * cs + ut2 * sn <= EPS * scale and abs(ut1 * sn - ut2 * cs) <= 1e-10 * scale


@njit()
def _stick(W, b, mu, out):
    """``r = -W^-1 b`` into ``out``; ``(solved, valid)``: W invertible, and ``r`` in the cone."""
    c00 = W[1, 1] * W[2, 2] - W[1, 2] * W[2, 1]
    c01 = W[1, 2] * W[2, 0] - W[1, 0] * W[2, 2]
    c02 = W[1, 0] * W[2, 1] - W[1, 1] * W[2, 0]
    det = W[0, 0] * c00 + W[0, 1] * c01 + W[0, 2] * c02
    size = np.abs(W).max()
    if not abs(det) > 1e-13 * size * size * size:
        return False, False
    inv = np.empty((3, 3))
    inv[0, 0], inv[1, 0], inv[2, 0] = c00, c01, c02
    inv[0, 1] = W[0, 2] * W[2, 1] - W[0, 1] * W[2, 2]
    inv[1, 1] = W[0, 0] * W[2, 2] - W[0, 2] * W[2, 0]
    inv[2, 1] = W[0, 1] * W[2, 0] - W[0, 0] * W[2, 1]
    inv[0, 2] = W[0, 1] * W[1, 2] - W[0, 2] * W[1, 1]
    inv[1, 2] = W[0, 2] * W[1, 0] - W[0, 0] * W[1, 2]
    inv[2, 2] = W[0, 0] * W[1, 1] - W[0, 1] * W[1, 0]
    for a in range(3):
        out[a] = -(inv[a, 0] * b[0] + inv[a, 1] * b[1] + inv[a, 2] * b[2]) / det
    for _ in range(2):   # one step of iterative refinement: r to round-off of W r + b = 0
        res = W @ out + b
        for a in range(3):
            out[a] -= (inv[a, 0] * res[0] + inv[a, 1] * res[1] + inv[a, 2] * res[2]) / det
    return True, out[0] >= 0.0 and np.hypot(out[1], out[2]) <= mu * out[0] * (1 + EPS) + 1e-300


@njit()
def _directions(W, b, mu, r0, dirs):
    """Candidate sliding directions into ``dirs``: the roots of ``z^2 g`` on the unit circle,
    or, where ``g`` vanishes identically, six fixed trials. ``(count, complete)``."""
    c = _coefficients(W, b, mu)
    big = max(abs(c[0]), abs(c[1]), abs(c[2]), abs(c[3]), abs(c[4]))
    scale = (np.abs(b).sum() + 1e-300) * np.abs(W).max() * max(mu, 1e-300)
    if big <= 1e-14 * scale:   # g = 0 for every direction: not enumerable
        th0 = np.arctan2(r0[2], r0[1]) if r0[1] != 0.0 or r0[2] != 0.0 else np.arctan2(-b[2], -b[1])
        for k in range(6):
            dirs[k] = th0 + k * np.pi / 3
        return 6, False
    h2, h1 = complex(c[3], -c[4]) / 2, complex(c[1], -c[2]) / 2
    poly = np.array([h2, h1, complex(c[0], 0.0), np.conj(h1), np.conj(h2)])
    lo, hi = 0, 4
    while abs(poly[lo]) <= 1e-13 * big:
        lo += 1
    while abs(poly[hi]) <= 1e-13 * big:
        hi -= 1
    deg = hi - lo
    count = 0
    if deg >= 1:
        comp = np.zeros((deg, deg), dtype=np.complex128)
        for k in range(deg):
            comp[0, k] = -poly[lo + 1 + k] / poly[lo]
        for k in range(1, deg):
            comp[k, k - 1] = 1.0
        for z in np.linalg.eigvals(comp):
            if 0.5 < abs(z) < 2.0:
                th, g = _refine(c, np.arctan2(z.imag, z.real))
                if g <= 1e-12 * big:
                    dirs[count] = th
                    count += 1
    return count, True


@njit()
def candidates(W, b, mu, r0, out):
    """Every solution of the one-contact problem into the rows of ``out`` (6, 3), duplicates
    removed: ``(count, complete)``, complete where the enumeration provably has them all
    (``W`` invertible and ``g`` not identically zero)."""
    count = 0
    size = np.abs(b).sum()
    if b[0] >= -EPS * size:
        out[0, :] = 0.0
        count = 1
    tmp = np.empty(3)
    solved, valid = _stick(W, b, mu, tmp)
    if valid:
        out[count, :] = tmp
        count += 1
    dirs = np.empty(6)
    nd, complete = _directions(W, b, mu, r0, dirs)
    for k in range(nd):
        if _slide(W, b, mu, dirs[k], tmp):
            new = True
            for j in range(count):
                if np.abs(out[j] - tmp).max() <= 1e-9 * (np.abs(tmp).max() + np.abs(out[j]).max()):
                    new = False
            if new and count < MAX_CANDIDATES:
                out[count, :] = tmp
                count += 1
    return count, complete and solved


@njit()
def _projected_step(W, b, mu, r0, out):
    """No solution found (round-off at a degenerate contact): a projected step on the cone."""
    w = max(abs(W[0, 0]), abs(W[1, 1]), abs(W[2, 2]), 1e-300)
    u = W @ r0 + b
    vn = r0[0] - (u[0] + mu * np.hypot(u[1], u[2])) / w
    v1, v2 = r0[1] - u[1] / w, r0[2] - u[2] / w
    s = np.hypot(v1, v2)
    if s <= mu * vn:
        out[0], out[1], out[2] = vn, v1, v2
    elif mu * s <= -vn:
        out[:] = 0.0
    else:
        a = (vn + mu * s) / (1 + mu * mu)
        out[0], out[1], out[2] = a, mu * a * v1 / s, mu * a * v2 / s


@njit()
def local_solve(W, b, mu, r0, out):
    """The solution of the one-contact problem that a sweep takes, into ``out`` (3,): separated or
    stick where one of them is valid (the nearer to ``r0`` if both are), else the sliding
    solution that Newton's method on ``g`` reaches from the direction of ``r0`` (or of ``-b_t``),
    else the nearest of all sliding solutions, else a projected step."""
    best = np.inf
    if b[0] >= -EPS * np.abs(b).sum():
        out[:] = 0.0
        best = r0[0] ** 2 + r0[1] ** 2 + r0[2] ** 2
    tmp = np.empty(3)
    solved, valid = _stick(W, b, mu, tmp)
    if valid:
        dist = ((tmp - r0) ** 2).sum()
        if dist < best:
            out[:] = tmp
            best = dist
    if best < np.inf:
        return
    c = _coefficients(W, b, mu)
    th0 = np.arctan2(r0[2], r0[1]) if r0[1] != 0.0 or r0[2] != 0.0 else np.arctan2(-b[2], -b[1])
    th, g = _refine(c, th0)
    if _slide(W, b, mu, th, out):
        return
    all_ = np.empty((MAX_CANDIDATES, 3))
    count, complete = candidates(W, b, mu, r0, all_)
    for k in range(count):
        dist = ((all_[k] - r0) ** 2).sum()
        if dist < best:
            out[:] = all_[k]
            best = dist
    if best == np.inf:
        _projected_step(W, b, mu, r0, out)
