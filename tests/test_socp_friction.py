"""Issue 25: Coulomb friction at the object as well as on the ground (``solve_socp(cones=...)``): the
fixed point on the object's normal forces converges to answers that Coulomb's law accepts, equal to
the mixed box-and-cone problem's unique solution where the ground is the paper's wheels, and a fixed
point stopped early is reported with its residual, never as solved."""

import numpy as np
import pytest
from helpers import ground_system, random_q, random_task

from frictionwrench.contact import ContactSystem
from frictionwrench.solvers.mixed import solve_mixed
from frictionwrench.solvers.socp import solve_socp


def friction_batch(rng, n_links, model, mu_object=0.4, n_tau=40, mu_long=0.05):
    task = random_task(rng, n_links, mu=0.1).with_mu_object(mu_object)
    q = random_q(rng, task.snake)
    D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, model, mu_long=mu_long)
    cones = ContactSystem.assemble(task, q, 1).cones
    tau = rng.uniform(-1, 1, (n_tau, C.shape[1])) * rng.uniform(0.05, 2, (n_tau, 1))
    return D, tau @ C.T + c_ext, lo, hi, blocks, s, cones


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_the_fixed_point_satisfies_coulomb_at_the_object(model):
    rng = np.random.default_rng(2540)
    for n_links in (2, 4, 6):
        D, c, lo, hi, blocks, s, (normal, tangent, mu) = friction_batch(rng, n_links, model)
        res = solve_socp(D, c, lo, hi, blocks, s, cones=(normal, tangent, mu))
        assert res.success.mean() >= 0.95, np.unique(res.status)
        ok = res.success
        assert np.all(res.residual[ok] <= 1e-10)
        ln, lt, wt = res.lam[ok, normal[0]], res.lam[ok, tangent[0]], res.w[ok, tangent[0]]
        scale = np.abs(res.lam[ok]).max(axis=1)
        assert np.all(ln >= 0) and np.all(np.abs(lt) <= mu[0] * ln + 1e-12 * scale)
        states = res.extras["cone_states"][ok, 0]
        assert set(np.unique(states)) <= {0, 1, 2, 3}
        slide_plus = states == 2
        assert np.all(wt[slide_plus] <= 1e-9 * np.abs(c[ok][slide_plus]).max(axis=1))


def test_the_wheel_ground_gives_the_mixed_problems_solution():
    """``mu_long = 0`` turns the ground into box rows: the program is the mixed box-and-cone problem of
    :mod:`frictionwrench.solvers.mixed`; where its enumeration finds one solution, the fixed point's
    answer is it."""
    rng = np.random.default_rng(2541)
    compared = 0
    for _ in range(3):
        task = random_task(rng, 3, mu=0.1).with_mu_object(0.3)
        q = random_q(rng, task.snake)
        D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, "coulomb", mu_long=0.0, links=task.wheel_links)
        normal, tangent, mu = ContactSystem.assemble(task, q, 1).cones
        tau = rng.uniform(-1, 1, (15, C.shape[1]))
        c = tau @ C.T + c_ext
        res = solve_socp(D, c, lo, hi, blocks, s, cones=(normal, tangent, mu))
        lo_m, hi_m = lo.copy(), hi.copy()
        for j, rows in enumerate(blocks):   # the blocks as the box rows they are: f_t = 0, |f_n| <= s_n
            lo_m[rows[0]] = hi_m[rows[0]] = 0.0
            lo_m[rows[1]], hi_m[rows[1]] = -s[2 * j + 1], s[2 * j + 1]
        lam, err, status = solve_mixed(D[None], c, lo_m[None], hi_m[None], normal, tangent, mu, solver="enumerate")
        for k in range(c.shape[0]):
            if status[k] == "solved" and res.success[k]:
                scale = np.abs(lam[k]).max()
                assert np.abs(res.lam[k] - lam[k]).max() <= 1e-9 * scale
                compared += 1
    assert compared >= 30


def test_a_fixed_point_stopped_early_is_reported():
    rng = np.random.default_rng(2542)
    D, c, lo, hi, blocks, s, cones = friction_batch(rng, 4, "coulomb", mu_object=0.6)
    res = solve_socp(D, c, lo, hi, blocks, s, cones=cones, cone_steps=1)
    assert np.any(~res.success)
    assert "object friction: the fixed point on the normal forces did not converge" in set(res.status)
    assert np.all(np.isfinite(res.residual[~res.success]))
