"""Reachable sets: the core's maxima, sampled torques, independent LPs, pycapacity, degenerate cases."""

import numpy as np
import pytest
from scipy.optimize import linprog

from frictionwrench import ContactSystem, InputError, PushingTask, RigidObject, maxima, solve_contact
from frictionwrench.wrenchsets import compute_ellipsoid, compute_static_polytope, compute_torque_polytope
from frictionwrench.wrenchsets.maps import linear_patterns, output_map, output_metric
from helpers import random_q, random_snake, random_task, reyes_task

FIG1 = np.radians([-135, -135])


def fig1_system(scenario, mu=0.1):
    task = reyes_task(mu=mu)
    return ContactSystem.assemble(task, task.snake.configuration(FIG1), scenario)


def random_systems(seed, scenario, count, links=(3, 4, 5), **kw):
    rng = np.random.default_rng(seed)
    for k in range(count):
        task = random_task(rng, links[k % len(links)], **kw)
        yield rng, ContactSystem.assemble(task, random_q(rng, task.snake), scenario)


def outputs(system, lam, map):
    Y, y0 = output_map(system, map)
    return lam @ Y.T + y0


# -- ellipsoids ------------------------------------------------------------------------------
@pytest.mark.parametrize("scenario", [1, 3])
def test_ellipsoid_maxima_are_the_cores_psi_and_omega(scenario):
    systems = [fig1_system(scenario)] + [s for _, s in random_systems(40 + scenario, scenario, 12)]
    for s in systems:
        m = maxima(s, method="eigen")
        patterns = linear_patterns(s)
        psi = max(compute_ellipsoid(s, "lambda", p).max_norm2(s.D) for p in patterns)
        assert psi == pytest.approx(m.psi_max, rel=1e-9)
        for map in ("object-wrench", "object-acceleration"):
            E = compute_ellipsoid(s, map, "active")
            assert E.max_norm2(output_metric(s, map)) == pytest.approx(m.omega_max, rel=1e-9)


def test_ellipsoid_is_the_image_of_the_torque_ellipsoid():
    """Torques on the boundary of tau^T W tau <= 1 where the contact pushes (scenario 3 box LCP):
    their outputs lie on the ellipsoid, and their largest d . y approaches its support function."""
    for _, s in random_systems(7, 3, 6, links=(3,)):
        L = np.linalg.cholesky(s.W)
        ang = np.linspace(0, 2 * np.pi, 4001)
        tau = np.linalg.solve(L.T, np.stack([np.cos(ang), np.sin(ang)]))   # tau^T W tau = 1
        sol = solve_contact(s, tau.T)
        active = sol.lam[:, 0] > 0
        for map in ("lambda", "object-wrench"):
            E = compute_ellipsoid(s, map, "active")
            y = outputs(s, sol.lam[active], map)
            assert E.contains(y, tol=1e-9).all()
            if map == "lambda":   # injective: the boundary maps onto the boundary
                assert not E.contains(1.01 * y).any()
            # d with d . y maximal on the reached (lambda_c >= 0) half: the support is attained there
            d = y[np.argmax(np.linalg.norm(y, axis=1))]
            assert np.max(y @ d) == pytest.approx(E.support(d), rel=1e-6)


def test_object_wrench_of_one_normal_contact_is_a_segment():
    s = fig1_system(3)
    E = compute_ellipsoid(s, "object-wrench")
    assert E.dimension == 1 and E.volume == 0.0 and "1-dimensional" in E.note
    np.testing.assert_allclose(np.abs(E.axes[:, 0] @ s.G[:, 0]) / np.linalg.norm(s.G[:, 0]), 1.0, rtol=1e-12)
    assert compute_ellipsoid(s, "lambda", "separated").contains(np.zeros(3))   # separated: lambda_c = 0
    with pytest.raises(InputError, match="bounded"):
        compute_ellipsoid(fig1_system(2), "lambda")
    assert compute_ellipsoid(fig1_system(2, mu=0.0), "object-wrench").semi_axes[0] == pytest.approx(
        compute_ellipsoid(fig1_system(1), "object-wrench").semi_axes[0], rel=1e-12)


