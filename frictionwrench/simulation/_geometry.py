"""Compiled contact detection: the gaps between the links (capsules) and the object or obstacles.

Every candidate contact has a fixed *slot* (so that a step can warm-start from the last one):
per link, the object's features (a disk: 1, its centre against the link; a box: 6, its four
vertices against the link and the link's two ends against the box), then per obstacle its features
(a half-plane: 2, the link's ends; a segment: 4, its ends against the link and the link's ends
against it). A slot's row is its gap ``g`` (m, < 0 in penetration), the unit normal ``n`` from the
link into the other body (world frame {N}), the contact point on the link's surface and the one on
the other body. A slot whose feature does not apply (a box vertex nearest the link's end is the
vertex feature's, not the end's; a joint is the head of the link below it, never also the tail of the
link above, so that one point has one row) has ``g = inf``. Units m; angles rad.
"""

from pathlib import Path

import numpy as np

from ..solvers.jit import njit

#: the compiled modules of the simulation: each kernel's disk cache is stamped with all of them
KERNEL_SOURCES = tuple(str(Path(__file__).with_name(f"{m}.py"))
                       for m in ("_geometry", "_step", "_nsgs", "_loop"))

#: columns of a slot's record: gap, nx, ny, link, x_link, y_link, x_body, y_body, body (-1 object, j obstacle)
GAP, NX, NY, LINK, XL, YL, XB, YB, BODY = range(9)
RECORD = 9
#: object shapes and obstacle kinds as stored in the scene arrays
DISK, BOX = 0, 1
HALF_PLANE, SEGMENT = 0, 1


@njit(depends=KERNEL_SOURCES)
def slots_per_link(shape, kinds):
    """Number of slots of one link: the object's features and every obstacle's."""
    n = 1 if shape == DISK else (6 if shape == BOX else 0)
    for k in kinds:
        n += 2 if k == HALF_PLANE else 4
    return n


@njit(inline="always")
def _closest(ax, ay, bx, by, px, py):
    """Parameter ``t`` in [0, 1] of the point of segment ab nearest p."""
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    if L2 <= 0.0:
        return 0.0
    t = ((px - ax) * dx + (py - ay) * dy) / L2
    return min(1.0, max(0.0, t))


@njit(inline="always")
def _put(rec, gap, nx, ny, link, xl, yl, xb, yb, body):
    rec[GAP], rec[NX], rec[NY], rec[LINK] = gap, nx, ny, link
    rec[XL], rec[YL], rec[XB], rec[YB], rec[BODY] = xl, yl, xb, yb, body


@njit(inline="always")
def _point_vs_link(rec, ax, ay, bx, by, px, py, side_x, side_y, r_link, r_body, link, body):
    """Point p (radius ``r_body``) against link segment ab (radius ``r_link``); the normal of a
    point on the segment's interior is the link's normal towards the side of ``side`` (signed gap)."""
    t = _closest(ax, ay, bx, by, px, py)
    cx, cy = ax + t * (bx - ax), ay + t * (by - ay)
    ux, uy = bx - ax, by - ay
    L = np.hypot(ux, uy)
    if 0.0 < t < 1.0 and L > 0.0:
        nx, ny = -uy / L, ux / L
        if nx * (side_x - ax) + ny * (side_y - ay) < 0.0:
            nx, ny = -nx, -ny
        d = nx * (px - cx) + ny * (py - cy)
    else:
        d = np.hypot(px - cx, py - cy)
        if d <= 0.0:
            rec[GAP] = np.inf
            return
        nx, ny = (px - cx) / d, (py - cy) / d
    _put(rec, d - r_link - r_body, nx, ny, link, cx + r_link * nx, cy + r_link * ny,
         px - r_body * nx, py - r_body * ny, body)


