"""Exact Omega_max by pattern enumeration (metrics/linear_max.py, metrics/_patterns.py) against an
SOCP per pattern (cvxpy), dense sampling and the branch and bound it replaces."""

import itertools

import cvxpy as cp
import numpy as np
import pytest

from frictionwrench.metrics import linear_max as lm
from frictionwrench.metrics import MaximaProblem
from frictionwrench.metrics import piecewise as pw
from frictionwrench.metrics._patterns import max_linear
from frictionwrench.metrics.piecewise import piecewise_maxima
from frictionwrench.solvers import solve_box_lcp
from helpers import arrays, check_result, cold_dispatch, dense, run_sizes, snake_task


def random_box_lcp(rng, n, m):
    """An SPD ``D``, ``CT``, ``c`` and bounds with a unilateral row, a two-sided one, a free one
    and (for n >= 4) a fixed one."""
    R = rng.normal(size=(n, n))
    D = R @ R.T + 0.3 * np.eye(n)
    CT = rng.normal(size=(n, m))
    c = 0.4 * rng.normal(size=n)
    lo, hi = -rng.uniform(0.1, 1.0, n), rng.uniform(0.1, 1.0, n)
    lo[0], hi[0] = 0.0, np.inf
    if n >= 3:
        lo[2], hi[2] = -np.inf, np.inf
    if n >= 4:
        lo[3] = hi[3] = 0.2
    return D, CT, c, lo, hi


def pattern_maps(D, CT, c, lo, hi):
    """Every pattern of active bounds (``status``: -1 lower, 0 free, 1 upper) and its affine map
    ``lambda = P x + p``, written out here independently of the kernel."""
    n, m = CT.shape
    options = [[-1] if lo[i] == hi[i] else [0] + [-1] * int(np.isfinite(lo[i])) + [1] * int(np.isfinite(hi[i]))
               for i in range(n)]
    for status in itertools.product(*options):
        st = np.array(status)
        F, B = st == 0, st != 0
        beta = np.where(st < 0, lo, np.where(st > 0, hi, 0.0))
        P, p = np.zeros((n, m)), np.where(B, beta, 0.0)
        if F.any():
            P[F] = -np.linalg.solve(D[np.ix_(F, F)], CT[F])
            p[F] = -np.linalg.solve(D[np.ix_(F, F)], c[F] + D[np.ix_(F, B)] @ beta[B])
        yield st, P, p


def socp_reference(D, CT, c, lo, hi, v, s):
    """``max v^T lambda(x) + s`` over the unit ball: the largest of one SOCP per pattern of active
    bounds (its region written out here, independently of the kernel), solved by cvxpy."""
    n, m = CT.shape
    best = -np.inf
    for st, P, p in pattern_maps(D, CT, c, lo, hi):
        x = cp.Variable(m)
        lam, w = P @ x + p, (D @ P + CT) @ x + D @ p + c
        cons = [cp.norm(x) <= 1]
        for i in range(n):
            if st[i] == 0:
                cons += [lam[i] >= lo[i]] * bool(np.isfinite(lo[i])) + [lam[i] <= hi[i]] * bool(np.isfinite(hi[i]))
            elif lo[i] != hi[i]:
                cons.append(w[i] >= 0 if st[i] < 0 else w[i] <= 0)
        prob = cp.Problem(cp.Maximize(v @ lam + s), cons)
        prob.solve(solver=cp.CLARABEL)
        if prob.status == cp.OPTIMAL:
            best = max(best, prob.value)
    return best


def kernel(D, CT, c, lo, hi, v, s):
    K, m = len(D), CT.shape[2]
    value, upper, x = np.full(K, -np.inf), np.empty(K), np.zeros((K, m))
    max_linear(D, CT, c, lo, hi, v, s, 0, K, value, upper, x)
    return value, upper, x


