"""Issue 25, the solver layer: the exact cone-program solver (``solve_socp``) against closed forms and
the box LCP: the paper's wheel is the ``mu_long = 0`` ground, huge isotropic friction is the bilateral
solve, programs whose sets are cones are positively homogeneous in ``c``, and every answer satisfies
Coulomb's law with its limit sets (the multipliers' signs and directions)."""

import numpy as np
import pytest
from helpers import ground_system, random_q, random_task, run_sizes

from frictionwrench.contact import ContactSystem
from frictionwrench.errors import InputError
from frictionwrench.solvers import solve_box_lcp
from frictionwrench.solvers.socp import solve_socp


def batch(rng, n_links, model, n_tau=40, scale=1.0, mu_long=0.05, mu_lat=0.1, mu_object=0.0):
    """A random snake's cone program and ``n_tau`` torques in the box ``|tau_i| <= scale`` (N m)."""
    task = random_task(rng, n_links, mu=mu_lat)
    if mu_object:
        task = task.with_mu_object(mu_object)
    q = random_q(rng, task.snake)
    D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, model, mu_long=mu_long, mu_lat=mu_lat)
    tau = rng.uniform(-scale, scale, (n_tau, C.shape[1]))
    return task, q, D, tau @ C.T + c_ext, lo, hi, blocks, s


def rel_err(a, b, scale):
    return np.max(np.abs(a - b) / scale)


@pytest.mark.parametrize("n_links", [2, 3, 5, 9])
def test_mu_long_zero_is_the_paper_wheel(n_links):
    """A ``coulomb`` ground with ``mu_long = 0`` on the wheel links gives the box LCP of the wheels
    (scenario 2): the same lateral forces and object force to 1e-12, no longitudinal force."""
    rng = np.random.default_rng(250 + n_links)
    for _ in range(3):
        task = random_task(rng, n_links, mu=0.1)
        q = random_q(rng, task.snake)
        wheels = ContactSystem.assemble(task, q, 2)
        D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, "coulomb", mu_long=0.0, mu_lat=task.mu,
                                                       links=task.wheel_links)
        tau = rng.uniform(-1, 1, (60, C.shape[1])) * rng.uniform(0.01, 3, (60, 1))
        res = solve_socp(D, tau @ C.T + c_ext, lo, hi, blocks, s)
        box = solve_box_lcp(wheels.D, tau @ wheels.C.T + wheels.c_ext, wheels.lo, wheels.hi)
        assert res.found and box.found
        lateral = [0] + [b[1] for b in blocks]
        scale = np.abs(box.lam).max() + 1e-300
        assert rel_err(res.lam[:, lateral], box.lam, scale) <= 1e-12
        assert np.all(res.lam[:, [b[0] for b in blocks]] == 0.0)
        np.testing.assert_allclose(D[np.ix_(lateral, lateral)], wheels.D, rtol=1e-12, atol=1e-12 * np.abs(D).max())


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_huge_isotropic_friction_is_the_bilateral_solve(model):
    """Isotropic friction far above any force the torques make: every ground contact sticks and the
    answer is that of the same rows left free (infinite semi-axes)."""
    rng = np.random.default_rng(251)
    for n_links in (2, 3, 5):
        task, q, D, c, lo, hi, blocks, s = batch(rng, n_links, model, mu_long=1e6, mu_lat=1e6)
        big = solve_socp(D, c, lo, hi, blocks, s)
        free = solve_socp(D, c, lo, hi, blocks, np.full_like(s, np.inf))
        assert big.found and free.found
        assert np.all(big.state == 0)
        scale = np.abs(c).max()
        assert rel_err(big.w, free.w, scale) <= 1e-12
        assert rel_err(np.einsum("ij,kj->ki", D, big.lam), np.einsum("ij,kj->ki", D, free.lam), scale) <= 1e-12


