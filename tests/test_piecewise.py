"""Scenario 2 maxima by branch and bound (metrics/piecewise.py) against closed forms and dense sampling."""

import numpy as np
import pytest

from frictionwrench.contact import ContactSystem
from frictionwrench.errors import InputError
from frictionwrench.metrics import MaximaProblem
from frictionwrench.metrics import piecewise as pw
from frictionwrench.metrics.piecewise import piecewise_maxima
from frictionwrench.solvers import solve_box_lcp
from helpers import arrays, check_result, dense, reyes_task, snake_task


@pytest.mark.parametrize("n_joints", [1, 2, 3, 4, 5])
def test_against_dense_sampling(n_joints):
    rng = np.random.default_rng(n_joints)
    args = arrays(snake_task(n_joints), rng.uniform(-135, 135, (3, n_joints)))
    r = piecewise_maxima(*args)
    check_result(args, r)
    psi_d, omega_d = dense(args, 3000, rng, ball=True)
    # the value is at least every sample (it is the maximum), the certificate at least the value
    assert np.all(r.psi_max >= psi_d * (1 - 1e-12)) and np.all(r.omega_max >= omega_d * (1 - 1e-12))
    assert np.all(r.psi_max_upper >= psi_d) and np.all(r.omega_max_upper >= omega_d)


def test_mu_zero_is_the_eigenvalue_maximum():
    """mu = 0: wheels carry no force, lambda_0 = max(0, -C_0 tau / D_00): closed forms (eq. 32-34)."""
    rng = np.random.default_rng(7)
    args = arrays(snake_task(3, mu=0.0), rng.uniform(-135, 135, (4, 3)))
    D, C, _, _, _, G, I_obj, W, _ = args
    r = piecewise_maxima(*args)
    check_result(args, r)
    c0 = C[:, 0]
    psi = np.einsum("ka,ka->k", c0, np.linalg.solve(W, c0[..., None])[..., 0]) / D[:, 0, 0]
    g0 = G[:, :, 0]
    omega = psi * np.einsum("kr,kr->k", g0, np.linalg.solve(I_obj, g0.T).T) / D[:, 0, 0]
    np.testing.assert_allclose(r.psi_max, psi, rtol=1e-12)
    np.testing.assert_allclose(r.omega_max, omega, rtol=1e-12)
    assert np.all(pw.certified(r, 1e-6))


def test_huge_bounds_give_the_scenario_3_eigenvalue_maximum():
    """Bounds far beyond any force: lambda is homogeneous; the maximum is the larger of the
    two patterns' generalized eigenvalues (object contact held or separated)."""
    rng = np.random.default_rng(8)
    args = arrays(snake_task(4), rng.uniform(-135, 135, (3, 4)))
    args[3] = np.where(np.isfinite(args[3]) & (args[3] < 0), -1e9, args[3])
    args[4] = np.where(np.isfinite(args[4]), 1e9, args[4])
    D, C, _, _, _, G, I_obj, W, _ = args
    r = piecewise_maxima(*args)
    check_result(args, r)
    L = np.linalg.cholesky(W)
    Li = np.linalg.inv(L)

    def top(Q):
        return np.linalg.eigvalsh(Li @ Q @ np.swapaxes(Li, 1, 2))[:, -1]

    Ioi = np.linalg.inv(I_obj)
    best = {"psi": -np.inf, "omega": -np.inf}
    for rows in (slice(None), slice(1, None)):
        Kmat = np.linalg.solve(D[:, rows, rows], C[:, rows])
        GK = G[:, :, rows] @ Kmat
        best["psi"] = np.maximum(best["psi"], top(np.swapaxes(C[:, rows], 1, 2) @ Kmat))
        best["omega"] = np.maximum(best["omega"], top(np.swapaxes(GK, 1, 2) @ Ioi @ GK))
    np.testing.assert_allclose(r.psi_max, best["psi"], rtol=1e-10)
    np.testing.assert_allclose(r.omega_max, best["omega"], rtol=1e-10)