@pytest.mark.parametrize("n,m", [(2, 2), (3, 3), (4, 2), (4, 3)])
def test_kernel_equals_the_largest_pattern_socp(n, m):
    """The kernel's maximum is the largest of the per-pattern SOCPs (interior-point accuracy), is
    attained (the box LCP at its ``x`` gives it to round-off) and its bound is the value itself."""
    rng = np.random.default_rng(100 + 10 * n + m)
    probs = [random_box_lcp(rng, n, m) for _ in range(4)]
    D, CT, c, lo, hi = (np.array(a) for a in zip(*probs))
    v, s = rng.normal(size=(4, n)), 0.2 * rng.normal(size=4)
    value, upper, x = kernel(D, CT, c, lo, hi, v, s)
    for k in range(4):
        ref = socp_reference(D[k], CT[k], c[k], lo[k], hi[k], v[k], s[k])
        assert value[k] == pytest.approx(ref, rel=1e-6, abs=1e-7)
        lam = solve_box_lcp(D[k], c[k] + CT[k] @ x[k], lo[k], hi[k]).lam
        assert v[k] @ lam + s[k] == pytest.approx(value[k], rel=1e-12, abs=1e-12)
        assert np.linalg.norm(x[k]) <= 1 + 1e-12
        assert upper[k] == value[k]


def test_kernel_beats_every_sample():
    rng = np.random.default_rng(7)
    n, m, K, S = 5, 4, 6, 20000
    D, CT, c, lo, hi = (np.array(a) for a in zip(*[random_box_lcp(rng, n, m) for _ in range(K)]))
    v, s = rng.normal(size=(K, n)), np.zeros(K)
    value, _, _ = kernel(D, CT, c, lo, hi, v, s)
    x = rng.normal(size=(K, S, m))
    x *= rng.uniform(size=(K, S, 1)) ** (1 / m) / np.linalg.norm(x, axis=2, keepdims=True)
    res = solve_box_lcp(np.repeat(D, S, axis=0), (c[:, None] + np.einsum("kia,ksa->ksi", CT, x)).reshape(-1, n),
                        np.repeat(lo, S, axis=0), np.repeat(hi, S, axis=0))
    sampled = np.einsum("ksi,ki->ks", res.lam.reshape(K, S, n), v).max(axis=1)
    assert np.all(value >= sampled - 1e-12 * np.abs(sampled))
    assert np.all(value <= sampled + 0.05 * np.abs(sampled))          # and the samples come close


def branch_and_bound(args):
    """The branch and bound's Omega search on the same problem (value, x, bound)."""
    return pw._search(pw.Region(MaximaProblem(*args), "exact"), 1, True, 1e-6, 600)


@pytest.mark.parametrize("n_joints", [1, 2, 3, 4, 5])
def test_snake_omega_is_exact_and_agrees_with_branch_and_bound(n_joints):
    """Omega of the case-study snakes: exact (bound = value), at least every dense sample and every
    value the branch and bound finds, and within the branch and bound's certified bound."""
    rng = np.random.default_rng(200 + n_joints)
    args = arrays(snake_task(n_joints), rng.uniform(-135, 135, (4, n_joints)))
    r = piecewise_maxima(*args, metrics=("omega",))
    assert np.all(r.evaluations == 1) and pw.certified(r, 1e-6)[:, 1].all()
    np.testing.assert_allclose(r.omega_max_upper, r.omega_max, rtol=1e-9)
    tau = r.tau_omega_max
    W = args[7]
    assert np.all(np.einsum("ka,kab,kb->k", tau, W, tau) <= 1 + 1e-9)
    _, omega_d = dense(args, 3000, rng, ball=True)
    assert np.all(r.omega_max >= omega_d * (1 - 1e-12))
    value, _, upper = branch_and_bound(args)
    assert np.all(r.omega_max >= value * (1 - 1e-12)) and np.all(r.omega_max <= upper)