def test_sets_that_are_cones_give_a_positively_homogeneous_answer():
    """With every bound and semi-axis 0 or infinite the sets are cones: ``lam(a c) = a lam(c)`` for
    ``a > 0``; with no unilateral row the program is a linear system and ``lam`` linear in ``c``."""
    rng = np.random.default_rng(252)
    task, q, D, c, lo, hi, blocks, s = batch(rng, 4, "limit-surface")
    s = np.where(rng.random(s.size) < 0.5, 0.0, np.inf)
    base = solve_socp(D, c, lo, hi, blocks, s)
    assert base.found
    for a in (1e-3, 7.0, 1e5):
        scaled = solve_socp(D, a * c, lo, hi, blocks, s)
        assert rel_err(scaled.w, a * base.w, a * np.abs(c).max()) <= 1e-12
    lo2, hi2 = np.full_like(lo, -np.inf), np.full_like(hi, np.inf)  # the object row free as well
    one, two = solve_socp(D, c[:20], lo2, hi2, blocks, s), solve_socp(D, c[20:40], lo2, hi2, blocks, s)
    both = solve_socp(D, c[:20] + c[20:40], lo2, hi2, blocks, s)
    assert rel_err(both.w, one.w + two.w, np.abs(c).max()) <= 1e-12


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
@pytest.mark.parametrize("scale", [0.03, 0.3, 3.0])
def test_coulomb_law_holds_with_its_multipliers(model, scale):
    """Maximal dissipation, contact by contact: a sliding block has ``||S^-1 lam|| = 1`` and
    ``w = -nu S^-2 lam`` with ``nu >= 0``; a sticking block ``||S^-1 lam|| <= 1`` and ``w = 0``; the
    object row ``lam >= 0``, ``w >= 0`` and ``lam w = 0`` (each to round-off of its own terms)."""
    rng = np.random.default_rng(253)
    for n_links in (3, 6, 9):
        task, q, D, c, lo, hi, blocks, s = batch(rng, n_links, model, n_tau=60, scale=scale)
        res = solve_socp(D, c, lo, hi, blocks, s)
        ok = res.success    # (a few nearly sticking, ill-conditioned problems end inaccurate: reported so)
        assert ok.mean() >= 0.95, np.unique(res.status, return_counts=True)
        assert np.all(res.residual[~ok] > 1e-10)
        terms = np.abs(c[ok]) + np.abs(res.lam[ok]) @ np.abs(D).T
        for j, rows in enumerate(blocks):
            sj = s.reshape(len(blocks), -1)[j]
            lam, w, t = res.lam[ok][:, rows], res.w[ok][:, rows], terms[:, rows]
            radius = np.linalg.norm(lam / sj, axis=1)
            assert np.all(radius <= 1 + 1e-12)
            nu = res.nu[ok, j]
            assert np.all(nu >= 0)
            sliding = nu > 0
            np.testing.assert_allclose(radius[sliding], 1.0, atol=1e-12)
            gap = np.abs(w + nu[:, None] * lam / sj ** 2)
            assert np.all(gap <= 1e-10 * t.max(axis=1, keepdims=True))
        lam0, w0 = res.lam[ok, 0], res.w[ok, 0]
        assert np.all(lam0 >= 0) and np.all(w0 >= -1e-12 * terms[:, 0])
        assert np.all(np.minimum(lam0 * np.diag(D)[0], w0) <= 1e-12 * terms[:, 0])


def test_dependent_rows_have_a_unique_w_and_a_valid_lam():
    """A limit surface on every link: ``D`` is singular (3 n + 1 rows, rank n + 3), ``lam`` is not unique
    but ``w`` is; the answers of the same torques in another batch order agree in ``w``."""
    rng = np.random.default_rng(254)
    task, q, D, c, lo, hi, blocks, s = batch(rng, 7, "limit-surface", n_tau=200, scale=0.2)
    assert np.linalg.matrix_rank(D) < D.shape[0]
    res = solve_socp(D, c, lo, hi, blocks, s)
    order = rng.permutation(c.shape[0])
    again = solve_socp(D, c[order], lo, hi, blocks, s)
    assert res.found and again.found
    assert rel_err(again.w, res.w[order], np.abs(c).max()) <= 1e-10
    assert np.all(res.residual <= 1e-10)


def test_a_batch_solves_the_same_on_threads_as_alone():
    """The warm start restarts every chunk of a threaded batch, so a problem's answer does not depend on
    the threads: the serial and the threaded paths give the same bits."""
    from frictionwrench.solvers.kernels import CHUNK, Budgets, Dispatch, using

    rng = np.random.default_rng(255)
    task, q, D, c, lo, hi, blocks, s = batch(rng, 5, "coulomb", n_tau=3 * CHUNK + 17)
    with using(Dispatch(Budgets(threads=1), record=True)) as d:
        serial = solve_socp(D, c, lo, hi, blocks, s)
    assert max(run_sizes(d, "_solve_range")) == len(c)
    with using(Dispatch(Budgets(threads=3, parallel_min=1), record=True)) as d:
        threaded = solve_socp(D, c, lo, hi, blocks, s)
    assert max(run_sizes(d, "_solve_range")) == CHUNK
    np.testing.assert_array_equal(serial.lam, threaded.lam)
    np.testing.assert_array_equal(serial.code, threaded.code)