# -- torque-limit polytopes --------------------------------------------------------------------
def box_samples(rng, lo, hi, count):
    corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(len(lo), -1).T
    return np.vstack([corners, rng.uniform(lo, hi, (count, len(lo)))])


def check_torque_set(system, rng, lo, hi, map, count=400):
    T = compute_torque_polytope(system, tau_max=hi, tau_min=lo, map=map)
    tau = box_samples(rng, lo, hi, count)
    y = outputs(system, solve_contact(system, tau).lam, map) if map != "object-acceleration" else \
        solve_contact(system, tau).a_obj
    assert T.union.contains(y, tol=1e-8).all() and T.hull.contains(y, tol=1e-8).all()
    # every vertex of the hull is produced by a torque in the box
    tau_v = T.attaining_torques()
    assert np.all(tau_v >= lo - 1e-12) and np.all(tau_v <= hi + 1e-12)
    sol = solve_contact(system, tau_v)
    y_v = outputs(system, sol.lam, map) if map != "object-acceleration" else sol.a_obj
    np.testing.assert_allclose(y_v, T.hull.vertices, atol=1e-9 * (1 + np.abs(T.hull.vertices).max()))
    return T


def test_scenario_2_set_is_the_union_of_the_patterns_that_occur():
    rng = np.random.default_rng(12)
    T = check_torque_set(fig1_system(2), rng, -np.full(2, 0.3), np.full(2, 0.3), "lambda")
    assert any("slide" in lab for lab in T.union.labels) and T.zonotope is None
    assert T.hull.dimension == 3 and T.hull.volume > 0
    for (_, s), map in zip(random_systems(13, 2, 6, links=(3, 4), mu=0.2),
                           ["lambda", "object-wrench", "object-acceleration"] * 2):
        n_a = s.C.shape[1]
        check_torque_set(s, rng, -rng.uniform(0.1, 1.0, n_a), rng.uniform(0.1, 1.0, n_a), map, count=200)


@pytest.mark.parametrize("scenario", [1, 3])
def test_linear_scenarios_two_patterns_and_the_zonotope(scenario):
    rng = np.random.default_rng(20 + scenario)
    for _, s in random_systems(21 + scenario, scenario, 5):
        n_a = s.C.shape[1]
        lo, hi = -rng.uniform(0.1, 1.0, n_a), rng.uniform(0.1, 1.0, n_a)
        T = check_torque_set(s, rng, lo, hi, "lambda", count=200)
        assert len(T.union.pieces) <= 2
        # zonotope support function in closed form: h(d) = d.K m + sum_j |d.K_j| r_j
        K = np.linalg.solve(s.D, -s.C)
        d = rng.normal(size=(20, s.n_rows))
        m, r = (hi + lo) / 2, (hi - lo) / 2
        np.testing.assert_allclose(T.zonotope.support(d), d @ K @ m + np.abs(d @ K) @ r, rtol=1e-10, atol=1e-12)
        active = [p for p, lab in zip(T.union.pieces, T.union.labels) if lab.startswith("contact active")]
        assert all(T.zonotope.contains(p.vertices).all() for p in active)


def test_torque_limits_are_checked():
    s = fig1_system(3)
    with pytest.raises(InputError, match="tau_min must be < tau_max"):
        compute_torque_polytope(s, tau_max=[0.1, 0.1], tau_min=[0.2, -0.1])
    with pytest.raises(InputError, match="tau_max must have 2 values"):
        compute_torque_polytope(s, tau_max=[0.1, 0.1, 0.1])
    with pytest.raises(TypeError):
        compute_torque_polytope(s, 0.1)           # limits are keyword-only
    with pytest.raises(InputError, match="map must be one of"):
        compute_torque_polytope(s, tau_max=0.1, map="force")


