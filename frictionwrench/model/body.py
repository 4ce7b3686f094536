"""The pushed object: a rigid planar body (docs/model.md section 2, eq. 6)."""

from dataclasses import dataclass

import numpy as np

from .._checks import as_scalar, as_vector


@dataclass(frozen=True)
class RigidObject:
    """A rigid planar body with ``n_op = 3`` (``[x, y, angle]``).

    Parameters
    ----------
    mass : float
        kg; the paper uses ``kappa * m_1`` with ``kappa = 100``.
    inertia : float
        Rotational inertia about the object's COM (kg m^2).
    com_offset : (float, float)
        The object's COM relative to the contact point, in the contact frame
        ``(along the link, along the contact normal n)`` (m). The default ``(0, 0.1)``
        lies on the normal, so the object's rotation decouples (the paper's case).
    """

    mass: float
    inertia: float
    com_offset: tuple = (0.0, 0.1)

    def __post_init__(self):
        object.__setattr__(self, "mass", as_scalar("object mass", self.mass, positive=True))
        object.__setattr__(self, "inertia", as_scalar("object inertia", self.inertia, positive=True))
        object.__setattr__(self, "com_offset", tuple(as_vector("object com_offset", self.com_offset, 2)))

    @property
    def inertia_matrix(self):
        """``I_obj = diag(m_obj, m_obj, I_obj,rot)`` (eq. 6)."""
        return np.diag([self.mass, self.mass, self.inertia])
