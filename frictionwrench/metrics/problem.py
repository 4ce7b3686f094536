"""The batched arrays a maxima method works on (:class:`MaximaProblem`), in torque and ball coordinates."""

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

#: no cone rows (frictionless contacts): ``(normal, tangential, mu)`` of :attr:`ContactSystem.cones`
NO_CONES = (np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0))


@dataclass(frozen=True, eq=False)
class MaximaProblem:
    """The systems of a batch as a maxima method sees them (docs/model.md sections 3-4).

    ``D`` (K, n, n), ``C`` (K, n, n_a), ``c_ext``, ``lo``, ``hi`` (K, n), ``G`` (K, 3, n), ``I_obj`` (3, 3),
    ``W`` (K, n_a, n_a), ``f_obj`` (3,) the external wrench (N, N, N m), ``cones`` the (normal rows,
    tangential rows, mu) of the contacts with friction, ``blocks`` and ``semi_axes`` (K, m) the ground
    contacts' ellipsoid blocks (docs/model.md section 10; none: ``()``, (K, 0)). ``w = D lambda + C tau +
    c_ext``; the ball
    coordinates ``x = L^T tau`` (``W = L L^T``) map the unit ball onto the torque ellipsoid (eq. 34):
    ``tau = T x``, ``T = L^-T``.
    """

    D: np.ndarray
    C: np.ndarray
    c_ext: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    G: np.ndarray
    I_obj: np.ndarray
    W: np.ndarray
    f_obj: np.ndarray
    cones: tuple = field(default=NO_CONES)
    blocks: tuple = ()
    semi_axes: np.ndarray = None

    @classmethod
    def of(cls, system):
        """The problem of a :class:`~frictionwrench.ContactSystem` (one configuration or a batch)."""
        batch = system.as_batch()
        return cls(batch.D, batch.C, batch.c_ext, batch.lo, batch.hi, batch.G, system.I_obj, batch.W,
                   np.asarray(system.task.external_wrench, dtype=float), system.cones, system.blocks,
                   batch.semi_axes)

    def __post_init__(self):
        if self.semi_axes is None:
            object.__setattr__(self, "semi_axes", np.zeros((self.K, 0)))

    #: the fields with a leading axis K
    PER_SYSTEM = ("D", "C", "c_ext", "lo", "hi", "G", "W", "semi_axes")

    @property
    def has_ground(self):
        """True where the ground contacts have limit sets (each solve a cone program)."""
        return bool(self.blocks)

    def take(self, keep):
        """The systems ``keep`` (a boolean or index array over K) of the batch (with the ball
        coordinates' arrays already computed, their rows)."""
        out = replace(self, **{name: getattr(self, name)[keep] for name in self.PER_SYSTEM})
        for name in ("T", "CT"):
            if name in self.__dict__:
                out.__dict__[name] = self.__dict__[name][keep]
        return out

    @property
    def K(self):
        return self.C.shape[0]

    @property
    def n_joints(self):
        return self.C.shape[2]

    @cached_property
    def T(self):
        """``T = L^-T`` (K, n_a, n_a): ``tau = T x``."""
        return np.swapaxes(np.linalg.inv(np.linalg.cholesky(self.W)), 1, 2)

    @cached_property
    def CT(self):
        """``C T`` (K, n, n_a): ``w = D lambda + CT x + c_ext``."""
        return self.C @ self.T

    @cached_property
    def Ioi(self):
        """``I_obj^-1`` (3, 3)."""
        return np.linalg.inv(self.I_obj)

    def row_kinds(self):
        """Per row over the whole batch: free (-inf, inf), unilateral (0, inf), zero (0, 0), each (n,) bool."""
        lo, hi = self.lo, self.hi
        free = np.all(np.isneginf(lo) & np.isposinf(hi), axis=0)
        unilateral = np.all((lo == 0) & np.isposinf(hi), axis=0)
        zero = np.all((lo == 0) & (hi == 0), axis=0)
        return free, unilateral, zero

    def finite_bounds(self):
        """``(at_lo, at_hi)``: where the bounds are finite and nonzero (the wheels' boxes of eq. 11)."""
        return _finite(self.lo), _finite(self.hi)

    def opened(self):
        """The problem with every finite nonzero bound removed (the wheels' boxes: scenario 3)."""
        at_lo, at_hi = self.finite_bounds()
        return replace(self, lo=np.where(at_lo, -np.inf, self.lo), hi=np.where(at_hi, np.inf, self.hi))

    def metric(self, which, lam, k=None):
        """``Psi = lambda^T D lambda`` (``which`` 0) or ``Omega = a^T I_obj a = y^T I_obj^-1 y``,
        ``y = G lambda + f_obj`` (1), of ``lambda`` (N, S, n) of the systems ``k`` (N,) (default all): (N, S)."""
        D, G = (self.D, self.G) if k is None else (self.D[k], self.G[k])
        if which == 0:
            return np.einsum("nqi,nij,nqj->nq", lam, D, lam)
        y = np.einsum("nri,nqi->nqr", G, lam) + self.f_obj
        return np.einsum("nqr,rs,nqs->nq", y, self.Ioi, y)


def _finite(b):
    return np.isfinite(b) & (b != 0)
