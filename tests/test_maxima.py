"""maxima(system, method=None): the methods against each other, closed forms and direct solves; the
method choice; a batch against its single systems."""

import numpy as np
import pytest

from frictionwrench import ContactSystem, InputError, maxima, solve_box_lcp, solve_contact
from frictionwrench.metrics import choose_method
from helpers import random_q, random_task, reyes_task

SMALL = {"n_directions": 60, "n_radii": 3}


def ring(system, n=720):
    """Torques on the boundary of the ellipsoid tau^T W tau = 1 (2 joints)."""
    L = np.linalg.cholesky(system.W)
    ang = 2 * np.pi * np.arange(n) / n
    return np.linalg.solve(L.T, np.stack([np.cos(ang), np.sin(ang)])).T


def in_ellipsoid(rng, system, count):
    n_a = system.n_joints
    x = rng.normal(size=(count, n_a))
    x *= (rng.random((count, 1)) ** (1 / n_a)) / np.linalg.norm(x, axis=1, keepdims=True)
    return np.linalg.solve(np.linalg.cholesky(system.W).T, x.T).T


def homogeneous_task(rng, n_links, kind):
    """Tasks where lambda is homogeneous in tau in scenarios 1 and 3: the paper's, a point contact, a welded base."""
    if kind == "normal":
        return random_task(rng, n_links)
    base = random_task(rng, n_links, contact_link=n_links - 1)
    return base.with_(contact_type="point" if kind == "point" else "normal", welded_base=kind == "welded",
                      wheel_links=None, wheel_positions=None)


@pytest.mark.parametrize("kind", ["normal", "point", "welded"])
@pytest.mark.parametrize("scenario", [1, 3])
@pytest.mark.parametrize("n_links", [2, 3, 4, 5, 6])
def test_eigen_maxima_are_attained_not_exceeded_and_found_by_sampling(scenario, n_links, kind):
    """1 to 5 joints: the two methods agree, the maxima are attained and bound random torques."""
    rng = np.random.default_rng(100 * scenario + 10 * n_links + len(kind))
    for _ in range(2):
        task = homogeneous_task(rng, n_links, kind)
        s = ContactSystem.assemble(task, random_q(rng, task.snake), scenario)
        m = maxima(s)
        assert m.method == "eigen" == choose_method(s)
        for key, tau in (("psi", m.tau_psi_max), ("omega", m.tau_omega_max)):
            assert tau @ s.W @ tau == pytest.approx(1.0, rel=1e-12)
            sol = solve_contact(s, tau)
            value = sol.lambda_norm2 if key == "psi" else sol.a_obj_norm2
            assert value == pytest.approx(m.psi_max if key == "psi" else m.omega_max, rel=1e-10, abs=1e-15)
        # random torques in the ellipsoid never exceed the maxima
        sol = solve_contact(s, in_ellipsoid(rng, s, 500))
        assert np.all(sol.lambda_norm2 <= m.psi_max * (1 + 1e-12))
        assert np.all(sol.a_obj_norm2 <= m.omega_max * (1 + 1e-12))
        # the other method finds the same maxima in these piecewise-linear scenarios
        sm = maxima(s, method="sampled")
        assert sm.method == "sampled"
        assert sm.psi_max == pytest.approx(m.psi_max, rel=1e-8)
        assert sm.omega_max == pytest.approx(m.omega_max, rel=1e-8)


def test_scenario_1_maxima_equal_the_closed_form():
    """Scenario 1: lambda_c = max(0, -C_0 tau) / D_00, so Psi_max = C_0 W^-1 C_0^T / D_00 (Cauchy-Schwarz)
    and Omega_max = Psi_max * G_0^T I_obj^-1 G_0 / D_00; on a batch."""
    rng = np.random.default_rng(3)
    task = random_task(rng, 5)
    b = ContactSystem.assemble(task, np.stack([random_q(rng, task.snake) for _ in range(20)]), 1)
    m = maxima(b)
    assert m.method == "eigen" and len(m) == 20
    c0, d00, g0 = b.C[:, 0], b.D[:, 0, 0], b.G[:, :, 0]
    psi = np.einsum("ka,ka->k", c0, np.linalg.solve(b.W, c0[..., None])[..., 0]) / d00
    np.testing.assert_allclose(m.psi_max, psi, rtol=1e-12)
    np.testing.assert_allclose(m.omega_max, psi * np.einsum("kr,rt,kt->k", g0, np.linalg.inv(b.I_obj), g0) / d00,
                               rtol=1e-12)