def region_sphere_max(D, CT, c_ext, lo, hi, active, metric, G=None, Ioi=None, f=None):
    """max of a pattern's exact quadratic on the unit sphere of x, by the secular equation (brentq)."""
    from scipy.optimize import brentq

    F = active == 0
    beta = np.where(active < 0, lo, np.where(active > 0, hi, 0.0))
    P = np.zeros_like(CT)
    p = beta.copy()
    P[F] = -np.linalg.solve(D[np.ix_(F, F)], CT[F])
    p[F] = -np.linalg.solve(D[np.ix_(F, F)], c_ext[F] + D[np.ix_(F, ~F)] @ beta[~F])
    if metric == "psi":
        Y, y, Wm = P, p, D
    else:
        Y, y, Wm = G @ P, G @ p + f, Ioi
    H, h, k = Y.T @ Wm @ Y, Y.T @ Wm @ y, y @ Wm @ y
    e, V = np.linalg.eigh(H)
    b = V.T @ h
    if np.linalg.norm(b) <= 1e-14 * np.abs(H).max():      # homogeneous: the top eigenvector
        return e[-1] + k, V[:, -1]
    norm = lambda mu: np.sum((b / (mu - e)) ** 2) - 1  # noqa: E731
    if norm(e[-1] + 1e-14 * (1 + abs(e[-1]))) <= 0:
        return None, None       # the hard case: not used here
    mu = brentq(norm, e[-1] + 1e-14 * (1 + abs(e[-1])), e[-1] + np.linalg.norm(b) + 1, xtol=1e-15, rtol=1e-15)
    x = V @ (b / (mu - e))
    return x @ H @ x + 2 * h @ x + k, x


def test_interior_region_maxima_equal_the_region_quadratic():
    """Where the maximizer lies inside one pattern's region, the value is that region's exact
    quadratic maximum on the sphere (to round-off)."""
    rng = np.random.default_rng(9)
    args = arrays(snake_task(3), rng.uniform(-135, 135, (12, 3)))
    D, C, c_ext, lo, hi, G, I_obj, W, f = args
    r = piecewise_maxima(*args)
    T = np.swapaxes(np.linalg.inv(np.linalg.cholesky(W)), 1, 2)
    checked = 0
    for k in range(len(D)):
        tau = r.tau_psi_max[k]
        res = solve_box_lcp(D[k], C[k] @ tau + c_ext[k], lo[k], hi[k])
        w, lam = res.w, res.lam
        margin = np.where(res.active == 0, np.minimum(lam - lo[k], hi[k] - lam), np.abs(w))
        if margin.min() < 1e-6:      # on a kink: not this test's case
            continue
        q, x = region_sphere_max(D[k], C[k] @ T[k], c_ext[k], lo[k], hi[k], res.active, "psi")
        if q is None:
            continue
        again = [solve_box_lcp(D[k], C[k] @ T[k] @ s + c_ext[k], lo[k], hi[k]) for s in (x, -x)]
        if not any(np.array_equal(a.active, res.active) for a in again):
            continue
        np.testing.assert_allclose(r.psi_max[k], q, rtol=1e-12)
        checked += 1
    assert checked >= 3


def test_external_wrench_searches_the_whole_ellipsoid():
    """With a wrench on the object lambda is not homogeneous: Psi may peak inside the ellipsoid."""
    rng = np.random.default_rng(10)
    args = arrays(snake_task(3), rng.uniform(-135, 135, (3, 3)), f_obj=[0.3, -0.6, 0.05])
    r = piecewise_maxima(*args)
    check_result(args, r)
    psi_d, omega_d = dense(args, 4000, rng, ball=True)
    assert np.all(r.psi_max >= psi_d * (1 - 1e-12)) and np.all(r.omega_max >= omega_d * (1 - 1e-12))
    assert np.all(r.psi_max_upper >= psi_d) and np.all(r.omega_max_upper >= omega_d)


@pytest.mark.parametrize("which", [0, 1])
def test_cell_bounds_hold_at_every_point_of_the_cell(which):
    """The certified bound of a cell (Lipschitz, per-pattern Lagrangian) is above f at samples in it."""
    rng = np.random.default_rng(11 + which)
    args = arrays(snake_task(3), rng.uniform(-135, 135, (4, 3)))
    prob = pw.Region(MaximaProblem(*args), "exact")
    K, m = prob.K, prob.m
    for radius in (0.3, 0.05, 0.005):
        C = 100
        k = np.repeat(np.arange(K), C)
        xc = rng.normal(size=(K * C, m))
        xc /= np.linalg.norm(xc, axis=1, keepdims=True)
        if which == 1:
            xc *= rng.uniform(size=(K * C, 1)) ** (1 / m)
        f, lam, act = prob.evaluate(which, k, xc)

        class Cells:
            pass

        cells = Cells()
        cells.k = k
        cells.radii = lambda: np.full(K * C, radius)
        ub = pw._cell_bounds(prob, which, cells, xc, f, lam, act, np.full(K, -np.inf))
        y = rng.normal(size=(K * C, 30, m))
        y *= radius * rng.uniform(size=(K * C, 30, 1)) ** (1 / m) / np.linalg.norm(y, axis=2, keepdims=True)
        X = xc[:, None] + y
        X /= np.maximum(np.linalg.norm(X, axis=2, keepdims=True), 1.0)     # into the ball, still in the cell
        fx = prob.evaluate(which, np.repeat(k, 30), X.reshape(-1, m))[0].reshape(K * C, 30)
        assert np.all(fx.max(axis=1) <= ub)


