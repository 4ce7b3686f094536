"""A contact of the snake with the object or with a fixed obstacle (docs/model.md section 9).

A contact lies on link ``link`` (0-based) at ``position`` (m from the link's tail end; None:
the link's middle). Its unit normal ``n = side * perp(u)``, ``u`` the link's direction from
tail to head, points from the snake into the touched body; its tangent is ``t = u``. With
``mu = 0`` it is the paper's frictionless unilateral contact (one row); with ``mu > 0`` it has
a normal row and a tangential row under Coulomb's law ``|lambda_t| <= mu lambda_n``.
``touches = "obstacle"``: the body is fixed (immovable): zero grasp column.
"""

from dataclasses import dataclass

import numpy as np

from .._checks import as_scalar
from ..errors import InputError

TOUCHES = ("object", "obstacle")


@dataclass(frozen=True)
class Contact:
    """One contact (see the module docstring). ``link`` and ``position`` are checked against
    the snake by :class:`~frictionwrench.PushingTask`."""

    link: int
    position: float = None
    side: int = 1
    touches: str = "object"
    mu: float = 0.0

    def __post_init__(self):
        if isinstance(self.link, bool) or not isinstance(self.link, (int, np.integer)):
            raise InputError(f"Contact link must be an integer (0-based link index), got {self.link!r}")
        object.__setattr__(self, "link", int(self.link))
        if self.position is not None:
            object.__setattr__(self, "position", as_scalar("Contact position", self.position, nonnegative=True))
        if isinstance(self.side, bool) or self.side not in (1, -1):
            raise InputError(f"Contact side must be 1 (the body on the link's left) or -1 (right), got {self.side!r}")
        object.__setattr__(self, "side", int(self.side))
        if self.touches not in TOUCHES:
            raise InputError(f"Contact touches must be one of {TOUCHES}, got {self.touches!r}")
        object.__setattr__(self, "mu", as_scalar("Contact mu", self.mu, nonnegative=True))

    @property
    def n_rows(self):
        """1 (frictionless: the normal row) or 2 (``mu > 0``: normal, then tangential)."""
        return 2 if self.mu > 0 else 1
