"""Issue 25: the acceptance test of the cone programs, a residual that holds at any scale, contact by
contact and row by row: unchanged by a symmetric scaling of ``D`` with the bounds and semi-axes and by
the units of each block; it accepts the exact solver's answers and rejects perturbed ones, for snakes
of masses and lengths from 1e-6 to 1e6; the compiled check computes the numpy reference."""

import numpy as np
import pytest
from helpers import ground_system, random_q

from frictionwrench import PushingTask, RigidObject, Snake
from frictionwrench.solvers.socp import cone_residuals, solve_socp
from frictionwrench.solvers.socp._layout import layout
from frictionwrench.solvers.socp.exact import check
from frictionwrench.solvers.socp.residual import residuals_of

SCALES = [1e-6, 1e-3, 1.0, 1e3, 1e6]


def snake_task(rng, n_links, mass, length):
    """A random snake of ``n_links`` whose masses are ``mass`` times and lengths ``length`` times 1."""
    lengths = length * rng.uniform(0.08, 0.3, n_links)
    masses = mass * rng.uniform(0.5, 2.0, n_links)
    snake = Snake(lengths, masses, masses * lengths ** 2 * rng.uniform(0.05, 0.15, n_links),
                  com=lengths * rng.uniform(0.3, 0.7, n_links))
    obj = RigidObject(mass * rng.uniform(2, 50), length * rng.uniform(0.05, 0.5), (0.0, length * 0.1))
    return PushingTask(snake, obj, 0, None, 1, mu=0.1)


def program(rng, n_links, model, mass=1.0, length=1.0, n_tau=30, scale=0.3):
    task = snake_task(rng, n_links, mass, length)
    q = random_q(rng, task.snake)
    q[:2] *= length
    D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, model)
    tau = rng.uniform(-scale, scale, (n_tau, C.shape[1])) * mass * length   # torques of the same effect
    return D, tau @ C.T + c_ext, lo, hi, blocks, s


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_the_compiled_check_is_the_reference(model):
    rng = np.random.default_rng(2530)
    D, c, lo, hi, blocks, s = program(rng, 5, model)
    res = solve_socp(D, c, lo, hi, blocks, s)
    L = layout(D, c, lo, hi, blocks, s)
    for lam in (res.lam, res.lam * (1 + 1e-3 * rng.standard_normal(res.lam.shape)), rng.standard_normal(res.lam.shape)):
        lam = L.onto_sets(lam)
        _, rel, rowq = check(L, lam)
        ref = residuals_of(L, lam)
        np.testing.assert_allclose(rowq, ref, rtol=1e-9, atol=1e-13)   # (residuals are dimensionless)
        np.testing.assert_allclose(rel, ref.max(axis=1), rtol=1e-9, atol=1e-13)
    one = cone_residuals(D, c[0], lo, hi, blocks, s, res.lam[0])
    np.testing.assert_allclose(one, res.row_residuals[0], rtol=1e-9, atol=1e-13)


def perturbations(rng, lam, blocks, s, res):
    """Answers off the solution by a relative 1e-6: every ball pushed out along its radius, pulled in,
    turned on its sphere, and the object force changed."""
    size = len(blocks[0])
    axes = s.reshape(len(blocks), size)
    out = []
    radial = lam.copy()
    for j, rows in enumerate(blocks):
        radial[:, rows] *= 1 - 1e-6
    out.append(radial)
    turned = lam.copy()
    for j, rows in enumerate(blocks):
        x = lam[:, rows] / axes[j]
        t = rng.standard_normal(x.shape)
        t -= (t * x).sum(axis=1, keepdims=True) * x / np.maximum((x * x).sum(axis=1, keepdims=True), 1e-300)
        t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
        y = x + 1e-6 * t
        y /= np.maximum(np.linalg.norm(y, axis=1, keepdims=True), 1.0)
        turned[:, rows] = y * axes[j]
    out.append(turned)
    obj = lam.copy()
    obj[:, 0] = lam[:, 0] * (1 + 1e-6) + 1e-6 * np.abs(lam).max(axis=1)
    out.append(obj)
    return out


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
@pytest.mark.parametrize("mass", SCALES)
@pytest.mark.parametrize("length", SCALES)
def test_exact_answers_pass_and_perturbed_ones_fail_at_any_scale(model, mass, length):
    rng = np.random.default_rng(2531)
    D, c, lo, hi, blocks, s = program(rng, 4, model, mass, length)
    res = solve_socp(D, c, lo, hi, blocks, s)
    assert res.found and np.all(res.residual <= 1e-10)
    L = layout(D, c, lo, hi, blocks, s)
    for k, lam in enumerate(perturbations(rng, res.lam, blocks, s, res)):
        _, rel, _ = check(L, L.onto_sets(lam))
        moved = np.abs(lam - res.lam).max(axis=1) > 0
        assert np.all(rel[moved] > 1e-8), (k, rel[moved].min())


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_the_residual_does_not_see_units_or_symmetric_scaling(model):
    """``D -> R D R``, ``c -> R c``, bounds and semi-axes ``/ R``, ``lam -> lam / R`` for a random
    positive diagonal ``R`` (per row: the units of each block's force and moment, 1e-6 to 1e6) and a
    global factor: the same row-wise residuals."""
    rng = np.random.default_rng(2532)
    D, c, lo, hi, blocks, s = program(rng, 5, model)
    res = solve_socp(D, c, lo, hi, blocks, s)
    lam = res.lam * (1 + 1e-4 * rng.standard_normal(res.lam.shape))
    L = layout(D, c, lo, hi, blocks, s)
    lam = L.onto_sets(lam)
    _, rel, rowq = check(L, lam)
    rows = np.concatenate([np.array(b) for b in blocks])
    for _ in range(4):
        R = 10.0 ** rng.uniform(-6, 6, D.shape[0])
        g = 10.0 ** rng.uniform(-6, 6)
        L2 = layout(g * R[:, None] * D * R[None, :], g * R * c, lo / R, hi / R, blocks, s / R[rows])
        _, rel2, rowq2 = check(L2, lam / R)
        np.testing.assert_allclose(rowq2, rowq, rtol=1e-9, atol=1e-14)
        res2 = solve_socp(g * R[:, None] * D * R[None, :], g * R * c, lo / R, hi / R, blocks, s / R[rows])
        assert res2.found and np.all(res2.residual <= 1e-10)
        np.testing.assert_allclose(res2.w / (g * R), res.w, rtol=0, atol=1e-9 * np.abs(c).max())


def test_an_answer_outside_its_ball_or_box_is_rejected():
    rng = np.random.default_rng(2533)
    D, c, lo, hi, blocks, s = program(rng, 3, "coulomb")
    res = solve_socp(D, c, lo, hi, blocks, s)
    lam = res.lam.copy()
    lam[:, list(blocks[0])] *= 1.001
    q = cone_residuals(D, c[0], lo, hi, blocks, s, lam[0])
    assert q[list(blocks[0])].max() >= 0.9e-3
    lam = res.lam.copy()
    lam[0, 0] = -1e-3
    assert np.isinf(cone_residuals(D, c[0], lo, hi, blocks, s, lam[0])[0])