def test_point_contact_maxima_bound_a_dense_ring():
    """A bilateral point contact has no separated pattern: one linear map, the eigenvalue is the maximum."""
    rng = np.random.default_rng(21)
    for scenario in (1, 3):
        task = homogeneous_task(rng, 3, "point")
        b = ContactSystem.assemble(task, np.stack([random_q(rng, task.snake) for _ in range(4)]), scenario)
        m = maxima(b)
        for k in range(len(b)):
            sol = solve_contact(b[k], ring(b[k], 2000))
            assert sol.lambda_norm2.max() <= m.psi_max[k] * (1 + 1e-12)
            assert sol.lambda_norm2.max() >= m.psi_max[k] * (1 - 1e-4)


@pytest.mark.parametrize("method, options", [("eigen", {}), ("sampled", SMALL)])
def test_a_batch_gives_the_maxima_of_its_systems(method, options):
    rng = np.random.default_rng(5 if method == "eigen" else 6)
    scenarios = (3, 2) if method == "sampled" else (3,)      # eigen does not apply to scenario 2
    for kind, scenario in ((k, s) for k in ("normal", "point", "welded") for s in scenarios):
        task = homogeneous_task(rng, 4, kind)
        b = ContactSystem.assemble(task, np.stack([random_q(rng, task.snake) for _ in range(3)]), scenario)
        mb = maxima(b, method, **options)
        assert mb.method == method and len(mb) == 3
        for k in range(3):
            mk = maxima(b[k], method, **options)
            assert mk.psi_max == pytest.approx(mb.psi_max[k], rel=1e-12)
            assert mk.omega_max == pytest.approx(mb.omega_max[k], rel=1e-12)
            np.testing.assert_allclose(mb[k].tau_psi_max, mk.tau_psi_max, rtol=1e-9, atol=1e-12)


def test_a_stack_of_friction_coefficients_gives_each_ones_maxima():
    """One configuration at several friction coefficients (as the friction continuation does)."""
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    systems = [ContactSystem.assemble(task, q, 2, mu=m) for m in (0.0, 0.05, 0.3)]
    stack = ContactSystem.stack(systems)
    assert choose_method(stack) == "piecewise" and choose_method(systems[0]) == "eigen"
    stacked = maxima(stack, "sampled", **SMALL)
    for k, s in enumerate(systems):
        assert stacked.psi_max[k] == pytest.approx(maxima(s, "sampled", **SMALL).psi_max, rel=1e-13)
    pw = maxima(stack)
    for k, s in enumerate(systems):
        assert pw.psi_max[k] == pytest.approx(maxima(s, "piecewise").psi_max, rel=1e-13)
        assert pw.psi_max[k] >= stacked.psi_max[k] * (1 - 1e-9) and pw.psi_max_upper[k] >= pw.psi_max[k]
    # mu = 0 is scenario 1, exactly (eigen) and by sampling (in the stack)
    s1 = maxima(ContactSystem.assemble(task, q, 1))
    assert maxima(systems[0]).psi_max == pytest.approx(s1.psi_max, rel=1e-14)
    assert stacked.psi_max[0] == pytest.approx(s1.psi_max, rel=1e-8)
    with pytest.raises(InputError, match="finite nonzero bounds"):
        maxima(stack, method="eigen")