@njit(inline="always")
def _end_vs_box(rec, ex, ey, X, hx, hy, ccx, ccy, r_link, link):
    """Link end e against the box (centre c, angle X[2], half sides hx, hy): its signed distance
    to the nearest face; ``inf`` where the nearest feature is a vertex (the vertex slot's)."""
    ca, sa = np.cos(X[2]), np.sin(X[2])
    lx = ca * (ex - ccx) + sa * (ey - ccy)
    ly = -sa * (ex - ccx) + ca * (ey - ccy)
    dx, dy = abs(lx) - hx, abs(ly) - hy
    if dx > 0.0 and dy > 0.0:
        rec[GAP] = np.inf
        return
    if dx >= dy:
        ox, oy, sd = (1.0 if lx >= 0 else -1.0), 0.0, dx
    else:
        ox, oy, sd = 0.0, (1.0 if ly >= 0 else -1.0), dy
    wx, wy = ca * ox - sa * oy, sa * ox + ca * oy                 # outward face normal in {N}
    _put(rec, sd - r_link, -wx, -wy, link, ex - r_link * wx, ey - r_link * wy, ex - sd * wx, ey - sd * wy, -1)


@njit(depends=KERNEL_SOURCES)
def detect(P, X, radius, body, obstacles, out):
    """Fill ``out`` (n_slots, RECORD) for link tails/heads ``P`` (n_l + 1, 2) and object pose ``X``.

    ``body`` is the scene's object record (:mod:`.scene`), ``obstacles`` (n_o, 8) its obstacles.
    """
    n_l = P.shape[0] - 1
    shape = int(body[2])
    slot = 0
    ca, sa = np.cos(X[2]), np.sin(X[2])
    ccx = X[0] + ca * body[5] - sa * body[6]                        # the shape's centre in {N}
    ccy = X[1] + sa * body[5] + ca * body[6]
    for i in range(n_l):
        ax, ay, bx, by = P[i, 0], P[i, 1], P[i + 1, 0], P[i + 1, 1]
        if shape == DISK:
            _point_vs_link(out[slot], ax, ay, bx, by, ccx, ccy, ccx, ccy, radius, body[3], i, -1)
            slot += 1
        elif shape == BOX:
            hx, hy = body[3], body[4]
            for sx, sy in ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)):
                vx = ccx + ca * sx * hx - sa * sy * hy
                vy = ccy + sa * sx * hx + ca * sy * hy
                _point_vs_link(out[slot], ax, ay, bx, by, vx, vy, ccx, ccy, radius, 0.0, i, -1)
                slot += 1
            out[slot, GAP] = np.inf
            if i == 0:
                _end_vs_box(out[slot], ax, ay, X, hx, hy, ccx, ccy, radius, i)
            _end_vs_box(out[slot + 1], bx, by, X, hx, hy, ccx, ccy, radius, i)
            slot += 2
        for j in range(obstacles.shape[0]):
            ob = obstacles[j]
            if int(ob[0]) == HALF_PLANE:             # point (ob[1], ob[2]), outward unit normal (ob[3], ob[4])
                for ex, ey in ((ax, ay), (bx, by)):
                    if i > 0 and ex == ax and ey == ay:   # a joint: the head slot of the link below has it
                        out[slot, GAP] = np.inf
                        slot += 1
                        continue
                    d = ob[3] * (ex - ob[1]) + ob[4] * (ey - ob[2])
                    _put(out[slot], d - radius, -ob[3], -ob[4], i, ex - radius * ob[3], ey - radius * ob[4],
                         ex - d * ob[3], ey - d * ob[4], j)
                    slot += 1
            else:                                    # segment (ob[1], ob[2]) - (ob[3], ob[4]), radius ob[5]
                mx, my = 0.5 * (ob[1] + ob[3]), 0.5 * (ob[2] + ob[4])
                _point_vs_link(out[slot], ax, ay, bx, by, ob[1], ob[2], mx, my, radius, ob[5], i, j)
                out[slot + 1, GAP] = np.inf
                if ob[1] != ob[3] or ob[2] != ob[4]:
                    _point_vs_link(out[slot + 1], ax, ay, bx, by, ob[3], ob[4], mx, my, radius, ob[5], i, j)
                slot += 2
                for ex, ey in ((ax, ay), (bx, by)):
                    out[slot, GAP] = np.inf
                    t = _closest(ob[1], ob[2], ob[3], ob[4], ex, ey)
                    joint = i > 0 and ex == ax and ey == ay
                    if 0.0 < t < 1.0 and not joint:  # an end of the obstacle is the other slots'
                        px, py = ob[1] + t * (ob[3] - ob[1]), ob[2] + t * (ob[4] - ob[2])
                        _point_vs_link(out[slot], ex, ey, ex, ey, px, py, px, py, radius, ob[5], i, j)
                    slot += 1
    return slot
