"""Maxima over the torque ellipsoid: eigenvalue forms against sampling and direct solves."""

import numpy as np
import pytest

from frictionwrench import ContactSystem, exact_maxima, maxima, sampled_maxima, solve_contact
from helpers import random_q, random_task, reyes_task


def ring(system, n=720):
    """Torques on the boundary of the ellipsoid tau^T W tau = 1 (2 joints)."""
    L = np.linalg.cholesky(system.W)
    ang = 2 * np.pi * np.arange(n) / n
    return np.linalg.solve(L.T, np.stack([np.cos(ang), np.sin(ang)])).T


@pytest.mark.parametrize("scenario", [1, 3])
@pytest.mark.parametrize("n_links", [2, 3, 5])
def test_exact_maxima_are_attained_and_not_exceeded(scenario, n_links):
    rng = np.random.default_rng(10 * scenario + n_links)
    for _ in range(6):
        task = random_task(rng, n_links)
        s = ContactSystem.assemble(task, random_q(rng, task.snake), scenario)
        m = exact_maxima(s)
        for key, tau in (("psi", m.tau_psi_max), ("omega", m.tau_omega_max)):
            assert tau @ s.W @ tau == pytest.approx(1.0, rel=1e-12)
            sol = solve_contact(s, tau)
            value = sol.lambda_norm2 if key == "psi" else sol.a_obj_norm2
            assert value == pytest.approx(m.psi_max if key == "psi" else m.omega_max, rel=1e-10, abs=1e-15)
        # random torques in the ellipsoid never exceed the maxima
        x = rng.normal(size=(500, n_links - 1))
        x *= (rng.random((500, 1)) ** (1 / x.shape[1])) / np.linalg.norm(x, axis=1, keepdims=True)
        tau = np.linalg.solve(np.linalg.cholesky(s.W).T, x.T).T
        sol = solve_contact(s, tau)
        assert np.all(sol.lambda_norm2 <= m.psi_max * (1 + 1e-12))
        assert np.all(sol.a_obj_norm2 <= m.omega_max * (1 + 1e-12))
        # the sampling method finds the same maxima in these piecewise-linear scenarios
        sm = sampled_maxima([s])[0]
        assert sm.psi_max == pytest.approx(m.psi_max, rel=1e-8)
        assert sm.omega_max == pytest.approx(m.omega_max, rel=1e-8)


def test_scenario_2_maxima_limits():
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    m1 = exact_maxima(ContactSystem.assemble(task, q, 1))
    m0 = maxima(ContactSystem.assemble(task, q, 2, mu=0.0))
    assert m0.method == "eigen" and m0.psi_max == pytest.approx(m1.psi_max, rel=1e-14)
    m3 = exact_maxima(ContactSystem.assemble(task, q, 3))
    big = sampled_maxima([ContactSystem.assemble(task, q, 2, mu=1e3)])[0]
    assert big.psi_max == pytest.approx(m3.psi_max, rel=1e-9)
    assert big.omega_max == pytest.approx(m3.omega_max, rel=1e-9)


@pytest.mark.parametrize("joints", [(-135, -135), (90, -45), (15, 125), (-95, 5), (45, 45)])
def test_scenario_2_maxima_beat_a_dense_grid_and_are_attained(joints):
    task = reyes_task()
    q = task.snake.configuration(np.radians(joints))
    s = ContactSystem.assemble(task, q, 2)
    m = maxima(s)
    assert m.method == "sampled"
    # attained: solving at the reported torque gives the reported value, inside the ellipsoid
    for tau, value, key in ((m.tau_psi_max, m.psi_max, "lambda_norm2"), (m.tau_omega_max, m.omega_max, "a_obj_norm2")):
        assert tau @ s.W @ tau <= 1 + 1e-12
        assert getattr(solve_contact(s, tau), key) == pytest.approx(value, rel=1e-12)
    # not below a dense grid of 2880 angles x 40 rings (an independent lower bound)
    dense = np.concatenate([r * ring(s, 2880) for r in np.linspace(0.025, 1, 40)])
    sol = solve_contact(s, dense)
    assert m.psi_max >= sol.lambda_norm2.max() * (1 - 1e-9)
    assert m.omega_max >= sol.a_obj_norm2.max() * (1 - 1e-9)
    assert m.psi_max <= sol.lambda_norm2.max() * (1 + 1e-3)  # the grid is already close


def test_case_study_fig1_values():
    """Fig. 1(d)-(e): colour bars reach about 0.5-0.6 / 0.9 (||lambda||^2) and 0.007 / 0.008 (||a_obj||^2)."""
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    m = {s: maxima(ContactSystem.assemble(task, q, s)) for s in (1, 2, 3)}
    assert 0.5 < m[1].psi_max < 0.65 and 0.85 < m[3].psi_max < 1.05
    assert 0.006 < m[1].omega_max < 0.0075 and 0.0075 < m[3].omega_max < 0.009
    assert m[1].psi_max < m[2].psi_max <= m[3].psi_max * (1 + 1e-12)
