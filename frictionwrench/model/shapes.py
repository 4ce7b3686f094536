"""Shapes for the time-stepping simulation: the object's outline, the links' radius, the obstacles.

docs/simulation.md, section 1. The instantaneous analysis (docs/model.md) needs none of this: its
contact is given. A simulation finds its contacts from gaps, so the links are segments thickened to
capsules of ``link_radius`` (m, default 0), the object is a :class:`Disk` or a :class:`Box` placed
so that it touches the contact link at the problem's contact point along the problem's normal
(its COM stays at the problem's ``com_offset``: the shape's centre and the COM may differ), and the
obstacles are fixed :class:`HalfPlane` and :class:`Segment` (capsules of a radius) with Coulomb
friction ``mu``. The object may rest on the ground with Coulomb friction ``mu_ground`` at its COM
(normal force ``m_obj g``; 0 by default, the paper's free object). Units m; frames {N}.
"""

from dataclasses import dataclass, field

import numpy as np

from .._checks import as_scalar, as_vector
from ..errors import InputError


@dataclass(frozen=True)
class Disk:
    """A disk of ``radius`` (m); None: the distance from the contact point to the object's COM
    less the link radius (the paper's object: its COM on the normal, the disk centred on it)."""

    radius: float = None

    def __post_init__(self):
        if self.radius is not None:
            object.__setattr__(self, "radius", as_scalar("disk radius", self.radius, positive=True))


@dataclass(frozen=True)
class Box:
    """A rectangle of ``sides = (along the contact link, along the contact normal)`` (m), one of
    its faces against the contact link, centred on the contact point."""

    sides: tuple

    def __post_init__(self):
        object.__setattr__(self, "sides", tuple(as_vector("box sides", self.sides, 2, positive=True)))


@dataclass(frozen=True, kw_only=True)
class Obstacle:
    """What every obstacle has: Coulomb friction ``mu`` (>= 0) and Newton's ``restitution`` (0..1)."""

    mu: float = 0.0
    restitution: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mu", as_scalar("obstacle mu", self.mu, nonnegative=True))
        e = as_scalar("obstacle restitution", self.restitution, nonnegative=True)
        if e > 1:
            raise InputError(f"obstacle restitution must lie in 0..1, got {e}")
        object.__setattr__(self, "restitution", e)


@dataclass(frozen=True)
class HalfPlane(Obstacle):
    """The obstacle ``{x : normal . (x - point) <= 0}``; ``normal`` points out of it (into free space)."""

    point: tuple
    normal: tuple

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "point", tuple(as_vector("half-plane point", self.point, 2)))
        n = as_vector("half-plane normal", self.normal, 2)
        if not np.hypot(*n) > 0:
            raise InputError(f"half-plane normal must be a non-zero vector, got {n.tolist()}")
        object.__setattr__(self, "normal", tuple(n / np.hypot(*n)))


@dataclass(frozen=True)
class Segment(Obstacle):
    """A fixed segment from ``a`` to ``b`` (m) thickened by ``radius`` (a post where a == b, radius > 0)."""

    a: tuple
    b: tuple
    radius: float = 0.0

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "a", tuple(as_vector("segment a", self.a, 2)))
        object.__setattr__(self, "b", tuple(as_vector("segment b", self.b, 2)))
        object.__setattr__(self, "radius", as_scalar("segment radius", self.radius, nonnegative=True))
        if self.a == self.b and self.radius <= 0:
            raise InputError(f"a segment with a == b = {list(self.a)} is a post and needs radius > 0")


@dataclass(frozen=True)
class Geometry:
    """Everything a simulation adds to a :class:`~frictionwrench.PushingTask` (module docstring).

    ``post_radius`` (m) is the radius of the post that stands for each ``touches = "obstacle"``
    contact of the task (the instantaneous analysis's fixed body): a disk touching the link at that
    contact point along its normal.
    """

    shape: object = field(default_factory=Disk)
    link_radius: float = 0.0
    obstacles: tuple = ()
    mu_ground: float = 0.0
    post_radius: float = 0.01

    def __post_init__(self):
        if not isinstance(self.shape, (Disk, Box)):
            raise InputError(f"shape must be a Disk or a Box, got {self.shape!r}")
        object.__setattr__(self, "link_radius", as_scalar("link_radius", self.link_radius, nonnegative=True))
        obstacles = tuple(self.obstacles)
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, (HalfPlane, Segment)):
                raise InputError(f"obstacles[{i}] must be a HalfPlane or a Segment, got {ob!r}")
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "mu_ground", as_scalar("mu_ground", self.mu_ground, nonnegative=True))
        object.__setattr__(self, "post_radius", as_scalar("post_radius", self.post_radius, positive=True))
