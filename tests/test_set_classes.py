"""Ellipsoid and Polytope: closed forms, both representations, degenerate sets, errors."""

import numpy as np
import pytest
from scipy.stats import special_ortho_group

from frictionwrench import InputError
from frictionwrench.wrenchsets import Ellipsoid, Polytope


def test_ellipsoid_closed_forms():
    rng = np.random.default_rng(0)
    R = special_ortho_group.rvs(3, random_state=1)
    a = np.array([3.0, 2.0, 0.5])
    c = rng.normal(size=3)
    E = Ellipsoid(c, R * a)                     # semi-axes a along the columns of R
    np.testing.assert_allclose(E.semi_axes, a, rtol=1e-14)
    np.testing.assert_allclose(np.abs(np.sum(E.axes * R, axis=0)), 1.0, rtol=1e-14)
    assert E.dimension == 3 and E.note == ""
    assert E.volume == pytest.approx(4 / 3 * np.pi * a.prod(), rel=1e-14)
    d = rng.normal(size=(20, 3))
    # h(d) = d.c + sqrt(d^T Q d), and the point c + Q d / sqrt(d^T Q d) is on the boundary
    np.testing.assert_allclose(E.support(d), d @ c + np.sqrt(np.einsum("ki,ij,kj->k", d, E.shape, d)), rtol=1e-13)
    x = c + (d @ E.shape) / np.sqrt(np.einsum("ki,ij,kj->k", d, E.shape, d))[:, None]
    assert E.contains(x).all() and not E.contains(c + 1.001 * (x - c)).any()


def test_degenerate_ellipsoid_is_flat_not_an_error():
    L = np.array([[1.0], [2.0], [0.0]])          # a segment from -(1, 2, 0) to (1, 2, 0)
    E = Ellipsoid(np.zeros(3), L)
    assert E.dimension == 1 and E.volume == 0.0 and "1-dimensional in R^3" in E.note
    np.testing.assert_allclose(E.semi_axes, [np.sqrt(5), 0, 0], atol=1e-15)
    assert E.contains([0.5, 1.0, 0.0]) and not E.contains([0.5, 1.0, 1e-3]) and not E.contains([1.1, 2.2, 0])
    assert E.max_norm2(np.eye(3)) == pytest.approx(5.0, rel=1e-14)
    assert Ellipsoid(np.zeros(2), np.zeros((2, 2))).dimension == 0


def test_cube_and_its_facets():
    V = np.array(np.meshgrid([0, 1], [0, 2], [0, 3], indexing="ij")).reshape(3, -1).T.astype(float)
    P = Polytope(np.vstack([V, V.mean(axis=0)]))             # an interior point is dropped
    assert len(P.vertices) == 8 and P.dimension == 3 and P.volume == pytest.approx(6.0, rel=1e-14)
    assert P.A.shape == (6, 3) and P.E.shape == (0, 3)          # one row per facet, not per triangle
    np.testing.assert_allclose(np.linalg.norm(P.A, axis=1), 1.0, rtol=1e-15)
    np.testing.assert_allclose(np.sort(P.support(np.vstack([np.eye(3), -np.eye(3)]))), [0, 0, 0, 1, 2, 3],
                               atol=1e-15)
    assert P.contains([0.5, 1, 1]) and not P.contains([0.5, 1, 3.01])


def test_lower_dimensional_polytopes():
    rng = np.random.default_rng(2)
    R = special_ortho_group.rvs(3, random_state=3)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    X = np.column_stack([square, np.zeros(5)]) @ R.T + [1, 2, 3]    # a unit square on a tilted plane
    P = Polytope(X)
    assert P.dimension == 2 and P.volume == 0.0 and P.relative_volume == pytest.approx(1.0, rel=1e-12)
    assert "2-dimensional in R^3" in P.note
    assert len(P.vertices) == 4 and P.A.shape == (4, 3) and P.E.shape == (1, 3)
    np.testing.assert_allclose(np.abs(P.E[0] @ R[:, 2]), 1.0, rtol=1e-12)      # the plane's normal
    inside = np.column_stack([rng.uniform(0, 1, (50, 2)), np.zeros(50)]) @ R.T + [1, 2, 3]
    assert P.contains(inside).all()
    assert not P.contains(inside + 1e-4 * R[:, 2]).any()
    seg = Polytope(np.outer(rng.uniform(-1, 2, 10), [1.0, 2.0, 2.0]))
    assert seg.dimension == 1 and len(seg.vertices) == 2 and seg.A.shape == (2, 3) and seg.E.shape == (2, 3)
    assert seg.relative_volume == pytest.approx(3 * (seg.vertices[:, 0].max() - seg.vertices[:, 0].min()))
    point = Polytope(np.zeros((3, 3)))
    assert point.dimension == 0 and point.vertices.tolist() == [[0, 0, 0]] and point.A.shape == (0, 3)
    assert point.contains([0, 0, 0]) and not point.contains([0, 0, 1e-6])


def test_from_halfspaces_with_an_equality():
    # the triangle x + y + z = 1, x, y, z >= 0: an equality stays one row
    P = Polytope.from_halfspaces(-np.eye(3), np.zeros(3), E=[[1, 1, 1]], f=[1])
    assert P.dimension == 2 and P.relative_volume == pytest.approx(np.sqrt(3) / 2, rel=1e-12)
    np.testing.assert_allclose(sorted(map(tuple, P.vertices)), [(0, 0, 1), (0, 1, 0), (1, 0, 0)], atol=1e-15)
    with pytest.raises(InputError, match="unbounded"):
        Polytope.from_halfspaces(-np.eye(2), np.zeros(2))
    with pytest.raises(InputError, match="empty"):
        Polytope.from_halfspaces([[1.0], [-1.0]], [0.0, -1.0])


def test_bad_points_are_rejected():
    with pytest.raises(InputError, match="points"):
        Polytope(np.zeros((0, 2)))
    with pytest.raises(InputError, match="shape"):
        Polytope(np.eye(2)).contains([1, 2, 3])
    with pytest.raises(InputError, match="generator"):
        Ellipsoid([0, 0], np.eye(3))