# -- static force polytope ---------------------------------------------------------------------
def static_support_lp(system, lo, hi, d):
    """max d . G lambda over B tau = J_s^T lambda, bounds: an LP in (tau, lambda), HiGHS."""
    n_a = system.C.shape[1]
    c = -np.concatenate([np.zeros(n_a), system.G.T @ d])
    bounds = list(zip(lo, hi)) + [(None if np.isinf(a) else a, None if np.isinf(b) else b)
                                  for a, b in zip(system.lo, system.hi)]
    res = linprog(c, A_eq=np.hstack([system.B, -system.J_s.T]), b_eq=np.zeros(system.B.shape[0]),
                  bounds=bounds, method="highs")
    assert res.status == 0, res.message
    return -res.fun


def test_static_support_functions_match_linear_programs():
    rng = np.random.default_rng(30)
    for _, s in random_systems(31, 2, 6, links=(5, 6), mu=0.3):
        n_a = s.C.shape[1]
        lo, hi = -rng.uniform(0.1, 1, n_a), rng.uniform(0.1, 1, n_a)
        P = compute_static_polytope(s, tau_max=hi, tau_min=lo)
        assert P.dimension >= 1
        for d in rng.normal(size=(15, 3)):
            assert P.support(d) == pytest.approx(static_support_lp(s, lo, hi, d), rel=1e-7, abs=1e-10)


def test_static_set_grows_with_mu_and_is_zero_without_friction():
    rng = np.random.default_rng(33)
    for k in range(5):
        task = random_task(rng, 5 + k % 2)
        q = random_q(rng, task.snake)
        sets = [compute_static_polytope(ContactSystem.assemble(task, q, 2, mu=mu), tau_max=0.5)
                for mu in (0.0, 0.05, 0.2, 1.0)]
        assert sets[0].dimension == 0 and np.abs(sets[0].vertices).max() < 1e-12      # mu_s = 0: {0}
        assert sets[1].dimension >= 1
        for small, big in zip(sets, sets[1:]):
            assert big.contains(small.vertices, tol=1e-9).all()
            assert big.support(np.eye(3)[1]) >= small.support(np.eye(3)[1]) - 1e-12
        assert compute_static_polytope(ContactSystem.assemble(task, q, 1), tau_max=0.5).dimension == 0


def test_two_joint_static_set_needs_concurrent_lines_of_action():
    """A free planar body held by three forces of fixed lines (contact normal, two wheels) is in
    equilibrium only if the lines meet: in Fig. 1's symmetric configuration they do, nearby not."""
    s = fig1_system(2)
    theta = s.task.snake.link_angles(s.q)
    pts = [s.task.snake.point_position(s.q, 0, 0.075)] + [s.task.snake.com_positions(s.q)[k] for k in (1, 2)]
    dirs = [np.array([-np.sin(t), np.cos(t)]) for t in theta]
    # intersection of the contact line with each wheel's line
    meet = [np.linalg.solve(np.column_stack([dirs[0], -dirs[k]]), pts[k] - pts[0])[0] for k in (1, 2)]
    assert meet[0] == pytest.approx(meet[1], abs=1e-12)
    P = compute_static_polytope(s, tau_max=0.05)
    assert P.dimension == 1 and P.support(s.G[:, 0]) > 0.1
    task = s.task
    off = ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -125])), 2)
    assert compute_static_polytope(off, tau_max=0.05).dimension == 0


def arm_system(rng, n_links):
    """A welded-base planar arm with a bilateral point contact at the last link's tip (no wheels)."""
    snake = random_snake(rng, n_links)
    task = PushingTask(snake, RigidObject(10.0, 0.1), n_links - 1, float(snake.lengths[-1]),
                       welded_base=True, contact_type="point")
    return ContactSystem.assemble(task, random_q(rng, snake), 1)