@pytest.mark.parametrize("alpha", [0.4, -0.4])
def test_wrench_along_the_normal_keeps_it_exact(alpha):
    """An external wrench along the object's contact wrench keeps rank one with ``s != 0``; with
    ``s < 0`` both ``max phi`` and ``max -phi`` are searched."""
    rng = np.random.default_rng(300)
    joints = rng.uniform(-135, 135, (4, 3))
    G = arrays(snake_task(3), joints)[5]
    g = G[0, :, 0] / np.linalg.norm(G[0, :, 0])
    args = arrays(snake_task(3), joints, f_obj=alpha * g)
    ok, _, _, s = lm.rank_one(args[5], args[8])
    assert ok.all()
    plus, minus = lm._signs(lm.rank_one(args[5], args[8])[2], args[3], s)
    assert plus.all() and minus.all() == (alpha < 0)
    r = piecewise_maxima(*args)
    check_result(args, r)
    assert pw.certified(r, 1e-6)[:, 1].all()
    value, _, upper = branch_and_bound(args)
    assert np.all(r.omega_max >= value * (1 - 1e-12)) and np.all(r.omega_max <= upper)
    _, omega_d = dense(args, 3000, rng, ball=True)
    assert np.all(r.omega_max >= omega_d * (1 - 1e-12))


def test_other_configurations_go_to_branch_and_bound():
    """A configuration whose object wrench has rank two (a second column of G) is searched by the
    branch and bound, the others exactly, in one batch: each as when alone."""
    rng = np.random.default_rng(400)
    args = arrays(snake_task(3), rng.uniform(-135, 135, (3, 3)))
    args[5] = args[5].copy()
    args[5][1, :, 2] = [0.3, -0.2, 0.05]
    np.testing.assert_array_equal(lm.rank_one(args[5], args[8])[0], [True, False, True])
    r = piecewise_maxima(*args, metrics=("omega",))
    for k in range(3):
        alone = [a if i in (6, 8) else a[[k]] for i, a in enumerate(args)]     # I_obj, f_obj are shared
        one = piecewise_maxima(*alone, metrics=("omega",))
        for name in ("omega_max", "omega_max_upper", "tau_omega_max"):
            np.testing.assert_allclose(getattr(r, name)[k], getattr(one, name)[0], rtol=1e-12)
        assert r.evaluations[k] == one.evaluations[0]
    assert r.evaluations[1] > 1 and r.evaluations[0] == r.evaluations[2] == 1
    _, omega_d = dense(args, 3000, rng, ball=True)
    assert np.all(r.omega_max >= omega_d * (1 - 1e-12))


def test_more_rows_than_the_enumeration_takes_go_to_branch_and_bound():
    rng = np.random.default_rng(500)
    args = arrays(snake_task(lm.MAX_ROWS), rng.uniform(-135, 135, (2, lm.MAX_ROWS)))
    done = lm.exact_omega(pw.Region(MaximaProblem(*args), "exact"), 1e-6, pw.BOUND_SAFETY)[0]
    assert args[0].shape[1] == lm.MAX_ROWS + 1 and not done.any()


def test_the_figure_workers_call_has_the_types_of_the_search():
    """``reproduce``'s figure worker compiles the kernel ahead (``_kernels_there``, with the arguments
    it declares, ``jit.ahead``) for the argument types of the search's own calls, so the search loads
    that compiled version."""
    from frictionwrench.solvers import jit

    rng = np.random.default_rng(600)
    piecewise_maxima(*arrays(snake_task(2), rng.uniform(-135, 135, (2, 2))), metrics=("omega",))
    real = set(max_linear.signatures)
    kernel, args = jit.ahead("max_linear")
    kernel(*args)
    assert kernel is max_linear
    assert len(real) == 1 and set(max_linear.signatures) == real


