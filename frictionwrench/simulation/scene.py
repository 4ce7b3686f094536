"""A simulation's scene: the task, its geometry and the scenario as the compiled step reads them.

docs/simulation.md, section 1. The object is placed from the first object contact of the task at
``q0``: the contact point ``p`` on link ``c``, the normal ``n`` (docs/model.md section 2), the COM at
``p + com_offset[0] t + com_offset[1] n``, the shape touching the link at ``p`` (its centre at
``p + (extent + link_radius) n``, ``extent`` the disk's radius or the box's half side along ``n``),
the object's body frame ``(t, z x t)`` at ``t = 0``: ``object_pose`` angles are those of that frame.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.shapes import Disk, Geometry, Segment
from ..model.task import PushingTask, check_scenario
from ._geometry import BOX, DISK, GAP, HALF_PLANE, RECORD, SEGMENT, detect, slots_per_link
from ._step import kinematics


@dataclass(frozen=True, eq=False)
class Scene:
    """Arrays of the compiled step (:mod:`._step`) and the initial object pose ``X0`` (x, y, angle)."""

    task: PushingTask
    geometry: Geometry
    scenario: int
    links: np.ndarray       #: (n_l, 4) length, mass, inertia, com
    misc: np.ndarray        #: (3,) base_point, link radius, the gaps' round-off (m)
    wheels: np.ndarray      #: (n_w, 3) link, position, bound b_k (N; inf for ideal wheels)
    body: np.ndarray        #: (13,) mass, inertia, shape, r | hx, hy, cx, cy, mu, e, mu_ground m g, f_obj (3)
    obstacles: np.ndarray   #: (n_o, 8) kind, x0, y0, x1 | nx, y1 | ny, radius, mu, e
    X0: np.ndarray          #: (3,) the object's initial pose

    @property
    def n_slots(self):
        return self.links.shape[0] * int(slots_per_link(int(self.body[2]), self.obstacles[:, 0].astype(np.int64)))

    @property
    def n_wheels(self):
        return self.wheels.shape[0]

    def gaps(self, q, X=None):
        """The gap (m) of every slot at ``q`` and object pose ``X`` (default the start), (n_slots,)."""
        slots = np.empty((self.n_slots, RECORD))
        u, P = kinematics(np.asarray(q, dtype=float), self.links, self.misc[0])
        detect(P, self.X0 if X is None else np.asarray(X, dtype=float), self.misc[1], self.body, self.obstacles,
               slots)
        return slots[:, GAP]

    def initial_penetration(self, q0):
        """True for the slots of links that start inside the object or an obstacle (a posture the
        instantaneous analysis allows, whose links need no room): they get no row until they come
        out (:func:`._step.rows`), so the simulation does not start with an impact nobody asked for."""
        return self.gaps(q0) < -self.misc[2]

    def slot_names(self):
        """One name per slot: ``"link 1 object"``, ``"link 2 obstacle 1"`` (links and obstacles from 1)."""
        per = []
        if int(self.body[2]) == DISK:
            per.append("object")
        else:
            per += [f"object vertex {k}" for k in range(1, 5)] + ["object tail", "object head"]
        for j, ob in enumerate(self.obstacles):
            ends = ("tail", "head") if int(ob[0]) == HALF_PLANE else ("end a", "end b", "tail", "head")
            per += [f"obstacle {j + 1} {e}" for e in ends]
        return [f"link {i + 1} {p}" for i in range(self.links.shape[0]) for p in per]


def build_scene(task, q0, scenario=2, geometry=None, restitution=0.0):
    """The :class:`Scene` of ``task`` at the initial configuration ``q0`` (module docstring)."""
    if not isinstance(task, PushingTask):
        raise InputError(f"task must be a PushingTask, got {type(task).__name__}")
    if task.welded_base or task.contact_type != "normal":
        raise InputError("simulate needs a floating base and unilateral contacts (welded_base=False, "
                         f"contact_type='normal'), got welded_base={task.welded_base}, "
                         f"contact_type={task.contact_type!r}")
    scenario = check_scenario(scenario)
    geometry = Geometry() if geometry is None else geometry
    if not isinstance(geometry, Geometry):
        raise InputError(f"geometry must be a Geometry, got {type(geometry).__name__}")
    e = float(restitution)
    if not 0.0 <= e <= 1.0:
        raise InputError(f"restitution must lie in 0..1, got {restitution!r}")
    snake = task.snake
    q0 = snake.check_q(q0, "q0")
    if q0.ndim != 1:
        raise InputError(f"q0 must be one configuration of shape ({snake.n_dof},), got {q0.shape}")
    links = np.stack([snake.lengths, snake.masses, snake.inertias, snake.com], axis=1)
    r_link = geometry.link_radius
    wheels = np.zeros((0, 3))
    if scenario != 1:
        b = task.friction_bounds() if scenario == 2 else np.full(len(task.wheel_links), np.inf)
        wheels = np.stack([np.array(task.wheel_links, float), np.array(task.wheel_positions, float), b], axis=1)
    body, X0 = _place_object(task, geometry, q0, r_link, e)
    obstacles = [_obstacle_row(ob) for ob in geometry.obstacles]
    for ct in task.contacts:       # each fixed body of the instantaneous analysis: a post at its contact
        if ct.touches == "obstacle":
            tc = _unit(snake.link_angles(q0)[ct.link])
            nc = ct.side * np.array([-tc[1], tc[0]])
            centre_c = snake.point_position(q0, ct.link, ct.position) + (r_link + geometry.post_radius) * nc
            post = Segment(centre_c, centre_c, geometry.post_radius, mu=ct.mu, restitution=e)
            obstacles.append(_obstacle_row(post))
    obstacles = np.array(obstacles, dtype=float).reshape(-1, 8)
    misc = np.array([snake.base_point, r_link, 1e-12 * snake.lengths.sum()])
    return Scene(task, geometry, scenario, links, misc, wheels, body, obstacles, X0)


def _place_object(task, geometry, q0, r_link, e):
    """The object's record of :class:`Scene` and its pose at ``q0`` (the module docstring)."""
    snake = task.snake
    on_object = [ct for ct in task.contacts if ct.touches == "object"]
    ref = on_object[0] if on_object else task.contacts[0]
    t_vec = _unit(snake.link_angles(q0)[ref.link])
    n_vec = ref.side * np.array([-t_vec[1], t_vec[0]])
    p = snake.point_position(q0, ref.link, ref.position)
    off = task.obj.com_offset
    com = p + off[0] * t_vec + off[1] * n_vec
    body = np.zeros(13)
    body[0], body[1] = task.obj.mass, task.obj.inertia
    shape = geometry.shape
    if isinstance(shape, Disk):
        radius = shape.radius if shape.radius is not None else float(np.hypot(*off)) - r_link
        if not radius > 0:
            raise InputError(f"the default disk radius |com_offset| - link_radius = {radius:g} m is not > 0; "
                             "give the disk's radius")
        body[2], body[3], extent = DISK, radius, radius
    else:
        body[2], body[3], body[4] = BOX, shape.sides[0] / 2, shape.sides[1] / 2
        extent = shape.sides[1] / 2
    centre = p + (extent + r_link) * n_vec
    # the shape's centre in the body frame (t, z x t) relative to the COM
    d = centre - com
    body[5], body[6] = d @ t_vec, d @ np.array([-t_vec[1], t_vec[0]])
    body[7] = on_object[0].mu if on_object else 0.0
    body[8] = e
    body[9] = geometry.mu_ground * task.obj.mass * task.g
    body[10:13] = task.external_wrench
    return body, np.array([com[0], com[1], np.arctan2(t_vec[1], t_vec[0])])


def _unit(theta):
    return np.array([np.cos(theta), np.sin(theta)])


def _obstacle_row(ob):
    if isinstance(ob, Segment):
        return [SEGMENT, *ob.a, *ob.b, ob.radius, ob.mu, ob.restitution]
    return [HALF_PLANE, *ob.point, *ob.normal, 0.0, ob.mu, ob.restitution]


