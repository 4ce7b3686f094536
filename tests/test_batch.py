"""Batched contact assembly and batched maxima against the per-configuration code and closed forms."""

import numpy as np
import pytest

from frictionwrench import ContactSystem, exact_maxima, sampled_maxima, solve_box_lcp, solve_contact
from frictionwrench.contact import SystemBatch, assemble_batch, com_polar_batch
from helpers import random_q, random_task, reyes_task

FIELDS = ("J_s", "G", "M_s", "D", "C", "c_ext", "lo", "hi", "W")


def assert_same(batch, systems):
    for k, s in enumerate(systems):
        for name in FIELDS:
            got, want = getattr(batch, name)[k], getattr(s, name)
            scale = np.abs(want[np.isfinite(want)]).max(initial=1.0)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13 * scale, err_msg=name)


@pytest.mark.parametrize("n_links", [2, 3, 5])
@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_batch_assembly_equals_per_configuration_assembly(n_links, scenario):
    rng = np.random.default_rng(100 * n_links + scenario)
    task = random_task(rng, n_links, mu=rng.uniform(0.05, 1.0))
    q = np.stack([random_q(rng, task.snake) for _ in range(6)])
    assert_same(assemble_batch(task, q, scenario), [ContactSystem.assemble(task, qk, scenario) for qk in q])
    # one assembly of all rows gives the other scenarios by row selection
    full = assemble_batch(task, q, 3)
    assert_same(full.for_scenario(scenario, mu=0.4), [ContactSystem.assemble(task, qk, scenario, mu=0.4) for qk in q])


def test_com_polar_batch_equals_per_configuration():
    rng = np.random.default_rng(7)
    for n_links in (2, 4):
        task = random_task(rng, n_links)
        q = np.stack([random_q(rng, task.snake) for _ in range(8)])
        r, a = com_polar_batch(task, q)
        want = np.array([task.com_polar(qk) for qk in q])
        np.testing.assert_allclose(r, want[:, 0], rtol=1e-12)
        np.testing.assert_allclose(np.exp(1j * a), np.exp(1j * want[:, 1]), atol=1e-12)


def test_other_tasks_fall_back_to_per_configuration_assembly():
    """A task the vectorized code does not cover (here marked with welded_base) is assembled one by one."""
    task = reyes_task()
    object.__setattr__(task, "welded_base", True)   # what a task with a welded base reports
    q = np.stack([task.snake.configuration(np.radians(j)) for j in ((10, 20), (-135, 90))])
    batch = assemble_batch(task, q, 2)
    assert isinstance(batch, SystemBatch) and len(batch) == 2
    assert_same(batch, [ContactSystem.assemble(task, qk, 2) for qk in q])


def test_bad_configurations_are_rejected():
    task = reyes_task()
    with pytest.raises(ValueError, match=r"q must be finite with shape \(K, 5\)"):
        assemble_batch(task, np.zeros((3, 4)), 2)
    with pytest.raises(ValueError, match="scenario"):
        assemble_batch(task, np.zeros((3, 5)), 4)


def test_scenario_1_maxima_equal_the_closed_form():
    """Scenario 1: lambda_c = max(0, -C_0 tau) / D_00, so Psi_max = C_0 W^-1 C_0^T / D_00 (Cauchy-Schwarz)
    and Omega_max = Psi_max * G_0^T I_obj^-1 G_0 / D_00."""
    rng = np.random.default_rng(3)
    task = random_task(rng, 5)
    q = np.stack([random_q(rng, task.snake) for _ in range(20)])
    b = assemble_batch(task, q, 1)
    m = exact_maxima(b)
    c0, d00, g0 = b.C[:, 0], b.D[:, 0, 0], b.G[:, :, 0]
    psi = np.einsum("ka,ka->k", c0, np.linalg.solve(b.W, c0[..., None])[..., 0]) / d00
    np.testing.assert_allclose(m.psi_max, psi, rtol=1e-12)
    np.testing.assert_allclose(m.omega_max, psi * np.einsum("kr,rt,kt->k", g0, np.linalg.inv(b.I_obj), g0) / d00,
                               rtol=1e-12)


@pytest.mark.parametrize("scenario", [1, 3])
def test_batched_exact_maxima_are_attained_and_bound_random_torques(scenario):
    rng = np.random.default_rng(11 + scenario)
    task = random_task(rng, 4, decoupled=True)
    q = np.stack([random_q(rng, task.snake) for _ in range(10)])
    b = assemble_batch(task, q, scenario)
    m = exact_maxima(b)
    for k, qk in enumerate(q):
        s = ContactSystem.assemble(task, qk, scenario)
        for tau, value, key in ((m.tau_psi_max[k], m.psi_max[k], "lambda_norm2"),
                                (m.tau_omega_max[k], m.omega_max[k], "a_obj_norm2")):
            assert tau @ s.W @ tau == pytest.approx(1.0, rel=1e-12)
            assert getattr(solve_contact(s, tau), key) == pytest.approx(value, rel=1e-10, abs=1e-15)
        x = rng.normal(size=(2000, 3))
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        sol = solve_contact(s, np.linalg.solve(np.linalg.cholesky(s.W).T, x.T).T)
        assert sol.lambda_norm2.max() <= m.psi_max[k] * (1 + 1e-12)
        assert sol.a_obj_norm2.max() <= m.omega_max[k] * (1 + 1e-12)


