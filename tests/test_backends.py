"""Every box-LCP backend against ``exact`` on random and model-generated problems."""

import numpy as np
import pytest
from helpers import backend_or_skip, check_kkt, OTHERS, random_box_lcp, random_q, random_task

import frictionwrench as fw
from frictionwrench.errors import SolverNotAvailable
from frictionwrench.solvers import registry

def model_problems(rng, n_links, n_conf=3, n_tau=4):
    """Scenario 2 box LCPs of random snakes: D (n_conf, n, n), c (n_conf * n_tau, n), bounds."""
    D, c, lo, hi = [], [], [], []
    for _ in range(n_conf):
        task = random_task(rng, n_links)
        s = fw.ContactSystem.assemble(task, random_q(rng, task.snake), 2)
        tau = rng.normal(size=(n_tau, n_links - 1)) * 2.0
        D.append(s.D), c.append(s.c(tau)), lo.append(s.lo), hi.append(s.hi)
    return np.array(D), np.concatenate(c), np.array(lo), np.array(hi)


@pytest.mark.parametrize("name", OTHERS)
def test_backend_agrees_with_exact_on_random_box_lcps(name):
    backend_or_skip(name)
    rng = np.random.default_rng(300)
    for n in (3, 6):
        for _ in range(4):
            D, _, lo, hi = random_box_lcp(rng, n)
            c = rng.normal(size=(3, n))
            ref = fw.solve_box_lcp(D, c, lo, hi)
            res = fw.solve_box_lcp(D, c, lo, hi, solver=name)
            assert res.found, (res.status, res.relative_residual)
            np.testing.assert_allclose(res.lam, ref.lam, atol=1e-6)
            assert np.all(res.relative_residual <= fw.solvers.tolerances.tolerance(name).accept)


@pytest.mark.parametrize("name", OTHERS)
def test_backend_agrees_with_exact_on_model_problems(name):
    backend_or_skip(name)
    rng = np.random.default_rng(301)
    for n_links in (3, 5):
        D, c, lo, hi = model_problems(rng, n_links)
        ref = fw.solve_box_lcp(D, c, lo, hi)
        res = fw.solve_box_lcp(D, c, lo, hi, solver=name)
        assert ref.found and res.found, res.status
        np.testing.assert_allclose(res.lam, ref.lam, atol=1e-6 * max(1.0, np.abs(ref.lam).max()))


def test_lemke_matches_exact_on_box_lcps_with_every_kind_of_bound():
    rng = np.random.default_rng(302)
    for n in (1, 2, 4, 7):
        for _ in range(15):
            D, c, lo, hi = random_box_lcp(rng, n)
            lo[-1], hi[-1] = (-np.inf, np.inf) if n > 1 else (lo[-1], hi[-1])  # a free row
            ex = fw.solve_box_lcp(D, c, lo, hi)
            le = fw.solve_box_lcp(D, c, lo, hi, solver="lemke")
            assert le.status == "solved"
            np.testing.assert_allclose(le.lam, ex.lam, atol=1e-9)
            check_kkt(D, c, lo, hi, le.lam, 1e-12)


def test_lemke_on_singular_consistent_box_lcps():
    rng = np.random.default_rng(303)
    for n, rank in [(3, 1), (5, 3)]:
        for _ in range(10):
            D, c, lo, hi = random_box_lcp(rng, n, psd_rank=rank)
            le = fw.solve_box_lcp(D, c, lo, hi, solver="lemke")
            ex = fw.solve_box_lcp(D, c, lo, hi)
            assert le.status == "solved", le.status
            np.testing.assert_allclose(le.w, ex.w, atol=1e-8)  # w is unique, lam need not be


