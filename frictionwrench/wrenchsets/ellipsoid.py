"""Ellipsoids that may be lower-dimensional: images of the torque ellipsoid (eq. 34).

``E = { c + L u : ||u|| <= 1 }`` in R^d with shape matrix ``Q = L L^T`` (symmetric
positive semidefinite, possibly singular). When ``Q`` has full rank this is
``(x - c)^T Q^-1 (x - c) <= 1``; otherwise ``E`` lies in the affine subspace
``c + range(Q)`` and its d-dimensional volume is 0.
"""

import math

import numpy as np

from .._checks import as_vector
from ._set import RANK_TOL, ConvexSet
from ..errors import InputError

#: relative size below which a semi-axis counts as zero (the set is degenerate along it)


def unit_ball_volume(d):
    """Volume of the unit ball of R^d: ``pi^(d/2) / Gamma(d/2 + 1)``."""
    return math.exp(0.5 * d * math.log(math.pi) - math.lgamma(0.5 * d + 1))


class Ellipsoid(ConvexSet):
    """``{ c + L u : ||u|| <= 1 }``, possibly degenerate.

    Parameters
    ----------
    center : array_like, (d,)
    generator : array_like, (d, k)
        ``L``; the shape matrix is ``Q = L L^T``.

    Attributes
    ----------
    center : ndarray (d,)
    shape : ndarray (d, d)
        ``Q = L L^T``.
    semi_axes : ndarray (d,)
        Lengths, largest first (zeros along degenerate directions).
    axes : ndarray (d, d)
        Unit directions of the semi-axes, as columns in the same order.
    dimension : int
        Number of semi-axes above ``RANK_TOL`` times the largest.
    volume : float
        d-dimensional volume; 0 when ``dimension < d`` (see :attr:`note`).
    """

    _kind = "an ellipse"
    _name = "ellipsoid"

    def __init__(self, center, generator):
        self.center = as_vector("center", center)
        d = self.center.size
        L = np.asarray(generator, dtype=float)
        if L.ndim != 2 or L.shape[0] != d or not np.all(np.isfinite(L)):
            raise InputError(f"generator must be a finite ({d}, k) matrix, got shape {L.shape}")
        self.generator = L
        U, s, _ = np.linalg.svd(L, full_matrices=True)
        self.semi_axes = np.concatenate([s, np.zeros(d - s.size)])[:d]
        self.semi_axes[self.semi_axes <= RANK_TOL * (s[0] if s.size else 0.0)] = 0.0
        self.axes = U
        self.shape = L @ L.T
        top = self.semi_axes[0] if d else 0.0
        self.dimension = int(np.sum(self.semi_axes > RANK_TOL * top)) if top > 0 else 0
        self.ambient_dim = d
        self.volume = unit_ball_volume(d) * float(np.prod(self.semi_axes)) if self.dimension == d else 0.0


    def contains(self, x, tol=1e-9):
        """Whether points ``x`` (..., d) lie in the set, up to ``tol`` (relative to its size)."""
        y = (self._points(x) - self.center) @ self.axes
        k = self.dimension
        scale = self.semi_axes[0] if k else 1.0
        inside = np.sum((y[..., :k] / self.semi_axes[:k]) ** 2, axis=-1) <= 1 + tol
        flat = np.all(np.abs(y[..., k:]) <= tol * scale, axis=-1)
        return inside & flat

    def support(self, direction):
        """Support function ``h(d) = max_{x in E} d . x = d . c + ||L^T d||`` for ``d`` (..., d)."""
        d = self._points(direction)
        return d @ self.center + np.linalg.norm(d @ self.generator, axis=-1)

    def max_norm2(self, metric):
        """``max_{x in E} x^T M x`` for a symmetric PSD ``metric`` M (centred ellipsoids).

        Equals the largest eigenvalue of ``L^T M L``, attained at ``x = L u`` with ``u``
        its eigenvector.
        """
        M = np.asarray(metric, dtype=float)
        if M.shape != (self.ambient_dim,) * 2:
            raise InputError(f"metric must have shape {(self.ambient_dim,) * 2}, got {M.shape}")
        if np.any(self.center != 0):
            raise InputError("max_norm2 is defined here for centred ellipsoids (center 0)")
        H = self.generator.T @ M @ self.generator
        return max(float(np.linalg.eigvalsh(0.5 * (H + H.T))[-1]), 0.0) if H.size else 0.0

    def project(self, coordinates):
        """The image under ``x -> x[coordinates]`` (an Ellipsoid in fewer coordinates)."""
        idx = list(coordinates)
        return Ellipsoid(self.center[idx], self.generator[idx])

    def boundary(self, n=200):
        """``n`` points ``c + L u`` with ``u`` on the unit circle (2-D images, for plotting)."""
        if self.ambient_dim != 2:
            raise InputError(f"boundary points are drawn for planar ellipsoids, this one is in R^{self.ambient_dim}")
        L2 = self.axes * self.semi_axes  # same set as the generator, (2, 2)
        t = np.linspace(0, 2 * np.pi, n)
        return self.center + np.stack([np.cos(t), np.sin(t)], axis=1) @ L2.T

    def to_dict(self):
        """JSON-ready: set, center, shape, semi_axes, axes, dimension, volume, note."""
        return {"set": "ellipsoid", "center": self.center.tolist(), "shape": self.shape.tolist(),
                "semi_axes": self.semi_axes.tolist(), "axes": self.axes.T.tolist(),
                "dimension": self.dimension, "volume": self.volume, "note": self.note}
