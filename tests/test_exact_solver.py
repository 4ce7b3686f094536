"""The exact box-LCP solver against enumeration, a general QP solver and closed forms."""

import numpy as np
import pytest

from helpers import check_kkt, random_box_lcp

from frictionwrench import InputError, solve_box_lcp
from frictionwrench.io.siconos import read_siconos_lcp


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_exact_matches_enumeration(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(60):
        D, c, lo, hi = random_box_lcp(rng, n)
        ex = solve_box_lcp(D, c, lo, hi)
        en = solve_box_lcp(D, c, lo, hi, solver="enumerate")
        assert ex.status == "solved" and en.status == "solved"
        np.testing.assert_allclose(ex.lam, en.lam, atol=1e-9)
        assert ex.relative_residual < 1e-13
        check_kkt(D, c, lo, hi, ex.lam, 1e-13)


@pytest.mark.parametrize("n", [3, 7])
def test_exact_with_fixed_rows_matches_enumeration(n):
    # rows with lo == hi are held there from the start; the others start from the clipped
    # unconstrained minimizer, which these problems rarely make the answer
    rng = np.random.default_rng(200 + n)
    for _ in range(30):
        D, c, lo, hi = random_box_lcp(rng, n)
        fixed = rng.random(n) < 0.3
        lo[fixed] = hi[fixed] = rng.uniform(-0.5, 0.5, fixed.sum())
        ex = solve_box_lcp(D, 3 * c, lo, hi)
        en = solve_box_lcp(D, 3 * c, lo, hi, solver="enumerate")
        assert ex.status == "solved" and en.status == "solved"
        np.testing.assert_allclose(ex.lam, en.lam, atol=1e-9)
        np.testing.assert_array_equal(ex.lam[fixed], lo[fixed])
        check_kkt(D, 3 * c, lo, hi, ex.lam, 1e-13)


@pytest.mark.parametrize("n", [3, 9, 15])
def test_exact_matches_clarabel_qp(n):
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(200 + n)
    for _ in range(10):
        D, c, lo, hi = random_box_lcp(rng, n)
        x = cp.Variable(n)
        cons = [x[i] >= lo[i] for i in range(n) if np.isfinite(lo[i])]
        cons += [x[i] <= hi[i] for i in range(n) if np.isfinite(hi[i])]
        cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(D)) + c @ x), cons).solve(
            solver="CLARABEL", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
        ex = solve_box_lcp(D, c, lo, hi)
        assert ex.status == "solved"
        np.testing.assert_allclose(ex.lam, x.value, atol=1e-6)
        check_kkt(D, c, lo, hi, ex.lam, 1e-13)


def test_exact_on_singular_consistent_data():
    rng = np.random.default_rng(7)
    for n, rank in [(3, 1), (5, 3), (9, 4)]:
        for _ in range(30):
            D, c, lo, hi = random_box_lcp(rng, n, psd_rank=rank)
            res = solve_box_lcp(D, c, lo, hi)
            assert res.status == "solved", res.status
            check_kkt(D, c, lo, hi, res.lam, 1e-11)
            # the multipliers are not unique but w = D lam + c and the objective are
            en = solve_box_lcp(D, c, lo, hi, solver="enumerate")
            obj = lambda x: 0.5 * x @ D @ x + c @ x  # noqa: E731
            assert obj(res.lam) == pytest.approx(obj(en.lam), abs=1e-10)
            np.testing.assert_allclose(res.w, en.w, atol=1e-8)


def test_singular_problems_are_solved_exactly_when_enumeration_solves_them():
    # rank-deficient D, c not necessarily in its range, bounds infinite on one or both sides
    # (small integers, so that exact minimizers on free sets are common): "unbounded" only
    # where enumeration finds no solution either
    rng = np.random.default_rng(71)
    solved = 0
    for _ in range(400):
        n = int(rng.integers(2, 6))
        A = rng.integers(-2, 3, size=(n, int(rng.integers(1, n))))
        D, c = (A @ A.T).astype(float), rng.integers(-2, 3, size=n).astype(float)
        lo = np.where(rng.random(n) < 0.5, -np.inf, -rng.integers(0, 3, size=n))
        hi = np.where(rng.random(n) < 0.5, np.inf, rng.integers(0, 3, size=n))
        ex, en = solve_box_lcp(D, c, lo, hi), solve_box_lcp(D, c, lo, hi, solver="enumerate")
        if en.status == "solved":
            solved += 1
            assert ex.status == "solved", (D, c, lo, hi, ex.status)
            obj = lambda x: 0.5 * x @ D @ x + c @ x  # noqa: E731
            assert obj(ex.lam) == pytest.approx(obj(en.lam), abs=1e-9)
        else:
            assert ex.status.startswith("unbounded")
    assert solved > 150


def test_ray_is_found_beside_large_bound_rows_and_ill_conditioned_d_is_solved():
    # the free block [[1, 1], [1, 1]] e6 with a gradient of 1e-4 along its null space is
    # unbounded, however large D x is on the bound row (which once hid the ray)
    D = 1e6 * np.array([[1.0, 1, 0], [1, 1, 0], [0, 0, 1]])
    res = solve_box_lcp(D, [1e-4, 0, 0], [-np.inf, -np.inf, 5.0], [np.inf, np.inf, 6.0])
    assert res.status.startswith("unbounded") and np.isnan(res.lam).all()
    # positive definite with condition numbers up to 3e12: solved, not called singular
    rng = np.random.default_rng(12)
    for _ in range(50):
        Q = np.linalg.qr(rng.normal(size=(5, 5)))[0]
        D = Q @ np.diag(np.logspace(0, -rng.uniform(10, 12.5), 5)) @ Q.T
        res = solve_box_lcp((D + D.T) / 2, rng.normal(size=5), -np.inf, np.inf)
        assert res.status == "solved"


def test_unbounded_singular_problem_is_reported():
    D = np.array([[1.0, 1.0], [1.0, 1.0]])
    c = np.array([-1.0, 1.0])  # not in the range of D: the QP is unbounded without bounds
    res = solve_box_lcp(D, c, [-np.inf, -np.inf], [np.inf, np.inf])
    assert res.status.startswith("unbounded") and not res.success
    # with a bound the same data is solvable
    res = solve_box_lcp(D, c, [-np.inf, -1.0], [np.inf, 1.0])
    assert res.status == "solved"
    check_kkt(D, c, [-np.inf, -1.0], [np.inf, 1.0], res.lam, 1e-12)


def test_indefinite_matrix_is_reported():
    D = np.diag([1.0, -1.0])
    res = solve_box_lcp(D, np.zeros(2) + 0.5, [-np.inf, -np.inf], [np.inf, np.inf])
    assert not res.success


def test_degenerate_bound_with_zero_multiplier():
    # the unconstrained minimizer sits exactly on the bound lam_1 = 1: w_1 = 0 there
    D = np.array([[2.0, 0.0], [0.0, 1.0]])
    c = np.array([-2.0, -1.0])
    for lo, hi in ([0, -1], [np.inf, 1]), ([0, -1], [np.inf, 2]):
        res = solve_box_lcp(D, c, lo, hi)
        np.testing.assert_allclose(res.lam, [1.0, 1.0], atol=1e-15)
        assert res.residual <= 1e-15


def test_closed_form_one_row():
    # lam = clip(-c / d, lo, hi)
    rng = np.random.default_rng(1)
    d = rng.uniform(0.1, 3, 50)
    c = rng.normal(size=50)
    res = solve_box_lcp(d[:, None, None], c[:, None], [-0.3], [0.4])
    np.testing.assert_allclose(res.lam[:, 0], np.clip(-c / d, -0.3, 0.4), rtol=1e-15)


def test_batch_shapes_and_shared_data_agree_with_single_solves():
    """Bit for bit is the property: shared matrices and bounds only save work, a problem's answer is its
    single solve's."""
    rng = np.random.default_rng(2)
    D, _, lo, hi = random_box_lcp(rng, 4)
    c = rng.normal(size=(20, 4))
    batch = solve_box_lcp(D, c, lo, hi)
    assert batch.lam.shape == (20, 4) and batch.status.shape == (20,) and batch.active.shape == (20, 4)
    for k in range(20):
        one = solve_box_lcp(D, c[k], lo, hi)
        np.testing.assert_array_equal(one.lam, batch.lam[k])
    per = solve_box_lcp(np.repeat(D[None], 20, 0), c, np.tile(lo, (20, 1)), np.tile(hi, (20, 1)))
    np.testing.assert_array_equal(per.lam, batch.lam)
    act = batch.active
    assert np.all((act == -1) == (batch.lam <= lo)) and np.all((act == 1) == (batch.lam >= hi))


@pytest.mark.parametrize("args, word", [
    ((np.eye(2), np.zeros(3), 0, 1), "D must have shape"),
    ((np.eye(2), np.zeros(2), [0, 0, 0], 1), "lo must have shape"),
    ((np.eye(2), np.zeros(2), [1, 1], [0, 0]), "lo must be <= hi"),
    ((np.eye(2), [np.nan, 0], 0, 1), "finite"),
    ((np.eye(2), np.zeros(2), [0, np.inf], np.inf), "lo must be below inf"),
    ((np.eye(2), np.zeros(2), -np.inf, [-np.inf, 0]), "hi above -inf"),
])
def test_bad_input_is_named(args, word):
    with pytest.raises(InputError, match=word):
        solve_box_lcp(*args)


def test_unknown_solver_lists_known_ones():
    with pytest.raises(InputError, match="known solvers"):
        solve_box_lcp(np.eye(1), [1.0], 0, 1, solver="nope")


@pytest.mark.parametrize("name, expected", [
    ("lcp_deudeu.dat", [4 / 3, 7 / 3]),
    ("lcp_CPS_1.dat", None),
])
def test_symmetric_siconos_lcps(shared_data, name, expected):
    M, q = read_siconos_lcp(shared_data / "lcp-siconos" / name)
    res = solve_box_lcp(M, q, 0.0, np.inf)
    assert res.status == "solved"
    w = M @ res.lam + q
    err = np.linalg.norm(res.lam - np.maximum(0, res.lam - w)) / np.linalg.norm(q)
    assert err < 1e-12
    if expected is not None:
        np.testing.assert_allclose(res.lam, expected, rtol=1e-14)


def test_grouped_batch_across_chunks_matches_single_solves():
    # 7 matrices and 35 bound sets shared by blocks of 1200 and 240 problems: groups straddle
    # the kernel's chunks, so a stale cached factorization would show up here; the whole
    # batch runs in parallel, each group of 1200 serially, single problems serially too
    """Bit for bit is the property: groups of problems that share a matrix straddle the threads' chunks
    without changing an answer."""
    rng = np.random.default_rng(9)
    n, N = 4, 8400
    D = np.stack([random_box_lcp(rng, n)[0] for _ in range(7)])
    bounds = [random_box_lcp(rng, n)[2:] for _ in range(35)]
    lo, hi = np.stack([b[0] for b in bounds]), np.stack([b[1] for b in bounds])
    c = rng.normal(size=(N, n))
    batch = solve_box_lcp(D, c, lo, hi)
    assert batch.found and np.all(batch.relative_residual < 1e-13)
    for g in range(7):
        part = slice(1200 * g, 1200 * (g + 1))
        group = solve_box_lcp(D[g], c[part], lo[5 * g:5 * g + 5], hi[5 * g:5 * g + 5])
        np.testing.assert_array_equal(group.lam, batch.lam[part])
        np.testing.assert_array_equal(group.w, batch.w[part])
    for k in range(0, N, 37):
        one = solve_box_lcp(D[k // 1200], c[k], lo[k // 240], hi[k // 240])
        np.testing.assert_array_equal(one.lam, batch.lam[k])
