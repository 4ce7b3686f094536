"""Issue 25: the established solvers as cross-checks of the exact cone-program solver. Every backend
(Clarabel directly, cvxpy with Clarabel and SCS) agrees with ``exact`` on the accelerations ``w``
(unique even where ``lam`` is not) to 1e-6 of their terms, on random Delassus matrices ``A I^-1 A^T``
of full and deficient row rank and on the ground rows of random snakes, 2 to 9 links; each answer is
judged by frictionwrench's residual, never by its solver's status."""

import numpy as np
import pytest
from helpers import ground_system, random_q, random_task

from frictionwrench.errors import InputError
from frictionwrench.solvers.socp import BACKENDS, available_socp_solvers, solve_socp

OTHERS = ["clarabel", "cvxpy-clarabel", "cvxpy-scs"]


def delassus(rng, n_links, model, deficient):
    """``A I^-1 A^T`` of a random ``A`` (rows of the object contact and the ground blocks) and a random
    inertia, of full row rank or of the rank of a snake (``n_links + 5`` columns); semi-axes of the
    model's blocks (one per row, in block order)."""
    size = 3 if model == "limit-surface" else 2
    n = 1 + size * n_links
    cols = min(n, n_links + 5) if deficient else n + 2
    A = rng.standard_normal((n, cols))
    M = rng.standard_normal((cols, cols))
    D = A @ np.linalg.inv(M @ M.T + cols * np.eye(cols)) @ A.T
    blocks = [tuple(range(1 + size * k, 1 + size * (k + 1))) for k in range(n_links)]
    s = rng.uniform(0.05, 1.0, size * n_links)
    c = rng.standard_normal((6, cols)) @ np.linalg.pinv(M @ M.T + cols * np.eye(cols)) @ A.T * rng.uniform(0.1, 5)
    return 0.5 * (D + D.T), c, np.r_[0.0, np.full(n - 1, -np.inf)], np.full(n, np.inf), blocks, s


def cases():
    rng = np.random.default_rng(2525)
    for n_links in range(2, 10):
        for model in ("coulomb", "limit-surface"):
            for deficient in (False, True):
                yield delassus(rng, n_links, model, deficient)
            task = random_task(rng, n_links, mu=0.1)
            q = random_q(rng, task.snake)
            D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, model)
            tau = rng.uniform(-1, 1, (6, C.shape[1])) * rng.uniform(0.02, 2, (6, 1))
            yield D, tau @ C.T + c_ext, lo, hi, blocks, s


@pytest.mark.slow
@pytest.mark.parametrize("solver", OTHERS)
def test_every_backend_agrees_with_exact(solver):
    worst, judged = 0.0, 0
    for D, c, lo, hi, blocks, s in cases():
        ref = solve_socp(D, c, lo, hi, blocks, s)
        assert ref.found
        res = solve_socp(D, c, lo, hi, blocks, s, solver=solver)
        terms = np.abs(c) + np.abs(ref.lam) @ np.abs(D).T
        ok = res.success
        judged += ok.sum()
        err = np.abs(res.w - ref.w)[ok] / terms.max(axis=1, keepdims=True)[ok]
        worst = max(worst, err.max(initial=0.0))
        assert np.all(res.residual[ok] <= res_accept(solver))
    assert judged >= 0.8 * 6 * 8 * 2 * 3, f"{solver} solved only {judged} problems"
    assert worst <= 1e-6


def res_accept(solver):
    from frictionwrench.solvers.socp import TOLERANCES
    return TOLERANCES[solver].accept


def test_a_backend_answer_is_judged_by_the_residual_not_its_status():
    """A loose Clarabel answer says "Solved" and is reported inaccurate by frictionwrench."""
    rng = np.random.default_rng(2526)
    D, c, lo, hi, blocks, s = delassus(rng, 5, "limit-surface", True)
    loose = solve_socp(D, c, lo, hi, blocks, s, solver="clarabel", tol=1e-3, accept_tol=1e-9)
    assert np.any(~loose.success)
    assert set(loose.status[~loose.success]) <= {"inaccurate: relative residual above tolerance"}


def test_the_registry():
    assert set(OTHERS) | {"exact"} == set(BACKENDS)
    assert set(available_socp_solvers()) == set(BACKENDS)
    assert not any(name.startswith("qpsolvers") for name in BACKENDS)   # no qpsolvers backend takes cones
    with pytest.raises(InputError, match="unknown option"):
        solve_socp(np.eye(2), [1.0, 1.0], 0.0, np.inf, [(0, 1)], [1.0, 1.0], solver="clarabel", nosuch=1)
