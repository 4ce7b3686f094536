"""What every reachable set shares: its ambient dimension, point checks, a note on degeneracy."""

import numpy as np

from ..errors import InputError

#: relative size below which a semi-axis or singular value counts as zero
RANK_TOL = 1e-9


class ConvexSet:
    """Base of :class:`Ellipsoid` and :class:`Polytope`: ``dimension`` <= ``ambient_dim``."""

    _kind = "set"     #: the word for a 2-dimensional set in a plane ("ellipse", "polygon")
    _name = "set"     #: the word for higher-dimensional sets ("ellipsoid", "polytope")

    @property
    def note(self):
        """A sentence on degeneracy ("" when full-dimensional)."""
        if self.dimension == self.ambient_dim:
            return ""
        what = {0: "a single point", 1: "a segment on a line", 2: f"{self._kind} in a plane"}.get(
            self.dimension, f"a {self.dimension}-dimensional {self._name}")
        return (f"the set is {self.dimension}-dimensional in R^{self.ambient_dim} ({what}): "
                f"its {self.ambient_dim}-dimensional volume is 0")

    def _points(self, x):
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != (self.ambient_dim,):
            raise InputError(f"points must have shape (..., {self.ambient_dim}), got {x.shape}")
        return x
