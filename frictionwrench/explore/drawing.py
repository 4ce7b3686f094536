"""The geometry the page draws for a :class:`~frictionwrench.explore.numbers.View` (m and N, world frame {N}).

The snake at its posture (base pose 0), the object as a disc about its COM through the contact
point, and the forces at the chosen torque as arrows on one scale (m per N) for every force:
the force the snake applies to the object at each object contact (its normal and tangential
rows together: ``lambda_n n + lambda_t t``), the reaction of an obstacle on the snake, and the
ground's force on each wheel's link, ``-lambda_k t_k`` (docs/model.md section 2).
"""

import math
from dataclasses import dataclass

import numpy as np

from ..model.snake import perp, unit

#: the longest arrow (the largest force on the torque ellipse) as a fraction of the snake's length
ARROW_FRACTION = 0.35

#: the coordinate pairs of the wrench projections: (f_x, f_y), (f_x, m_z), (f_y, m_z)
PROJECTIONS = ((0, 1), (0, 2), (1, 2))

WRENCH_NAMES = ("f_x [N]", "f_y [N]", "m_z [N m]")


@dataclass
class Arrows:
    """Arrows of one kind: tails ``x0, y0`` and heads ``x1, y1`` (m), forces (N) and where they act."""

    label: str
    x0: list
    y0: list
    x1: list
    y1: list
    force: list
    name: list


@dataclass
class Drawing:
    """The snake, the object and the force arrows of a view."""

    joints: np.ndarray            #: (n_l + 1, 2) link ends, tail first (m)
    com: np.ndarray               #: (2,) the snake's COM (m)
    object_center: np.ndarray     #: (2,) the object's COM (m)
    object_radius: float          #: m
    arrows: list                  #: :class:`Arrows`, one per kind
    scale: float                  #: arrow length per force (m/N)
    bar_force: float              #: the scale bar's force (N), a round number
    extent: tuple                 #: (x_min, x_max, y_min, y_max) of everything drawn (m)


def nice(value):
    """The largest of 1, 2, 5 times a power of ten that is at most ``value`` (> 0)."""
    power = 10.0 ** math.floor(math.log10(value))
    return max(m * power for m in (1.0, 2.0, 5.0) if m * power <= value * (1 + 1e-12))


def snake_drawing(view):
    """The :class:`Drawing` of ``view``."""
    task, q, lam = view.posture.task, view.posture.q, np.asarray(view.solution.lam, dtype=float)
    snake = task.snake
    joints = snake.joint_positions(q)
    u = unit(snake.link_angles(q))
    length = float(snake.lengths.sum())
    scale = ARROW_FRACTION * length / view.ellipse.force_max if view.ellipse.force_max > 0 else 0.0
    pushed = Arrows("force on the object (contact)", [], [], [], [], [], [])
    leaned = Arrows("obstacle's force on the snake", [], [], [], [], [], [])
    wheels = Arrows("ground's force on a wheel", [], [], [], [], [], [])
    row = 0
    for i, ct in enumerate(task.contacts):
        p = snake.point_position(q, ct.link, ct.position)
        n, t = ct.side * perp(u[ct.link]), u[ct.link]
        f = lam[row] * n + (lam[row + 1] * t if ct.n_rows == 2 else 0.0)
        row += ct.n_rows
        into, sign = (pushed, 1.0) if ct.touches == "object" else (leaned, -1.0)
        _add(into, p, sign * f, scale, f"contact {i + 1} (link {ct.link + 1})")
    if view.settings.scenario != 1:
        for k, s in zip(task.wheel_links, task.wheel_positions):
            _add(wheels, snake.point_position(q, k, s), -lam[row] * perp(u[k]), scale, f"wheel {k + 1}")
            row += 1
    first = next((ct for ct in task.contacts if ct.touches == "object"), task.contacts[0])
    off = np.asarray(task.obj.com_offset, dtype=float)
    t0 = u[first.link]
    p0 = snake.point_position(q, first.link, first.position)
    center = p0 + off[0] * t0 + off[1] * first.side * perp(t0)
    radius = float(np.hypot(*off)) or 0.05 * length
    arrows = [a for a in (pushed, leaned, wheels) if a.x0]
    xs = np.concatenate([joints[:, 0], [center[0] - radius, center[0] + radius]] + [a.x1 for a in arrows])
    ys = np.concatenate([joints[:, 1], [center[1] - radius, center[1] + radius]] + [a.y1 for a in arrows])
    bar = nice(view.ellipse.force_max) if view.ellipse.force_max > 0 else 0.0
    return Drawing(joints, snake.center_of_mass(q), center, radius, arrows, scale, bar,
                   (float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max())))


def _add(arrows, point, force, scale, name):
    arrows.x0.append(float(point[0]))
    arrows.y0.append(float(point[1]))
    arrows.x1.append(float(point[0] + scale * force[0]))
    arrows.y1.append(float(point[1] + scale * force[1]))
    arrows.force.append(float(np.hypot(*force)))
    arrows.name.append(name)


def ellipse_outline(center, generator, i, j, points=181):
    """The outline (points, 2) of the projection onto coordinates ``(i, j)`` of the ellipsoid
    ``{center + generator u : ||u|| <= 1}`` (a segment traced twice where it is degenerate)."""
    L = np.asarray(generator, dtype=float)[[i, j]]
    U, s, _ = np.linalg.svd(L, full_matrices=True)
    s = np.concatenate([s, np.zeros(2)])[:2]
    t = np.linspace(0, 2 * np.pi, points)
    return np.asarray(center, dtype=float)[[i, j]] + np.stack([np.cos(t), np.sin(t)], axis=1) @ (U * s).T