def test_lemke_general_lcp_matches_enumeration():
    # nonsymmetric P-matrices (positive definite symmetric part): a unique solution
    rng = np.random.default_rng(304)
    for p in (2, 3, 5):
        for _ in range(10):
            A = rng.normal(size=(p, p))
            M = A @ A.T + 0.1 * np.eye(p) + (A - A.T)
            q = rng.normal(size=p)
            le = fw.solve_lcp(M, q)
            en = fw.solve_lcp(M, q, solver="enumerate")
            assert le.status == "solved" and en.status == "solved"
            np.testing.assert_allclose(le.lam, en.lam, atol=1e-9)
            assert np.all(le.lam >= 0) and np.all(le.w >= -1e-12) and abs(le.lam @ le.w) < 1e-12


@pytest.mark.parametrize("name", [s for s in OTHERS if s != "lemke"])
def test_qp_backends_solve_random_monotone_lcps(name):
    # M = S + K (S positive definite, K skew): a unique solution, found by Lemke; the QP
    # backends solve min z^T (M z + q) s.t. z >= 0, M z + q >= 0 (optimal value 0)
    backend_or_skip(name)
    if not registry._load(name).capabilities.monotone_lcp:
        pytest.skip(f"{name} solves box QPs only")
    rng = np.random.default_rng(3)  # Clarabel stalled on 2 of these at its box tolerance 1e-12
    for _ in range(40):
        n = int(rng.integers(2, 7))
        A, K = rng.normal(size=(n, n)), rng.normal(size=(n, n))
        M, q = A @ A.T + K - K.T, rng.normal(size=n)
        res = fw.solve_lcp(M, q, solver=name)
        assert res.status == "solved", res.status
        np.testing.assert_allclose(res.lam, fw.solve_lcp(M, q).lam, atol=1e-6)


def test_lemke_batch_shares_m():
    rng = np.random.default_rng(305)
    M = np.array([[2.0, 1.0], [-1.0, 2.0]])
    q = rng.normal(size=(6, 2))
    batch = fw.solve_lcp(M, q)
    for k in range(6):
        np.testing.assert_array_equal(fw.solve_lcp(M, q[k]).lam, batch.lam[k])