def test_reproduces_trust_region_calls_have_the_types_of_the_branch_and_bound():
    """In a cold run ``reproduce``'s figure worker compiles the branch and bound's trust-region kernels
    with ``max_linear`` (``_kernels_there``, with the arguments they declare, ``jit.ahead``), for the
    argument types of the search's own calls, so the search finds them compiled."""
    from frictionwrench.metrics._trs import dual_bound, sphere_multiplier
    from frictionwrench.solvers import jit

    rng = np.random.default_rng(610)
    r = piecewise_maxima(*arrays(snake_task(2), rng.uniform(-135, 135, (4, 2))), metrics=("psi",))
    real = (set(sphere_multiplier.signatures), set(dual_bound.signatures))
    for name, kernel in (("sphere_multiplier", sphere_multiplier), ("dual_bound", dual_bound)):
        declared, args = jit.ahead(name)
        declared(*args)
        assert declared is kernel
    assert pw.certified(r, 1e-6)[:, 0].all() and [len(s) for s in real] == [1, 1]
    assert (set(sphere_multiplier.signatures), set(dual_bound.signatures)) == real


def test_grid_configurations_with_dependent_constraints_stay_exact():
    """On the 30-deg grid of the 4-joint case study some regions have exactly dependent
    constraints (three in four dimensions at (45, -135, 45, 45) deg); every configuration is still
    certified exact, at least the branch and bound's value and within its bound."""
    from frictionwrench.io import load_problem
    from frictionwrench.io.grid import grid_configurations

    problem = load_problem("reyes2017_4joint")
    joints = grid_configurations(problem.grid_deg, 4)
    pick = np.random.default_rng(700).choice(len(joints), 150, replace=False)
    args = arrays(problem.task, np.vstack([joints[pick], [45.0, -135.0, 45.0, 45.0]]))
    r = piecewise_maxima(*args, metrics=("omega",))
    assert pw.certified(r, 1e-6)[:, 1].all() and np.all(r.evaluations == 1)
    value, _, upper = branch_and_bound(args)
    assert np.all(r.omega_max >= value * (1 - 1e-12)) and np.all(r.omega_max <= upper)


@pytest.mark.parametrize("eps", [1e-4, 1e-6, 1e-9])
def test_nearly_dependent_rows_against_the_socps(eps):
    """Two wheel rows whose torque couplings differ by ``eps``: their constraints are nearly
    parallel. The kernel's bound is never below the largest pattern SOCP, and its value equals it
    where it certifies (value = bound)."""
    rng = np.random.default_rng(800)
    probs = [random_box_lcp(rng, 4, 3) for _ in range(3)]
    for D, CT, c, lo, hi in probs:
        CT[2] = CT[1] + eps * rng.normal(size=3)
        lo[2], hi[2] = lo[1], hi[1]
    D, CT, c, lo, hi = (np.array(a) for a in zip(*probs))
    v, s = np.zeros((3, 4)), np.zeros(3)
    v[:, 0] = 1.0
    value, upper, _ = kernel(D, CT, c, lo, hi, v, s)
    for k in range(3):
        ref = socp_reference(D[k], CT[k], c[k], lo[k], hi[k], v[k], s[k])
        assert upper[k] >= ref - 1e-7 * max(1.0, abs(ref))
        if upper[k] == value[k]:
            assert value[k] == pytest.approx(ref, rel=1e-6, abs=1e-7)


def test_kernel_scales_with_the_data():
    """``lambda`` unchanged when ``D``, ``c``, ``CT`` scale together; ``phi`` scales with
    ``lambda`` when ``c``, ``CT`` and the bounds do: the same maximizer, the value scaled."""
    rng = np.random.default_rng(900)
    D, CT, c, lo, hi = (np.array(a) for a in zip(*[random_box_lcp(rng, 4, 3) for _ in range(4)]))
    v, s = rng.normal(size=(4, 4)), np.zeros(4)
    value, _, x = kernel(D, CT, c, lo, hi, v, s)
    for g, f in ((1e6, 1.0), (1.0, 1e-5), (1e-3, 1e4)):
        value2, upper2, x2 = kernel(g * D, g * f * CT, g * f * c, f * lo, f * hi, v, s)
        np.testing.assert_allclose(value2, f * value, rtol=1e-10)
        np.testing.assert_allclose(upper2, value2)
        np.testing.assert_allclose(x2, x, atol=1e-8)