def test_the_method_choice():
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    assert choose_method(ContactSystem.assemble(task, q, 2)) == "piecewise"
    assert choose_method(ContactSystem.assemble(task, q, 2, mu=0.0)) == "eigen"
    pushed = task.with_(external_wrench=(0.5, 0.0, 0.0))
    for scenario in (1, 3):      # an external wrench: lambda is affine in tau, not homogeneous
        s = ContactSystem.assemble(pushed, q, scenario)
        assert choose_method(s) == "piecewise"
        with pytest.raises(InputError, match="external wrench"):
            maxima(s, method="eigen")
    s = ContactSystem.assemble(task, q, 1)
    with pytest.raises(InputError, match="method must be None or one of"):
        maxima(s, method="exact")
    with pytest.raises(InputError, match="no options"):
        maxima(s, method="eigen", n_radii=3)
    with pytest.raises(InputError, match=r"unknown option\(s\) \['radii'\]"):
        maxima(s, radii=3)
    with pytest.raises(InputError, match="n_radii .* integer >= 1"):
        maxima(s, method="sampled", n_radii=0)
    with pytest.raises(InputError, match="must be a ContactSystem"):
        maxima([s])
    # options with method=None: those of the method chosen, ignored where "eigen" is chosen
    assert maxima(s, n_radii=3).method == "eigen"
    s2 = ContactSystem.assemble(task, q, 2)
    with pytest.raises(InputError, match=r"unknown option\(s\) \['n_radii'\] of maxima's method 'piecewise'"):
        maxima(s2, n_radii=3)
    with pytest.raises(InputError, match="rtol .* in \\(0, 1\\)"):
        maxima(s2, rtol=2.0)


def test_external_wrench_maxima_are_attained_and_beat_a_dense_grid():
    """With an external wrench on the object (any scenario) the sampled method is used; its maxima are
    attained and not below a dense grid of the ellipse."""
    task = reyes_task().with_(external_wrench=(0.3, -0.2, 0.01))
    q = task.snake.configuration(np.radians([40, -70]))
    for scenario in (1, 3):
        s = ContactSystem.assemble(task, q, scenario)
        m = maxima(s)
        assert m.method == "piecewise"
        assert solve_contact(s, m.tau_psi_max).lambda_norm2 == pytest.approx(m.psi_max, rel=1e-12)
        dense = np.concatenate([r * ring(s, 1440) for r in np.linspace(0.025, 1, 40)])
        sol = solve_contact(s, dense)
        assert m.psi_max >= sol.lambda_norm2.max() * (1 - 1e-9)
        assert m.omega_max >= sol.a_obj_norm2.max() * (1 - 1e-9)


def test_scenario_2_maxima_limits():
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    m1 = maxima(ContactSystem.assemble(task, q, 1))
    m0 = maxima(ContactSystem.assemble(task, q, 2, mu=0.0))
    assert m0.method == "eigen" and m0.psi_max == pytest.approx(m1.psi_max, rel=1e-14)
    m3 = maxima(ContactSystem.assemble(task, q, 3))
    big = maxima(ContactSystem.assemble(task, q, 2, mu=1e3))
    assert big.method == "piecewise"       # the wheels never bind: exactly scenario 3 (the shortcut)
    assert big.psi_max == m3.psi_max and big.psi_max_upper == big.psi_max
    assert big.omega_max == pytest.approx(m3.omega_max, rel=1e-9)


@pytest.mark.parametrize("joints", [(-135, -135), (90, -45), (15, 125), (-95, 5), (45, 45)])
def test_scenario_2_maxima_beat_a_dense_grid_and_are_attained(joints):
    task = reyes_task()
    q = task.snake.configuration(np.radians(joints))
    s = ContactSystem.assemble(task, q, 2)
    m = maxima(s)
    assert m.method == "piecewise"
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


def test_case_study_fig1_values():
    """Fig. 1(d)-(e): colour bars reach about 0.5-0.6 / 0.9 (||lambda||^2) and 0.007 / 0.008 (||a_obj||^2)."""
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    m = {s: maxima(ContactSystem.assemble(task, q, s)) for s in (1, 2, 3)}
    assert 0.5 < m[1].psi_max < 0.65 and 0.85 < m[3].psi_max < 1.05
    assert 0.006 < m[1].omega_max < 0.0075 and 0.0075 < m[3].omega_max < 0.009
    assert m[1].psi_max < m[2].psi_max <= m[3].psi_max * (1 + 1e-12)


class _Stub:
    """A stand-in for the maxima search's stack: both metrics ``f(x)`` for points ``x`` (K, S, n_a)
    of the unit ball, counting the evaluations."""

    def __init__(self, f):
        self.f, self.evaluations = f, 0

    def evaluate(self, x):
        self.evaluations += x.shape[0] * x.shape[1]
        return self.f(x), self.f(x)

    def take(self, rows):
        return self


