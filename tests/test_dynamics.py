"""The velocity terms of the floating-base chain (frictionwrench/model/dynamics.py) against Pinocchio."""

import numpy as np
import pytest

from frictionwrench.model.dynamics import kinetic_energy, velocity_terms
from frictionwrench.simulation._step import kinematics, mass_and_bias
from helpers import pinocchio_model, random_q, random_snake

pin = pytest.importorskip("pinocchio")


@pytest.mark.parametrize("n_links", [2, 3, 5, 9])
def test_velocity_terms_equal_pinocchio_nonlinear_effects(n_links):
    rng = np.random.default_rng(40 + n_links)
    snake = random_snake(rng, n_links)
    model, _, _ = pinocchio_model(snake)
    data = model.createData()
    for _ in range(5):
        q, v = random_q(rng, snake), rng.normal(size=snake.n_dof)
        h = velocity_terms(snake, q, v)
        ref = pin.nonLinearEffects(model, data, q, v)     # gravity is zero in the plane's model
        assert np.abs(h - ref).max() <= 1e-13 * (1 + np.abs(ref).max())
        # and Pinocchio's RNEA at zero acceleration is the same vector
        assert np.allclose(pin.rnea(model, data, q, v, np.zeros(snake.n_dof)), ref, rtol=0, atol=1e-13)


def test_velocity_terms_batch_and_quadratic_in_v():
    rng = np.random.default_rng(7)
    snake = random_snake(rng, 4)
    Q = np.array([random_q(rng, snake) for _ in range(6)])
    V = rng.normal(size=Q.shape)
    H = velocity_terms(snake, Q, V)
    for k in range(len(Q)):
        assert np.allclose(H[k], velocity_terms(snake, Q[k], V[k]), rtol=0, atol=1e-15)
    assert np.allclose(velocity_terms(snake, Q, 3.0 * V), 9.0 * H, rtol=1e-13, atol=1e-15)
    # the translation of the base does not enter: h is the same anywhere in the plane
    moved = Q.copy()
    moved[:, :2] += rng.normal(size=(6, 2))
    assert np.allclose(velocity_terms(snake, moved, V), H, rtol=0, atol=1e-13)


def test_power_of_the_velocity_terms_is_half_the_rate_of_the_mass_matrix():
    """``v . h = 0.5 v^T dM/dt v`` (the skew-symmetry of dM/dt - 2 C), with dM/dt by central differences."""
    rng = np.random.default_rng(3)
    snake = random_snake(rng, 5)
    q, v = random_q(rng, snake), rng.normal(size=snake.n_dof)
    eps = 1e-6
    dM = (snake.mass_matrix(q + eps * v) - snake.mass_matrix(q - eps * v)) / (2 * eps)
    assert np.isclose(v @ velocity_terms(snake, q, v), 0.5 * v @ dM @ v, rtol=1e-7, atol=1e-12)
    assert np.isclose(kinetic_energy(snake, q, v), 0.5 * v @ snake.mass_matrix(q) @ v, rtol=1e-15)


def test_compiled_mass_and_bias_equal_the_model():
    rng = np.random.default_rng(11)
    snake = random_snake(rng, 6)
    links = np.stack([snake.lengths, snake.masses, snake.inertias, snake.com], axis=1)
    for _ in range(4):
        q, v = random_q(rng, snake), rng.normal(size=snake.n_dof)
        u, P = kinematics(q, links, snake.base_point)
        M, h = mass_and_bias(q, v, links, u, P)
        assert np.abs(M - snake.mass_matrix(q)).max() <= 1e-14 * np.abs(M).max()
        assert np.abs(h - velocity_terms(snake, q, v)).max() <= 1e-13 * (1 + np.abs(h).max())
        assert np.allclose(P, snake.joint_positions(q), rtol=0, atol=1e-15)
