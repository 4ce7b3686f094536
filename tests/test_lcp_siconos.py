"""``solve_lcp`` on the Siconos LCP test data (tests/data/lcp-siconos, column-major)."""

import numpy as np
import pytest
from helpers import OTHERS, backend_or_skip

import frictionwrench as fw
from frictionwrench.io.siconos import read_siconos_lcp
from frictionwrench.solvers import lemke

#: the unique (or one listed) solution of each file, from its README
KNOWN = {
    "lcp_deudeu.dat": [4 / 3, 7 / 3],
    "lcp_ortiz.dat": [2 / 3, 0, 1 / 3, 0],
    "lcp_exp_murty.dat": [0, 0, 0, 0, 0, 1],
    "lcp_exp_murty2.dat": [0, 0, 0, 0, 0, 64],
    "lcp_CPS_2.dat": [0, 1, 3],
    "lcp_CPS_4.dat": [2, 2, 2, 92],
    "lcp_Pang_isolated_sol.dat": [1, 0, 0],
}
MONOTONE = ["lcp_deudeu.dat", "lcp_ortiz.dat", "lcp_exp_murty.dat", "lcp_exp_murty2.dat",
            "lcp_CPS_1.dat", "lcp_CPS_4.dat"]
ALL = sorted(KNOWN) + ["lcp_CPS_1.dat", "lcp_CPS_3.dat", "lcp_Pang_isolated_sol_perturbed.dat"]


def load(shared_data, name):
    return read_siconos_lcp(shared_data / "lcp-siconos" / name)


def siconos_error(M, q, z):
    """Siconos' relative error ``||z - max(0, z - w)||_2 / ||q||_2``."""
    w = M @ z + q
    return np.linalg.norm(z - np.maximum(0.0, z - w)) / np.linalg.norm(q)


@pytest.mark.parametrize("name", sorted(KNOWN) + ["lcp_CPS_1.dat", "lcp_CPS_3.dat"])
def test_lemke_solves(shared_data, name):
    M, q = load(shared_data, name)
    res = fw.solve_lcp(M, q, solver="lemke")
    assert res.status == "solved"
    assert siconos_error(M, q, res.lam) < 1e-8
    if name in KNOWN:
        np.testing.assert_allclose(res.lam, KNOWN[name], atol=1e-12)
    elif name == "lcp_CPS_3.dat":  # a bimatrix game: one of its solutions, see below
        assert res.extras["lemke_howson"][0]
    else:  # CPS_1: a point of the segment z1 + z2 = 1, z >= 0
        assert res.lam.sum() == pytest.approx(1.0, abs=1e-14) and np.all(res.lam >= 0)


def test_perturbed_pang_problem_is_reported_infeasible(shared_data):
    M, q = load(shared_data, "lcp_Pang_isolated_sol_perturbed.dat")
    for solver in ("lemke", "enumerate"):
        res = fw.solve_lcp(M, q, solver=solver)
        assert not res.success and res.status != "solved"
    assert fw.solve_lcp(M, q).status.startswith("secondary ray")
    with pytest.raises(fw.InputError):
        fw.solve_lcp(M, q, solver="exact")


def test_bimatrix_game_is_solved_by_lemke_howson(shared_data):
    # CPS 2009 example 4.4.23: Lemke's method ends on a secondary ray at its second pivot
    # whatever the covering vector (Siconos flags LEMKE as failing); Lemke-Howson solves it
    M, q = load(shared_data, "lcp_CPS_3.dat")
    for d in (np.ones(4), np.array([1.0, 1e-3, 1e-3, 1e-3]), np.array([0.3, 0.9, 0.2, 0.6])):
        status, pivots = lemke._lemke(M, q, d, np.empty(4), np.empty(4, np.int8), 1e-11, 100)
        assert status == lemke.RAY and pivots == 1
    listed = np.array([[1 / 10, 0, 1 / 10, 0], [0, 1 / 15, 0, 1 / 15], [1 / 90, 2 / 45, 1 / 90, 2 / 45]])
    for solver in ("lemke", "enumerate"):
        res = fw.solve_lcp(M, q, solver=solver)
        assert res.status == "solved" and siconos_error(M, q, res.lam) < 1e-12
        assert np.min(np.abs(listed - res.lam).max(axis=1)) < 1e-12
    assert fw.solve_lcp(M, q).extras["lemke_howson"][0]