def test_compass_search_on_the_sphere_halves_its_step_rather_than_creep():
    """From a start on the circle 0.5 deg off the maximizer, the only improving move of the step 2 deg is
    the nearly radial diagonal one, whose projection creeps towards 45 deg by ever smaller gains; it is
    not tried, so the step halves down to ``min_step`` (25 halvings) and the maximum is found."""
    import sys

    mx = sys.modules["frictionwrench.metrics.sampled"]
    stack = _Stub(lambda x: (x[..., 0] + x[..., 1]) / np.sqrt(2))    # largest (1) at (1, 1) / sqrt(2)
    a = np.radians(45.5)
    x0 = np.array([[[np.cos(a), np.sin(a)]]])
    x, f = mx._refine(stack, 0, x0, stack.evaluate(x0)[0], np.radians(2.0), min_step=1e-9, max_iter=400)
    assert f[0, 0] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(x[0, 0], [np.sqrt(0.5)] * 2, atol=1e-6)
    assert stack.evaluations <= 8 * 60        # rounds of 8 moves: 25 halvings and the moves between


@pytest.mark.parametrize("depth", [0.0, 1e-11, 1e-8, 1e-5])
@pytest.mark.parametrize("n_a", [2, 3, 4])
def test_compass_search_in_the_ball_moves_along_the_sphere_near_an_axis(n_a, depth):
    """From a point of the sphere (or ``depth`` inside it) 20 deg from the first axis towards the
    second, the maximizer 10 deg from it: the axis moves either leave the ball (projected back,
    moving the point by less than half the step) or lose radius, so only moves along the sphere
    (and onto it) reach the maximum."""
    import sys

    mx = sys.modules["frictionwrench.metrics.sampled"]
    a, b = np.radians(10.0), np.radians(20.0)
    v, x0 = np.zeros(n_a), np.zeros((1, 1, n_a))
    v[:2], x0[0, 0, :2] = [np.cos(a), np.sin(a)], [(1 - depth) * np.cos(b), (1 - depth) * np.sin(b)]
    stack = _Stub(lambda x: x @ v)               # largest (|v| = 1) on the sphere at v
    x, f = mx._refine(stack, 0, x0, stack.evaluate(x0)[0], 600 ** (-1 / 2), min_step=1e-10, max_iter=400)
    assert f[0, 0] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(x[0, 0], v, atol=1e-6)


def test_two_joint_candidates_near_the_circle_are_its_two_tangents():
    """For 2 joints the parts along the circle of the 8 compass directions are the tangents +-t (or 0):
    near the circle the search tries those two (4 candidates where every start is near it, else the
    rest are ``x`` itself, never taken: the same candidates whatever the other starts), and from a start
    farther inside, the 8 directions."""
    import sys

    mx = sys.modules["frictionwrench.metrics.sampled"]
    E = np.vstack([np.eye(2), -np.eye(2), np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) / np.sqrt(2)])
    a = np.random.default_rng(3).uniform(0, 2 * np.pi, 5)
    x = np.stack([np.cos(a), np.sin(a)], axis=-1)[None] * np.array([1.0, 1 - 1e-4, 1.0, 1 - 1e-14, 1.0])[None, :, None]
    h = np.full((1, 5), 1e-3)
    live = np.ones((1, 5), dtype=bool)
    near, exempt_near = mx._ball_candidates(x, E, h, live)
    assert near.shape == (1, 5, 4, 2)
    u = x / np.linalg.norm(x, axis=-1, keepdims=True)
    for p in range(5):                          # the generic rule: each direction's part along the circle
        along = E - (E @ u[0, p])[:, None] * u[0, p]
        along = along / np.linalg.norm(along, axis=1, keepdims=True)
        moves = mx._project_ball(x[0, p] + h[0, p] * along)
        for cand in near[0, p, :2]:
            assert np.min(np.linalg.norm(moves - cand, axis=1)) < 1e-15
        for move in moves:                      # and nothing else, to round-off
            assert np.min(np.linalg.norm(near[0, p, :2] - move, axis=1)) < 1e-15
    far = x.copy()
    far[0, 2] *= 0.5                            # one start far inside: every start gets M + 2 candidates
    mixed, exempt = mx._ball_candidates(far, E, h, live)
    assert mixed.shape == (1, 5, 10, 2)
    np.testing.assert_array_equal(mixed[0, 2, :8], mx._project_ball(far[0, 2] + h[0, 2] * E))
    for p in (0, 1, 3, 4):
        np.testing.assert_array_equal(mixed[0, p, :2], near[0, p, :2])
        np.testing.assert_array_equal(mixed[0, p, 2:8], np.broadcast_to(x[0, p], (6, 2)))
        np.testing.assert_array_equal(mixed[0, p, 8:], near[0, p, 2:])
    np.testing.assert_array_equal(exempt[:, :, -1], exempt_near[:, :, -1])
    assert exempt_near[0].tolist() == [[False] * 3 + [s] for s in (False, True, False, False, False)]