def test_uncertified_configurations_go_to_branch_and_bound(monkeypatch):
    """Where the kernel cannot certify (its bound above the attained value), the configuration is
    searched by the branch and bound, with the result the branch and bound gives alone."""
    rng = np.random.default_rng(1000)
    args = arrays(snake_task(3), rng.uniform(-135, 135, (3, 3)))
    call_range = lm.call_range

    def doubtful_first(kernel, work, N, head, tail, **options):
        call_range(kernel, work, N, head, tail, **options)
        tail[1][0] *= 2.0                    # the bound of configuration 0

    monkeypatch.setattr(lm, "call_range", doubtful_first)
    r = piecewise_maxima(*args, metrics=("omega",))
    assert r.evaluations[0] > 1 and r.evaluations[1] == r.evaluations[2] == 1
    value, _, upper = branch_and_bound([a if i in (6, 8) else a[[0]] for i, a in enumerate(args)])
    np.testing.assert_allclose([r.omega_max[0], r.omega_max_upper[0]], [value[0], upper[0]], rtol=1e-12)


def test_interpreted_kernel_gives_the_compiled_bits():
    """A first small call may run the kernel's source interpreted (no compiling): the same bits."""
    from frictionwrench.solvers import _interpreted

    rng = np.random.default_rng(1100)
    D, CT, c, lo, hi = (np.array(a) for a in zip(*[random_box_lcp(rng, 4, 3) for _ in range(5)]))
    v, s = rng.normal(size=(5, 4)), 0.1 * rng.normal(size=5)
    compiled = kernel(D, CT, c, lo, hi, v, s)
    out = np.full(5, -np.inf), np.empty(5), np.zeros((5, 3))
    _interpreted.run(max_linear, D, CT, c, lo, hi, v, s, 0, 5, *out)
    for a, b in zip(out, compiled):
        np.testing.assert_array_equal(a, b)


def test_blocks_on_threads_give_the_serial_bits():
    """Compiled, a large call runs on blocks of configurations shared by threads: the same bits as
    one serial call, whatever the blocks and however many threads take them."""
    from frictionwrench.solvers.kernels import Budgets, Dispatch, using

    rng = np.random.default_rng(1300)
    D, CT, c, lo, hi = (np.array(a) for a in zip(*[random_box_lcp(rng, 4, 3) for _ in range(37)]))
    v, s = rng.normal(size=(37, 4)), 0.1 * rng.normal(size=37)
    serial = kernel(D, CT, c, lo, hi, v, s)
    out = np.full(37, -np.inf), np.empty(37), np.zeros((37, 3))
    with using(Dispatch(Budgets(threads=3), record=True)) as d:
        d.call_range(max_linear, 10 ** 9, 37, (D, CT, c, lo, hi, v, s), out, chunk=5, parallel_min=6, own_budget=True)
    assert sorted(run_sizes(d)) == [2] + [5] * 7
    for a, b in zip(out, serial):
        np.testing.assert_array_equal(a, b)