def test_lcp_exact_needs_symmetric_psd_m():
    M = np.array([[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(fw.InputError, match="symmetric positive semidefinite"):
        fw.solve_lcp(M, [-1.0, -1.0], solver="exact")
    with pytest.raises(fw.InputError, match="symmetric positive semidefinite"):
        fw.solve_lcp(-np.eye(2), [-1.0, -1.0], solver="exact")


def test_lcp_qp_backend_rejects_non_monotone_m():
    pytest.importorskip("clarabel")
    M = np.array([[0.0, -1.0], [3.0, 0.0]])  # symmetric part [[0, 1], [1, 0]]: indefinite
    with pytest.raises(fw.InputError, match="monotone"):
        fw.solve_lcp(M, [-1.0, -1.0], solver="clarabel")


def test_highs_is_exact_where_its_qp_solver_stops_at_an_interior_zero():
    # two benchmark problems (Fig. 1 grid, n = 3) where HiGHS, given the box as it is, returns
    # a wheel force of exactly 0 for -1.7e-6 and -6.0e-5; the shifted variables fix it
    backend_or_skip("qpsolvers-highs")
    D = np.array([[[0.8230073001017324, -0.088114369612665, 0.04394057317207392],
                   [-0.088114369612665, 0.4208129433605005, 0.05405611840181776],
                   [0.04394057317207392, 0.05405611840181776, 0.7991414146552237]],
                  [[0.8230327928659764, -0.10170081439514055, 0.04145404255511662],
                   [-0.10170081439514055, 0.4021738719554551, 0.005859585611242203],
                   [0.04145404255511662, 0.005859585611242203, 0.7818480085300141]]])
    c = np.array([[-0.0026417699471527395, -0.0003131839556038117, -0.008232586534449724],
                  [-0.3281952231815948, -0.10859996026906138, -0.02068756368574149]])
    lo, hi = np.array([0.0, -0.981, -0.981]), np.array([np.inf, 0.981, 0.981])
    ref = fw.solve_box_lcp(D, c, lo, hi)
    assert ref.lam[0, 1] < -1e-6 and ref.lam[1, 2] < -1e-5 and np.all(ref.active == 0)
    res = fw.solve_box_lcp(D, c, lo, hi, solver="qpsolvers-highs")
    assert np.all(res.success)
    np.testing.assert_allclose(res.lam, ref.lam, rtol=0, atol=1e-9)


def test_inaccurate_backend_answer_is_reported_and_contact_falls_back_to_exact():
    pytest.importorskip("osqp")
    rng = np.random.default_rng(306)
    D, c, lo, hi = model_problems(rng, 3, n_conf=1, n_tau=20)
    loose = fw.solve_box_lcp(D, c, lo, hi, solver="osqp", tol=1e-2, polish=False, max_iter=20)
    inaccurate = loose.status == "inaccurate: residual above tolerance"
    assert inaccurate.any()  # OSQP said "solved", frictionwrench's own residual says otherwise
    assert np.all(loose.relative_residual[inaccurate] > fw.solvers.tolerances.tolerance("osqp").accept)
    assert np.all(loose.relative_residual[loose.success] <= fw.solvers.tolerances.tolerance("osqp").accept)
    task = random_task(np.random.default_rng(307), 3)
    system = fw.ContactSystem.assemble(task, random_q(np.random.default_rng(308), task.snake), 2)
    tau = np.random.default_rng(309).normal(size=(20, 2))
    sol = fw.solve_contact(system, tau, solver="osqp", tol=1e-2, polish=False, max_iter=20)
    ref = fw.solve_contact(system, tau)
    assert sol.solver == "exact"
    np.testing.assert_array_equal(sol.lam, ref.lam)
    with pytest.raises(fw.SolverError, match="residual"):
        fw.solve_contact(system, tau, solver="osqp", fallback=False, tol=1e-2, polish=False, max_iter=20)


def test_missing_backend_says_how_to_install():
    pytest.importorskip("cvxpy")
    registry.register("cvxpy-nosuchsolver", "frictionwrench.solvers.cvxpy_", "cvxpy", "solvers",
                      method="NOSUCHSOLVER")
    try:
        assert "cvxpy-nosuchsolver" not in fw.available_solvers()
        with pytest.raises(SolverNotAvailable, match=r'pip install "\.\[solvers\]"'):
            fw.solve_box_lcp(np.eye(2), [1.0, 1.0], 0, 1, solver="cvxpy-nosuchsolver")
    finally:
        del registry.BACKENDS["cvxpy-nosuchsolver"]


def test_unknown_option_is_named():
    with pytest.raises(fw.InputError, match="polish"):
        fw.solve_box_lcp(np.eye(2), [1.0, 1.0], 0, 1, solver="exact", polish=True)


@pytest.mark.parametrize("name", OTHERS)
def test_cli_solve_with_every_backend(name, capsys):
    import json

    from frictionwrench.cli import main

    backend_or_skip(name)
    args = ["solve", "--joints", "-40,60", "--tau", "0.03,-0.02", "--json"]
    assert main(args) == 0
    ref = json.loads(capsys.readouterr().out)
    assert main(args + ["--solver", name]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["solver"] == name
    np.testing.assert_allclose(out["lambda"], ref["lambda"], atol=1e-6)


def test_daqp_gets_contiguous_torque_terms():
    """daqp reads the raw buffer of its vector (a strided row gives a wrong answer, marked solved by
    daqp itself); ContactSystem.c returns C-contiguous rows, so qpsolvers-daqp and direct calls agree
    with exact."""
    daqp = pytest.importorskip("daqp")
    task = fw.load_problem("reyes2017").task
    s = fw.ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 2)
    tau = np.random.default_rng(4).uniform(-0.05, 0.05, (6, 2))
    c = s.c(tau)
    assert c.flags["C_CONTIGUOUS"]
    ref = fw.solve_box_lcp(s.D, c, s.lo, s.hi)
    for k in range(len(c)):
        x, _, flag, _ = daqp.solve(s.D, c[k], np.zeros((0, 3)), s.hi, s.lo)
        assert flag == 1
        np.testing.assert_allclose(x, ref.lam[k], atol=1e-12)
