"""Bounded convex polytopes that may be lower-dimensional, in both representations.

``P = conv(V) = { x : A x <= b, E x = f }``: vertices ``V``; inequalities with unit
rows ``A`` lying in the affine hull's directions (one per facet of ``P`` inside its
affine hull); equalities ``E x = f`` with orthonormal rows describing the affine hull
(none when ``P`` is full-dimensional; an equality is never written as two
inequalities). The affine hull is found first (SVD of the centred points) and the
convex hull (scipy's qhull) is taken in its coordinates, so segments, polygons in
3-D and single points work. Vertex enumeration from inequalities uses pycddlib.
"""

import numpy as np

from ._set import RANK_TOL, ConvexSet
from ..errors import InputError, MissingDependency, SolverError, install_hint

#: relative tolerance (to the set's extent) for rank decisions and merging facets


def _unique_rows(A, b, scale):
    """Drop repeated inequalities (qhull splits a facet into simplices with equal planes):
    rows equal to 8 decimals, offsets relative to ``scale``."""
    _, keep = np.unique(np.round(np.column_stack([A, b / scale]), 8), axis=0, return_index=True)
    keep = np.sort(keep)
    return A[keep], b[keep]


class Polytope(ConvexSet):
    """The convex hull of ``points`` (k, d): a bounded polytope, possibly lower-dimensional.

    Attributes
    ----------
    vertices : ndarray (m, d)
        The extreme points.
    A, b : ndarray (r, d), (r,)
        Inequalities ``A x <= b`` with unit rows (the facets within the affine hull).
    E, f : ndarray (d - dimension, d), (d - dimension,)
        Equalities ``E x = f``, orthonormal rows: the affine hull.
    dimension : int
        Dimension of the affine hull (0 a point, 1 a segment, ...).
    volume : float
        d-dimensional volume; 0 when ``dimension < d`` (see :attr:`note`).
    relative_volume : float
        ``dimension``-dimensional volume in the affine hull (length, area, ...; 0 for a point).
    """

    _kind = "a polygon"
    _name = "polytope"

    def __init__(self, points):
        X = np.asarray(points, dtype=float)
        if X.ndim != 2 or X.shape[0] == 0 or not np.all(np.isfinite(X)):
            raise InputError(f"points must be a finite, non-empty (k, d) array, got shape {X.shape}")
        k, d = X.shape
        self.ambient_dim = d
        center = X.mean(axis=0)
        Y = X - center
        scale = float(np.max(np.abs(Y))) if Y.size else 0.0
        _, s, Vt = np.linalg.svd(Y, full_matrices=True)
        r = int(np.sum(s > RANK_TOL * max(s[0] if s.size else 0.0, 1e-300))) if scale > 0 else 0
        U, N = Vt[:r].T, Vt[r:]                    # hull directions (d, r), normals (d - r, d)
        Z = Y @ U
        self._scale = max(scale, float(np.max(np.abs(X))), 1e-300)   # size for tolerances
        if r == 0:
            idx, Az, bz, rel = np.array([0]), np.zeros((0, 0)), np.zeros(0), 0.0
            X = center[None]
        elif r == 1:
            idx = np.array([np.argmin(Z[:, 0]), np.argmax(Z[:, 0])])
            Az, bz = np.array([[1.0], [-1.0]]), np.array([Z[idx[1], 0], -Z[idx[0], 0]])
            rel = float(Z[idx[1], 0] - Z[idx[0], 0])
        else:
            from scipy.spatial import ConvexHull, QhullError   # (here, not at import: see frictionwrench/__init__.py)

            try:
                hull = ConvexHull(Z)
            except QhullError as exc:
                raise SolverError(f"the convex hull of {k} points in {r} dimensions failed (qhull: "
                                  f"{str(exc).strip().splitlines()[0]})") from None
            idx, Az, bz, rel = hull.vertices, hull.equations[:, :-1], -hull.equations[:, -1], float(hull.volume)
        self.vertices = X[idx]
        A = Az @ U.T
        self.A, self.b = _unique_rows(A, bz + A @ center, self._scale)
        self.E, self.f = N, N @ center
        self.dimension = r
        self.relative_volume = rel
        self.volume = rel if r == d else 0.0

    @classmethod
    def from_halfspaces(cls, A, b, E=None, f=None):
        """The polytope ``{ x : A x <= b, E x = f }`` (vertex enumeration by pycddlib).

        Raises :class:`InputError` when the set is empty or unbounded.
        """
        try:
            import cdd
        except ImportError as exc:
            raise MissingDependency(f"vertex enumeration needs pycddlib ({exc}); install it with: "
                                    f"{install_hint('wrench')}") from exc

        A = np.atleast_2d(np.asarray(A, dtype=float))
        b = np.asarray(b, dtype=float).reshape(-1)
        rows = [np.column_stack([b, -A])]
        n_eq = 0
        if E is not None:
            E = np.atleast_2d(np.asarray(E, dtype=float))
            rows.insert(0, np.column_stack([np.asarray(f, dtype=float).reshape(-1), -E]))
            n_eq = E.shape[0]
        H = np.vstack(rows)
        mat = cdd.matrix_from_array(H, lin_set=set(range(n_eq)), rep_type=cdd.RepType.INEQUALITY)
        try:
            gen = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
        except RuntimeError as exc:
            raise SolverError(f"vertex enumeration of {H.shape[0]} inequalities in {A.shape[1]} dimensions failed "
                              f"(pycddlib: {str(exc).strip()})") from None
        G = np.array(gen.array, dtype=float).reshape(-1, A.shape[1] + 1)
        if G.shape[0] == 0:
            raise InputError("the polytope is empty: the inequalities have no common point")
        if gen.lin_set or np.any(G[:, 0] == 0):
            raise InputError("the set is unbounded (it has rays or lines), so it is not a polytope")
        return cls(G[:, 1:] / G[:, :1])


    def support(self, direction):
        """Support function ``h(d) = max_{x in P} d . x`` for directions ``d`` (..., d)."""
        return np.max(self._points(direction) @ self.vertices.T, axis=-1)

    def contains(self, x, tol=1e-9):
        """Whether points ``x`` (..., d) lie in ``P``, up to ``tol`` relative to the set's size."""
        x = self._points(x)
        t = tol * self._scale
        ok = np.all(x @ self.A.T <= self.b + t, axis=-1)
        return ok & np.all(np.abs(x @ self.E.T - self.f) <= t, axis=-1)

    def project(self, coordinates):
        """The image under ``x -> x[coordinates]``."""
        return Polytope(self.vertices[:, list(coordinates)])

    def to_dict(self):
        """JSON-ready: set, vertices, halfspaces ``{"A", "b"}`` (``A x <= b``), equalities
        ``{"A", "b"}`` (``A x = b``), volume, relative_volume, dimension, note."""
        return {"set": "polytope", "vertices": self.vertices.tolist(),
                "halfspaces": {"A": self.A.tolist(), "b": self.b.tolist()},
                "equalities": {"A": self.E.tolist(), "b": self.f.tolist()},
                "volume": self.volume, "relative_volume": self.relative_volume,
                "dimension": self.dimension, "note": self.note}


class PolytopeUnion:
    """A union of polytopes (one per contact pattern) and its convex hull.

    Attributes
    ----------
    pieces : list of Polytope
    labels : list of str
        What each piece is (the contact pattern).
    hull : Polytope
        ``conv`` of the union.
    """

    def __init__(self, pieces, labels):
        if not pieces:
            raise InputError("a union needs at least one polytope")
        self.pieces = list(pieces)
        self.labels = list(labels)
        self.hull = Polytope(np.vstack([p.vertices for p in self.pieces]))

    def contains(self, x, tol=1e-9):
        """Whether points ``x`` (..., d) lie in some piece."""
        return np.any([p.contains(x, tol) for p in self.pieces], axis=0)

    def support(self, direction):
        """Support function of the union (= that of its hull)."""
        return self.hull.support(direction)

    def to_dict(self):
        """The hull's keys (``Polytope.to_dict``) and ``pieces``: label and vertices of each."""
        out = self.hull.to_dict()
        out["pieces"] = [{"pattern": lab, "vertices": p.vertices.tolist(), "dimension": p.dimension}
                         for lab, p in zip(self.labels, self.pieces)]
        return out