def test_bad_input_names_the_argument():
    rng = np.random.default_rng(12)
    args = arrays(reyes_task(), rng.uniform(-135, 135, (2, 2)))
    bad = list(args)
    bad[7] = args[7][:, :1]
    with pytest.raises(InputError, match="W"):
        piecewise_maxima(*bad)
    bad = list(args)
    bad[3], bad[4] = args[4], args[3]
    with pytest.raises(InputError, match="lo"):
        piecewise_maxima(*bad)
    with pytest.raises(InputError, match="max_evaluations"):
        piecewise_maxima(*args, max_evaluations=0)


@pytest.mark.parametrize("budget", [1, 300])
@pytest.mark.parametrize("f_obj", [None, [0.3, -0.6, 0.05]])
def test_certificate_holds_when_the_budget_ends(budget, f_obj):
    """A search stopped by its budget reports the bounds of every cell it left open. Without an
    external wrench Omega is exact whatever the budget (rank one, one box LCP); with a wrench off
    the contact normal it is searched by branch and bound too."""
    rng = np.random.default_rng(13)
    args = arrays(snake_task(4), rng.uniform(-135, 135, (4, 4)), f_obj=f_obj)
    r = piecewise_maxima(*args, max_evaluations=budget)
    check_result(args, r)
    psi_d, omega_d = dense(args, 3000, rng, ball=True)
    assert np.all(r.psi_max_upper >= psi_d) and np.all(r.omega_max_upper >= omega_d)
    gap = np.stack([r.psi_max_upper / r.psi_max, r.omega_max_upper / r.omega_max], axis=1) - 1
    np.testing.assert_array_equal(pw.certified(r, 1e-6), gap <= (1 + 1e-6) * (1 + 2 * pw.BOUND_SAFETY) - 1)
    if budget == 1:
        assert not pw.certified(r, 1e-6)[:, 0].any()
        assert pw.certified(r, 1e-6)[:, 1].all() == (f_obj is None)


@pytest.mark.parametrize("only", ["psi", "omega"])
def test_one_metric_searches_it_as_both_do(only):
    """The two searches are independent: one metric alone gives the same bits as the search of
    both (value, torque, bound, convergence), the other metric is NaN, and fewer box LCPs."""
    rng = np.random.default_rng(14)
    args = arrays(snake_task(3), rng.uniform(-135, 135, (4, 3)))
    both = piecewise_maxima(*args)
    one = piecewise_maxima(*args, metrics=(only,))
    other = {"psi": "omega", "omega": "psi"}[only]
    for name in (f"{only}_max", f"tau_{only}_max", f"{only}_max_upper"):
        np.testing.assert_array_equal(getattr(one, name), getattr(both, name))
    for name in (f"{other}_max", f"tau_{other}_max", f"{other}_max_upper"):
        assert np.all(np.isnan(getattr(one, name)))
    col = pw.METRICS.index(only)
    np.testing.assert_array_equal(pw.certified(one, 1e-6)[:, col], pw.certified(both, 1e-6)[:, col])
    assert not pw.certified(one, 1e-6)[:, 1 - col].any()
    assert np.all(one.evaluations < both.evaluations)


@pytest.mark.parametrize("bad", [(), ("psi", "psi"), ("lambda",), "omega,", 3])
def test_bad_metrics_are_named(bad):
    args = arrays(reyes_task(), np.array([[-135.0, -135.0]]))
    with pytest.raises(InputError, match="metrics must name one or both of"):
        piecewise_maxima(*args, metrics=bad)


def test_one_metric_of_maxima_gives_strict_json():
    """``maxima(..., metrics=("omega",))`` of one configuration: ``to_dict`` has no NaN (the Psi
    value, bound and torque are None), the Omega ones those of the search of both."""
    import json

    from frictionwrench.metrics import maxima

    rng = np.random.default_rng(15)
    task = snake_task(3)
    q = np.concatenate([np.zeros(3), np.radians(rng.uniform(-135, 135, 3))])
    system = ContactSystem.assemble(task, q, 2)
    both = maxima(system, method="piecewise").to_dict()
    one = json.loads(json.dumps(maxima(system, method="piecewise", metrics=("omega",)).to_dict(), allow_nan=False))
    assert one["psi_max"] is None and one["psi_max_upper"] is None and one["tau_psi_max"] == [None] * 3
    for key in ("omega_max", "omega_max_upper", "tau_omega_max"):
        assert one[key] == both[key]


def test_metrics_given_as_text():
    assert pw.check_metrics("omega") == ("omega",)
    assert pw.check_metrics(" psi, omega ") == ("psi", "omega")    # as typed after --metrics
    assert pw.check_metrics(["omega", "psi"]) == ("omega", "psi")