def test_lemke_howson_on_random_bimatrix_games():
    # positive payoffs, half of them small integers (degenerate games), in units from 1e-12
    # to 1e12, q < 0 scaled per row: complementary solutions whatever the units
    rng = np.random.default_rng(1964)
    for trial in range(300):
        m, n = rng.integers(1, 6, size=2)
        draw = (lambda s: rng.integers(1, 4, size=s).astype(float)) if trial % 2 else (lambda s: rng.random(s) + 0.01)
        M = np.zeros((m + n, m + n))
        M[:m, m:], M[m:, :m] = draw((m, n)), draw((n, m))
        M *= 10.0 ** rng.uniform(-12, 12)
        q = -rng.uniform(0.1, 2.0, size=m + n) * 10.0 ** rng.uniform(-6, 6)
        res = fw.solve_lcp(M, q)
        assert res.status == "solved" and res.extras["lemke_howson"][0], (trial, res.status)
        z, w = res.lam, M @ res.lam + q
        scale = np.abs(q).max()
        assert z.min() >= 0 and w.min() >= -1e-12 * scale and z.any()
        assert np.abs(z * w).max() <= 1e-12 * z.max() * scale
    # a zero in a block: not a game in this sense, so Lemke's method runs instead
    M[0, -1] = 0.0
    assert not fw.solve_lcp(M, -np.ones(m + n)).extras["lemke_howson"][0]
    # a failure returns no z, through either method
    A = np.array([[8.0, 7.0], [4.0, 5.0]])
    game = np.block([[np.zeros((2, 2)), A], [A.T, np.zeros((2, 2))]])
    for M_, max_iter in ((game, 1), (M, 0)):
        res = fw.solve_lcp(M_, -np.ones(len(M_)), max_iter=max_iter)
        assert res.status == "iteration limit reached" and np.isnan(res.lam).all()


def test_lemke_reports_the_iteration_limit(shared_data):
    M, q = load(shared_data, "lcp_exp_murty2.dat")  # Murty's exponential path
    full = fw.solve_lcp(M, q)
    assert full.extras["iterations"][0] > 6
    res = fw.solve_lcp(M, q, max_iter=3)
    assert res.status == "iteration limit reached"


@pytest.mark.parametrize("name", ["lcp_deudeu.dat", "lcp_CPS_1.dat"])
def test_exact_solves_the_symmetric_ones(shared_data, name):
    M, q = load(shared_data, name)
    res = fw.solve_lcp(M, q, solver="exact")
    assert res.status == "solved" and siconos_error(M, q, res.lam) < 1e-14


@pytest.mark.parametrize("name", [n for n in ALL if n not in ("lcp_deudeu.dat", "lcp_CPS_1.dat")])
def test_exact_refuses_the_nonsymmetric_ones(shared_data, name):
    M, q = load(shared_data, name)
    with pytest.raises(fw.InputError, match="lemke"):
        fw.solve_lcp(M, q, solver="exact")


@pytest.mark.parametrize("solver", [s for s in OTHERS if s != "lemke"])
def test_monotone_problems_through_qp_backends(shared_data, solver):
    backend_or_skip(solver)
    for name in MONOTONE:
        M, q = load(shared_data, name)
        res = fw.solve_lcp(M, q, solver=solver)
        hessian = M + M.T
        if solver.endswith("quadprog") and np.linalg.eigvalsh(hessian).min() < 1e-9:
            assert not res.success  # quadprog needs a positive definite Hessian: it says so
            continue
        assert res.status == "solved", (name, res.status)
        assert siconos_error(M, q, res.lam) < 1e-6, name
        if name in KNOWN:
            np.testing.assert_allclose(res.lam, KNOWN[name], atol=1e-5 * max(1, np.max(KNOWN[name])))


def test_lemke_howson_with_payoffs_over_twelve_orders_of_magnitude():
    # every answer is right in each row's own units, or reported; nearly all are answers
    rng = np.random.default_rng(8)
    solved = 0
    for _ in range(300):
        m, n = rng.integers(1, 5, size=2)
        M = np.zeros((m + n, m + n))
        M[:m, m:], M[m:, :m] = 10.0 ** rng.uniform(-6, 6, size=(m, n)), 10.0 ** rng.uniform(-6, 6, size=(n, m))
        q = -np.ones(m + n)
        res = fw.solve_lcp(M, q)
        if res.status == "solved":
            solved += 1
            z, w = res.lam, M @ res.lam + q
            assert np.max(np.abs(np.minimum(z, w)) / (1 + np.abs(M) @ z)) < 1e-10
        else:
            assert np.isnan(res.lam).all()
    assert solved >= 290
    # the two-strategy games of the review, equilibria at (0, s, s) for payoff scale s
    for s, eps in ((1e6, 1e-6), (1.0, 1e-12)):
        M = np.zeros((3, 3))
        M[0, 2], M[1, 2], M[2, 0], M[2, 1] = s, eps, s, eps
        res = fw.solve_lcp(M, -np.ones(3))
        assert res.status == "solved"
        np.testing.assert_allclose(res.lam, [0, 1 / eps, 1 / eps], rtol=1e-12)