def test_psi_does_not_decrease_along_rays():
    """The property behind searching Psi on the ellipsoid's boundary (scenario 2, no external wrench)."""
    rng = np.random.default_rng(5)
    for n_links in (3, 5):
        task = random_task(rng, n_links, mu=rng.uniform(0.05, 0.5))
        s = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
        d = rng.normal(size=(40, n_links - 1))
        t = np.linspace(0.0, 1.0, 200)
        tau = (t[None, :, None] * d[:, None, :]).reshape(-1, n_links - 1) * 0.2
        res = solve_box_lcp(s.D, s.c(tau), s.lo, s.hi)
        psi = np.einsum("si,ij,sj->s", res.lam, s.D, res.lam).reshape(40, 200)
        assert np.all(np.diff(psi, axis=1) >= -1e-12 * psi.max())


def test_sampled_maxima_of_a_batch_equal_those_of_a_list():
    task = reyes_task()
    q = np.stack([task.snake.configuration(np.radians(j)) for j in ((-135, -135), (40, -70), (100, 10))])
    batch = assemble_batch(task, q, 2)
    from_batch = sampled_maxima(batch, n_directions=60, n_radii=3)
    from_list = sampled_maxima([ContactSystem.assemble(task, qk, 2) for qk in q], n_directions=60, n_radii=3)
    np.testing.assert_allclose(from_batch.psi_max, [m.psi_max for m in from_list], rtol=1e-13)
    np.testing.assert_allclose(from_batch.omega_max, [m.omega_max for m in from_list], rtol=1e-13)


def test_systems_with_different_mu_stack_with_their_own_bounds():
    """One configuration at several friction coefficients (as the friction continuation does)."""
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    mus = [0.0, 0.05, 0.3]
    systems = [ContactSystem.assemble(task, q, 2, mu=m) for m in mus]
    batch = SystemBatch.from_systems(systems)
    assert batch.mu is None
    np.testing.assert_allclose(batch.hi[:, 1], [task.snake.masses[1] * task.g * m for m in mus])
    stacked = sampled_maxima(systems, n_directions=60, n_radii=3)
    single = [sampled_maxima([s], n_directions=60, n_radii=3)[0] for s in systems]
    np.testing.assert_allclose([m.psi_max for m in stacked], [m.psi_max for m in single], rtol=1e-13)
    with pytest.raises(ValueError, match="scenarios 1 and 3"):
        exact_maxima(batch)
    assert exact_maxima(systems[0]).psi_max == pytest.approx(
        exact_maxima(ContactSystem.assemble(task, q, 1)).psi_max, rel=1e-14)


def test_exact_maxima_with_a_bilateral_contact_row():
    """A contact row without the unilateral bound (as a bilateral point contact has) gives one pattern,
    all rows held: the maxima are attained and bound dense samples solved with those bounds."""
    import dataclasses

    rng = np.random.default_rng(21)
    task = random_task(rng, 3, decoupled=True)
    q = np.stack([random_q(rng, task.snake) for _ in range(4)])
    b3 = assemble_batch(task, q, 3)
    lo = b3.lo.copy()
    lo[:, 0] = -np.inf
    b = dataclasses.replace(b3, lo=lo)
    m = exact_maxima(b)
    ang = 2 * np.pi * np.arange(2000) / 2000
    for k in range(len(b)):
        ring = np.linalg.solve(np.linalg.cholesky(b.W[k]).T, np.stack([np.cos(ang), np.sin(ang)])).T
        for tau, value in ((ring, None), (m.tau_psi_max[k][None], m.psi_max[k])):
            res = solve_box_lcp(b.D[k], tau @ b.C[k].T, b.lo[k], b.hi[k])
            psi = np.einsum("si,ij,sj->s", res.lam, b.D[k], res.lam)
            if value is None:
                assert psi.max() <= m.psi_max[k] * (1 + 1e-12) and psi.max() >= m.psi_max[k] * (1 - 1e-4)
            else:
                assert psi[0] == pytest.approx(value, rel=1e-10)
        assert m.psi_max[k] >= exact_maxima(b3).psi_max[k] * (1 - 1e-12)   # fewer patterns, no separation