def test_two_joint_compass_search_gives_a_systems_bits_whatever_the_batch():
    """A start near the circle searched alone (4 candidates a round) and beside a system whose start
    lies far inside (every start then gets the 8 directions' 10 slots): the same bits."""
    import sys

    mx = sys.modules["frictionwrench.metrics.sampled"]
    v = np.array([np.cos(0.3), np.sin(0.3)])
    stack = _Stub(lambda x: x @ v + 0.1 * np.sin(7 * x[..., 0]))     # a maximum on the circle
    a = np.array([[[np.cos(0.9), np.sin(0.9)]]])
    both = np.concatenate([a, 0.3 * a[:, :, ::-1]])
    alone = mx._refine(stack, 0, a, stack.evaluate(a)[0], 0.05, min_step=1e-10, max_iter=400)
    batch = mx._refine(stack, 0, both, stack.evaluate(both)[0], 0.05, min_step=1e-10, max_iter=400)
    np.testing.assert_array_equal(batch[0][:1], alone[0])
    np.testing.assert_array_equal(batch[1][:1], alone[1])
    assert np.linalg.norm(alone[0]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("n_a", [1, 2, 3, 4])
def test_compass_search_leaves_the_sphere_inwards(n_a):
    """From a point of the sphere whose maximizer lies inside along its radius (``c = x0 / 2``):
    every move along the sphere loses, so the search needs its inward move."""
    import sys

    mx = sys.modules["frictionwrench.metrics.sampled"]
    x0 = np.random.default_rng(7).normal(size=(1, 1, n_a))
    x0 /= np.linalg.norm(x0)
    c = 0.5 * x0[0, 0]
    stack = _Stub(lambda x: -np.sum((x - c) ** 2, axis=-1))    # largest (0) at c, inside
    x, f = mx._refine(stack, 0, x0, stack.evaluate(x0)[0], 0.05, min_step=1e-10, max_iter=400)
    assert f[0, 0] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(x[0, 0], 0.5 * x0[0, 0], atol=1e-6)


def test_psi_max_one_is_the_snake_held_still_by_its_wheels():
    """4 joints, scenario 3: Psi_max reaches its bound 1 (max ||f||^2 on the torque ellipsoid, eq. 34)
    because four ideal wheels can hold the snake still: at the maximizing torque the contact force is 0
    and nothing accelerates (issue 29 asked whether Psi_max = 1 everywhere is a defect). Two wheels
    (2 joints) cannot, and stay below 1."""
    import frictionwrench as fw

    rng = np.random.default_rng(29)
    four = fw.load_problem("reyes2017_4joint").task
    for joints in rng.uniform(-2.3, 2.3, (5, 4)):
        system = ContactSystem.assemble(four, four.snake.configuration(joints), 3)
        m = maxima(system)
        sol = solve_contact(system, m.tau_psi_max)
        np.testing.assert_allclose([m.psi_max, sol.lambda_norm2, sol.f_norm2], 1.0, rtol=1e-12)
        assert abs(sol.lam[0]) <= 1e-12 * np.abs(sol.lam).max()
        assert np.abs(sol.qdd).max() <= 1e-12 and np.abs(sol.a_obj).max() <= 1e-12
    two = fw.load_problem("reyes2017").task
    for joints in rng.uniform(-2.3, 2.3, (5, 2)):
        assert maxima(ContactSystem.assemble(two, two.snake.configuration(joints), 3)).psi_max < 1 - 1e-3
