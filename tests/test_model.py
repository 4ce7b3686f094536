"""Kinematics and mass matrix against finite differences and Pinocchio."""

import numpy as np
import pytest

from frictionwrench import InputError, Snake
from helpers import pinocchio_model, random_q, random_snake

pin = pytest.importorskip("pinocchio")


@pytest.mark.parametrize("n_links", [2, 3, 5, 9])
def test_mass_matrix_matches_pinocchio(n_links):
    rng = np.random.default_rng(n_links)
    for _ in range(5):
        snake = random_snake(rng, n_links)
        q = random_q(rng, snake)
        model, _, _ = pinocchio_model(snake)
        M_pin = pin.crba(model, model.createData(), q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(snake.mass_matrix(q), M_pin, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("n_links", [2, 3, 5, 9])
def test_link_jacobians_match_pinocchio_and_positions(n_links):
    rng = np.random.default_rng(10 + n_links)
    snake = random_snake(rng, n_links)
    q = random_q(rng, snake)
    model, joints, _ = pinocchio_model(snake)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    J = snake.link_jacobians(q)
    com = snake.com_positions(q)
    for i, jid in enumerate(joints):
        fid = model.addFrame(pin.Frame(f"com{i}", jid, pin.SE3(np.eye(3), np.array(
            [snake.com[i] - (snake.base_point if i == 0 else 0.0), 0, 0])), pin.FrameType.OP_FRAME))
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for i in range(n_links):
        fid = model.getFrameId(f"com{i}")
        Jf = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J[i, :2], Jf[:2], atol=1e-13)
        np.testing.assert_allclose(J[i, 2], Jf[5], atol=1e-13)
        np.testing.assert_allclose(com[i], data.oMf[fid].translation[:2], atol=1e-13)


def test_point_jacobian_is_derivative_of_position():
    rng = np.random.default_rng(3)
    snake = random_snake(rng, 5)
    q = random_q(rng, snake)
    h = 1e-6
    for link in range(5):
        s = rng.uniform(0, snake.lengths[link])
        num = np.column_stack([(snake.point_position(q + h * e, link, s) - snake.point_position(q - h * e, link, s))
                               / (2 * h) for e in np.eye(snake.n_dof)])
        np.testing.assert_allclose(snake.point_jacobian(q, link, s), num, atol=1e-8)


def test_mass_matrix_closed_form_two_links():
    # two thin rods of length l, mass m, COM at the middle, base at link 1's COM, straight chain
    m, l, I = 1.3, 0.4, 0.02
    snake = Snake([l, l], m, I, base_point=l / 2)
    M = snake.mass_matrix(snake.configuration([0.0]))
    # total mass 2m; rotation about link 1's COM: I + (I + m l^2); coupling y-theta: m l
    assert M[0, 0] == pytest.approx(2 * m) and M[1, 1] == pytest.approx(2 * m)
    assert M[1, 2] == pytest.approx(m * l)
    assert M[2, 2] == pytest.approx(2 * I + m * l ** 2)
    assert M[2, 3] == pytest.approx(I + m * l * (l / 2))  # link 2: lever l about the base, l/2 about joint 1
    assert M[3, 3] == pytest.approx(I + m * (l / 2) ** 2)


def test_com_polar_of_straight_snake():
    snake = Snake.uniform(3, 0.15, 1.0, 0.002)
    r, angle = snake.com_polar(snake.configuration([0.0, 0.0]), 0, 0.075)
    assert r == pytest.approx(0.15) and angle == pytest.approx(0.0)


@pytest.mark.parametrize("kwargs, word", [
    (dict(lengths=[0.1], masses=1, inertias=1), "at least 2"),
    (dict(lengths=[0.1, -0.1], masses=1, inertias=1), "lengths"),
    (dict(lengths=[0.1, 0.1], masses=[1, 0], inertias=1), "masses"),
    (dict(lengths=[0.1, 0.1], masses=1, inertias=[1, np.nan]), "inertias"),
    (dict(lengths=[0.1, 0.1], masses=[1, 1, 1], inertias=1), "masses"),
    (dict(lengths=[0.1, 0.1], masses=1, inertias=1, com=[0.2, 0.05]), "com"),
])
def test_bad_snake_parameters_name_the_argument(kwargs, word):
    with pytest.raises(InputError, match=word):
        Snake(**kwargs)