@pytest.mark.filterwarnings("ignore:Importing from numpy.matlib:PendingDeprecationWarning")  # inside pycapacity
def test_static_polytope_of_an_arm_matches_pycapacity():
    from pycapacity.robot import force_polytope
    rng = np.random.default_rng(50)
    for n_links in (3, 3, 4, 5, 6, 8):
        s = arm_system(rng, n_links)
        n_a = n_links - 1
        t_max, t_min = rng.uniform(0.5, 3, n_a), -rng.uniform(0.5, 3, n_a)
        P = compute_static_polytope(s, tau_max=t_max, tau_min=t_min, map="lambda")
        # pycapacity rounds its vertex torques to 7 decimals (vertex_enumeration_vepoli2); the set
        # scales with the limits, so pass them x 1e4 and scale back to compare at 1e-9 (N); unscaled,
        # the agreement is that rounding
        for scale, rtol in ((1e4, 0.0), (1.0, 1e-7)):
            V = np.asarray(force_polytope(s.J_s, scale * t_max, scale * t_min).vertices).T / scale
            dist = np.linalg.norm(P.vertices[:, None] - V[None], axis=-1)
            atol = 1e-9 + rtol * np.abs(V).max()
            assert len(V) == len(P.vertices)
            assert dist.min(axis=1).max() < atol and dist.min(axis=0).max() < atol
        # the object wrench is G f, with the moment of f about the object's COM
        W = compute_static_polytope(s, tau_max=t_max, tau_min=t_min)
        assert W.dimension == 2 and W.contains(P.vertices @ s.G.T).all()


def test_static_set_errors():
    s = fig1_system(2)
    with pytest.raises(InputError, match="immovable"):
        compute_static_polytope(s, tau_max=0.1, map="object-acceleration")
    rng = np.random.default_rng(2)
    arm = arm_system(rng, 3)
    stretched = ContactSystem.assemble(arm.task, arm.task.snake.configuration([0.0, 0.0]), 1)
    with pytest.raises(InputError, match="unbounded"):       # a stretched arm holds any pull along itself
        compute_static_polytope(stretched, tau_max=1.0)


def test_sets_do_not_depend_on_the_world_frame():
    """docs/model.md section 6: moving and rotating the base pose (the world frame) leaves the lambda
    sets unchanged and rotates the force part of the object-wrench sets."""
    rng = np.random.default_rng(60)
    for _ in range(3):
        task = random_task(rng, 4, mu=0.2)
        q = random_q(rng, task.snake)
        alpha = rng.uniform(-np.pi, np.pi)
        c, s_ = np.cos(alpha), np.sin(alpha)
        R2 = np.array([[c, -s_], [s_, c]])
        q2 = q.copy()
        q2[:2] = R2 @ q[:2] + rng.normal(size=2)
        q2[2] += alpha
        R = np.eye(3)
        R[:2, :2] = R2
        # two polytopes are equal when each contains the other's vertices (a vertex list alone is not
        # robust: a point on an edge of the hull may be listed as a vertex or not, by round-off)
        same = lambda P, Q, R=np.eye(3): (np.all(P.contains(Q.vertices @ R, tol=1e-9))  # noqa: E731
                                          and np.all(Q.contains(P.vertices @ R.T, tol=1e-9)))
        for scenario in (2, 3):
            a, b = ContactSystem.assemble(task, q, scenario), ContactSystem.assemble(task, q2, scenario)
            Ta = compute_torque_polytope(a, tau_max=0.4, map="lambda")
            Tb = compute_torque_polytope(b, tau_max=0.4, map="lambda")
            assert sorted(Ta.union.labels) == sorted(Tb.union.labels)
            assert same(Ta.hull, Tb.hull, np.eye(a.n_rows))
            Wa, Wb = (compute_torque_polytope(s, tau_max=0.4).hull for s in (a, b))
            assert same(Wa, Wb, R)      # Wb = R Wa
        Ea, Eb = (compute_ellipsoid(ContactSystem.assemble(task, x, 3), "object-wrench") for x in (q, q2))
        np.testing.assert_allclose(R @ Ea.shape @ R.T, Eb.shape, atol=1e-12)