def test_one_problem_and_its_batch_agree():
    """Bit for bit is the property: a cone program's answer does not depend on the batch it is solved in."""
    rng = np.random.default_rng(256)
    task, q, D, c, lo, hi, blocks, s = batch(rng, 3, "limit-surface", n_tau=5)
    res = solve_socp(D, c, lo, hi, blocks, s)
    one = solve_socp(D, c[2], lo, hi, blocks, s)
    assert one.status == "solved" and isinstance(one.residual, float)
    assert one.lam.shape == (D.shape[0],) and one.state.shape == (len(blocks),)
    assert rel_err(one.w, res.w[2], np.abs(c).max()) <= 1e-12


@pytest.mark.parametrize("kwargs, match", [
    ({"blocks": [(1, 3)]}, "consecutive"),
    ({"blocks": [(1, 2), (2, 3)]}, "overlaps"),
    ({"blocks": [(5, 6)]}, "rows 0..3"),
    ({"semi_axes": [1.0, -1.0]}, "semi_axes must be >= 0"),
    ({"semi_axes": [1.0]}, "semi_axes must have shape"),
    ({"solver": "nosuch"}, "unknown"),
    ({"tol": -1.0}, "tol"),
])
def test_bad_input_names_the_argument(kwargs, match):
    D = np.array([[2.0, 0.5, 0.0, 0.0], [0.5, 1.0, 0.1, 0.0], [0.0, 0.1, 1.0, 0.2], [0.0, 0.0, 0.2, 1.0]])
    args = {"blocks": [(1, 2)], "semi_axes": [1.0, 2.0]}
    args.update(kwargs)
    if "semi_axes" not in kwargs and len(args["blocks"]) == 2:
        args["semi_axes"] = [1.0, 2.0, 1.0, 2.0]
    with pytest.raises(InputError, match=match):
        solve_socp(D, [1.0, -1.0, 0.5, 0.2], 0.0, np.inf, **args)


def test_a_matrix_that_is_not_psd_is_refused():
    with pytest.raises(InputError, match="positive semidefinite"):
        solve_socp(np.array([[1.0, 2.0], [2.0, 1.0]]), [1.0, 1.0], -np.inf, np.inf, [(0, 1)], [1.0, 1.0])


def test_a_singular_ground_problem_the_kernel_leaves_is_rescued_to_round_off():
    """Known data (tests/data/socp/singular_ground.npz, from the ground study): ``D`` of rank 6 of 7,
    where the kernel alone stops near 1e-7. The rescue (Newton on the pattern, then proximal steps)
    returns an answer that satisfies the conditions, checked here row by row, and agrees with
    Clarabel to Clarabel's accuracy."""
    from pathlib import Path

    data = np.load(Path(__file__).parent / "data" / "socp" / "singular_ground.npz")
    D, c, lo, hi, axes = (data[k] for k in ("D", "c", "lo", "hi", "semi_axes"))
    blocks = tuple(tuple(int(i) for i in b) for b in data["blocks"])
    assert np.linalg.matrix_rank(D) == 6
    raw = solve_socp(D, c, lo, hi, blocks, axes, rescue=False)
    assert not raw.success and raw.relative_residual > 1e-10
    res = solve_socp(D, c, lo, hi, blocks, axes)
    assert res.success and res.relative_residual <= 1e-12
    lam, w = res.lam, D @ res.lam + c
    scale = np.abs(D).max() * np.abs(lam).max() + np.abs(c).max()
    assert lam[0] >= 0 and w[0] >= -1e-12 * scale and abs(lam[0] * w[0]) <= 1e-12 * scale * abs(lam).max()
    for k, rows in enumerate(blocks):
        a, x, wk = axes[2 * k: 2 * k + 2], lam[list(rows)], w[list(rows)]
        r = np.linalg.norm(x / a)
        assert r <= 1 + 1e-12
        if r < 1 - 1e-9:                       # inside: sticking, no acceleration along the block
            assert np.abs(wk).max() <= 1e-10 * scale
        else:                                  # on the ellipse: w = -nu S^-2 lam with nu >= 0
            g = x / a ** 2
            nu = -(wk @ g) / (g @ g)
            assert nu >= -1e-10 * scale and np.abs(wk + nu * g).max() <= 1e-10 * scale
    ref = solve_socp(D, c, lo, hi, blocks, axes, solver="clarabel")
    assert ref.success and np.abs(ref.lam - lam).max() <= 1e-5 * np.abs(lam).max()