def test_a_cold_process_interprets_a_few_configurations_and_compiles_a_sweep():
    """As in a cold start (nothing compiled or cached): the kernel runs interpreted for a few
    configurations (one ``maxima`` call compiles nothing), even where the solvers' budget is spent
    (it has its own), and compiled once its work passes the budget."""
    from frictionwrench.solvers.kernels import using

    rng = np.random.default_rng(1200)
    with using(cold_dispatch()) as d:
        d.interpreted_work = d.budgets.interpreted   # the solvers' spent
        piecewise_maxima(*arrays(snake_task(2), rng.uniform(-135, 135, (2, 2))), metrics=("omega",))
        assert "max_linear" in d.interpreted_runs and ("max_linear", 0) not in d.compiled
        K = int(d.budgets.interpreted // lm._work(3)) + 1
        piecewise_maxima(*arrays(snake_task(2), rng.uniform(-135, 135, (K, 2))), metrics=("omega",))
    assert ("max_linear", 0) in d.compiled


def test_pattern_bounds_from_the_free_sets_terms():
    """The bound ``b + |a|`` of every pattern, from the terms its free set shares with the others
    (``_free_set_terms``), is the pattern's own affine ``phi = v^T (P x + p) + s`` written out here."""
    from frictionwrench.metrics import _patterns
    from frictionwrench.solvers import _interpreted

    rng = np.random.default_rng(1200)
    n, m = 4, 3
    D, CT, c, lo, hi = random_box_lcp(rng, n, m)
    v, s = rng.normal(size=n), 0.3
    g, terms, F, M, R = np.empty(n), np.empty(3 + n), np.empty(n, np.int64), np.empty((n, n)), np.empty((n, 1))
    checked = 0
    for st, P, p in pattern_maps(D, CT, c, lo, hi):
        free, bound = st == 0, st != 0
        beta = np.where(st < 0, lo, hi)
        want = v @ p + s + np.linalg.norm(P.T @ v)
        mask = int(sum(1 << i for i in range(n) if free[i]))
        assert _interpreted.run(_patterns._free_set_terms, D, CT, c, v, s, mask, g, terms, F, M, R)
        got = terms[1] + terms[0] + beta[bound] @ g[bound]
        size = terms[2] + np.abs(beta[bound]) @ terms[3:][bound]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12 * size)
        checked += 1
    assert checked == 2 * 3      # rows: unilateral (free, lower), two-sided (3), free (1), fixed (1)


def test_a_singular_free_block_leaves_the_bound_open():
    """Where ``D_FF`` is singular for a pattern's free rows (two equal rows of an ``D`` that is only
    semidefinite), that pattern has no bound: the kernel's upper bound is infinite (the configuration
    goes to the branch and bound), while a ``v`` that vanishes on the free rows needs no solve."""
    rng = np.random.default_rng(1250)
    D, CT, c, lo, hi = random_box_lcp(rng, 4, 3)
    D[2], D[:, 2] = D[1], D[:, 1]                   # rows 1 and 2 alike: D_FF singular where both free
    D[2, 2] = D[1, 1]
    v = rng.normal(size=4)
    value, upper, _ = kernel(D[None], CT[None], c[None], lo[None], hi[None], v[None], np.zeros(1))
    assert np.isfinite(value[0]) and upper[0] == np.inf
    from frictionwrench.metrics import _patterns
    from frictionwrench.solvers import _interpreted

    g, terms, F, M, R = np.empty(4), np.empty(7), np.empty(4, np.int64), np.empty((4, 4)), np.empty((4, 1))
    assert not _interpreted.run(_patterns._free_set_terms, D, CT, c, v, 0.1, 0b0110, g, terms, F, M, R)
    w = v.copy()
    w[1:3] = 0.0                                    # phi does not depend on x where rows 1, 2 are free
    assert _interpreted.run(_patterns._free_set_terms, D, CT, c, w, 0.1, 0b0110, g, terms, F, M, R)
    np.testing.assert_array_equal(terms[:3], [0.0, 0.1, 0.1])
    np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("K,blocks", [(lm.BLOCK, None), (lm.BLOCK + 1, 2)])
def test_the_search_threads_from_two_blocks_on(monkeypatch, K, blocks):
    """Compiled, ``exact_omega``'s kernel call runs serially up to one block of configurations and on
    blocks shared by the threads from two on."""
    from frictionwrench.solvers.kernels import Budgets, Dispatch, using

    d = Dispatch(Budgets(threads=2), record=True)
    d.compiled.add(("max_linear", 0))
    rng = np.random.default_rng(1260)
    calls = []
    call_range = lm.call_range
    monkeypatch.setattr(lm, "call_range", lambda kernel, work, N, *a, **o: calls.append(N)
                        or call_range(kernel, work, N, *a, **o))
    with using(d):
        piecewise_maxima(*arrays(snake_task(2), rng.uniform(-135, 135, (K, 2))), metrics=("omega",))
    assert calls and all(N == K for N in calls)
    runs = run_sizes(d, "max_linear")
    assert runs == [K] * len(calls) if blocks is None else sorted(runs) == sorted([lm.BLOCK, 1] * len(calls))
