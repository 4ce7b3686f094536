"""Issue 11 at the solver level: badly scaled and ill-conditioned box LCPs, non-finite
results, bad arguments, and the numba cache; issue 10 item 4: the backend contract."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lcp_reference import solve_exact

from helpers import backend_or_skip, C0, D0, ill_conditioned, SCALED

import frictionwrench as fw
from frictionwrench.solvers import registry
from frictionwrench.solvers.backend import Backend, BackendOutput
from frictionwrench.solvers.result import row_residuals
from frictionwrench.solvers.tolerances import tolerance

ALL = list(registry.BACKENDS)
OWN = ("exact", "lemke", "enumerate")  # frictionwrench's own methods: must solve these, not only report
def test_reference_solution_of_the_scaled_cases():
    for D, c, lo, hi, lam in SCALED.values():
        assert np.allclose(solve_exact(D, c, np.full(len(c), lo), np.full(len(c), hi)), lam, rtol=1e-15)


@pytest.mark.parametrize("case", list(SCALED))
@pytest.mark.parametrize("name", ALL)
def test_badly_scaled_box_lcps_are_right_or_reported(name, case):
    backend_or_skip(name)
    D, c, lo, hi, lam = SCALED[case]
    res = fw.solve_box_lcp(D, c, lo, hi, solver=name)
    if name in OWN:
        assert res.status == "solved", res.status
    if res.success:
        np.testing.assert_allclose(res.lam, lam, rtol=0, atol=10 * tolerance(name).forward)
        assert np.all(res.lam >= lo) and np.all(res.lam <= hi)  # never outside the box
    assert res.lam.shape == lam.shape


def test_row_residual_is_invariant_under_row_and_symmetric_scaling():
    rng = np.random.default_rng(40)
    A = rng.normal(size=(4, 4))
    D, c = A @ A.T, rng.normal(size=4)
    lo, hi = np.array([0, -1, -np.inf, -0.5]), np.array([np.inf, 1, np.inf, 0.5])
    lam = np.clip(rng.normal(size=4), lo, hi)
    ref = row_residuals(D, c, lo, hi, lam)
    R = np.diag(10.0 ** rng.uniform(-8, 8, 4))
    np.testing.assert_allclose(row_residuals(R @ D, R @ c, lo, hi, lam), ref, rtol=1e-12)
    S = np.diag(10.0 ** rng.uniform(-8, 8, 4))
    lam_s = np.linalg.solve(S, lam)
    np.testing.assert_allclose(row_residuals(S @ D @ S, S @ c, np.diag(S) ** -1 * lo, np.diag(S) ** -1 * hi, lam_s),
                               ref, rtol=1e-12)
    # and the kernel computes the same
    res = fw.solve_box_lcp(D, c, lo, hi)
    assert res.relative_residual == pytest.approx(row_residuals(D, c, lo, hi, res.lam).max(), abs=1e-16)
    # a point outside the box is infinitely wrong
    assert row_residuals(D, c, lo, hi, np.where(np.arange(4) == 1, 1 + 1e-9, lam))[1] == np.inf


@pytest.mark.parametrize("name", ALL)
def test_ill_conditioned_d_is_right_or_reported(name):
    backend_or_skip(name)
    rng = np.random.default_rng(41)
    solved = 0
    for D, c, lo, hi, ref in ill_conditioned(rng):
        res = fw.solve_box_lcp(D, c, lo, hi, solver=name)
        if res.success:
            solved += 1
            err = np.max(np.abs(res.lam - ref)) / max(1.0, np.abs(ref).max())
            assert err <= tolerance(name).forward, (err, res.extras["forward_error"])
            assert res.extras["forward_error"] <= tolerance(name).forward
    if name == "exact":  # refined on the final active set: accurate, not only reported
        assert solved == 12


@pytest.mark.parametrize("name", ALL)
def test_a_singular_problem_without_a_solution_is_never_solved(name):
    """Singular PSD ``D`` (rank n - 1) with ``c`` off its range on the free set: no solution, yet an
    answer ~1e15 along the null direction has a row-wise residual at round-off (its terms dwarf
    ``c``); the forward-error estimate must see the inconsistency (issue 29: qpsolvers-quadprog and
    qpsolvers-highs returned such answers as solved). Lemke's secondary ray proves that a monotone
    LCP has no solution: whatever a backend solves, Lemke solves too, with the same ``w``."""
    import warnings

    backend_or_skip(name)
    rng = np.random.default_rng(2929)
    solved = 0
    for trial in range(40):
        n = int(rng.integers(2, 6))
        A = rng.normal(size=(n, n - 1))
        D = A @ A.T
        c = rng.normal(size=n) if trial % 2 else D @ rng.normal(size=n)     # off the range, or on it
        lo = np.where(rng.random(n) < 0.5, -np.inf, np.where(rng.random(n) < 0.5, 0.0, -rng.uniform(0, 2, n)))
        hi = np.where(rng.random(n) < 0.5, np.inf, rng.uniform(0, 2, n))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = fw.solve_box_lcp(D, c, lo, hi, solver=name)
        if res.status != "solved":
            continue
        ref = fw.solve_box_lcp(D, c, lo, hi, solver="lemke")
        assert ref.status == "solved", (trial, res.lam)
        scale = np.abs(c).max() + np.abs(D).max() * np.abs(ref.lam).max()
        np.testing.assert_allclose(res.w, ref.w, atol=1e-4 * scale)        # (to the backend's tolerance)
        solved += 1
    assert solved >= 5          # (quadprog refuses most singular D outright)


def test_exact_refines_ill_conditioned_blocks_to_round_off():
    rng = np.random.default_rng(42)
    for D, c, lo, hi, ref in ill_conditioned(rng, n=5):
        res = fw.solve_box_lcp(D, c, lo, hi)
        assert res.status == "solved"
        np.testing.assert_allclose(res.lam, ref, rtol=0, atol=1e-10)


def test_non_finite_or_overflowing_results_are_never_solved():
    for name in ("exact", "lemke", "qpsolvers-daqp"):
        backend_or_skip(name)
        # lam = -c / d = -1e310 overflows
        res = fw.solve_box_lcp(np.diag([1e-10, 1.0]), [1e300, 1.0], -np.inf, np.inf, solver=name)
        assert res.status != "solved"
        # large but representable numbers are solved exactly
        res = fw.solve_box_lcp(np.eye(2), [1e300, -1e300], -np.inf, np.inf, solver=name)
        assert res.status == "solved" and np.all(np.isfinite(res.w))
        np.testing.assert_allclose(res.lam, [-1e300, 1e300], rtol=1e-12)
        res = fw.solve_box_lcp(D0, C0 * 1e200, -1, 1, solver=name)
        assert res.status == "solved" or name not in OWN
        if res.success:  # the box is 1e-200 of the unconstrained minimizer: right or reported
            np.testing.assert_allclose(res.lam, [1, -1, 1])


@pytest.mark.parametrize("name", ["exact", "lemke", "enumerate", "qpsolvers-daqp"])
def test_subnormal_data_is_not_called_inaccurate(name):
    backend_or_skip(name)
    res = fw.solve_box_lcp(D0, C0 * 1e-320, -1, 1, solver=name)
    assert res.status == "solved"
    res = fw.solve_box_lcp(np.eye(2), [-1e-320, 0.0], -1, 1, solver=name)
    assert res.status == "solved" and res.lam[0] == 1e-320


@pytest.mark.parametrize("name", ["exact", "lemke", "enumerate", "osqp"])
def test_empty_batch_gives_empty_results(name):
    backend_or_skip(name)
    res = fw.solve_box_lcp(np.eye(3), np.zeros((0, 3)), -1, 1, solver=name)
    assert res.lam.shape == (0, 3) and res.status.shape == (0,) and res.found
    res = fw.solve_lcp(np.eye(3), np.zeros((0, 3)), solver="lemke")
    assert res.lam.shape == (0, 3)


def test_osqp_with_indefinite_or_nonsymmetric_d_is_an_input_error():
    backend_or_skip("osqp")
    with pytest.raises(fw.InputError, match="positive semidefinite"):
        fw.solve_box_lcp(np.diag([1.0, -1.0]), [1.0, 1.0], -1, 1, solver="osqp")
    with pytest.raises(fw.InputError, match="symmetric"):
        fw.solve_box_lcp([[1.0, 2.0], [0.0, 1.0]], [1.0, 1.0], -1, 1, solver="osqp")


def test_enumerate_beyond_its_size_names_n_and_the_limit():
    with pytest.raises(fw.InputError, match=r"n <= 10 rows, got n = 11"):
        fw.solve_box_lcp(np.eye(11), np.ones(11), -1, 1, solver="enumerate")


@pytest.mark.parametrize("kwargs, words", [
    ({"c": "abc"}, "c must be real numbers, got strings: 'abc'"),
    ({"D": [[1, 0], [0]]}, "D must be a rectangular array"),
    ({"c": [1 + 2j, 0]}, "c must be real numbers, got complex"),
    ({"lo": ["a", "b"]}, "lo must be real numbers, got strings"),
    ({"tol": "x"}, r"option tol of solver 'exact' must be a finite number > 0 or None, got 'x'"),
    ({"max_iter": 2.5}, "option max_iter of solver 'exact' must be an integer"),
    ({"accept_tol": "x"}, "accept_tol must be a finite number > 0, got 'x'"),
    ({"solver": 3}, "solver=3 is unknown"),
])
def test_bad_arguments_are_named(kwargs, words):
    args = {"D": np.eye(2), "c": [1.0, 1.0], "lo": -1, "hi": 1} | kwargs
    with pytest.raises(fw.InputError, match=words):
        fw.solve_box_lcp(**args)


def test_complex_c_is_refused_even_with_zero_imaginary_part():
    """One rule for every real argument of the package (``_checks.real_array``): complex data is
    refused, as the friction-contact solvers do, rather than cut to its real part."""
    with pytest.raises(fw.InputError, match="c must be real numbers, got complex numbers"):
        fw.solve_box_lcp(np.eye(2), np.array([0.5 + 0j, 0]), -1, 1)
    np.testing.assert_array_equal(fw.solve_box_lcp(np.eye(2), np.array([0.5, 0]), -1, 1).lam, [-0.5, 0])


RUN = "import numpy as np, frictionwrench as fw; r = fw.solve_box_lcp(np.eye(2), [[0.5, -3.0]] * 20000, -1, 1); " \
      "print(r.found, r.lam[0].tolist())"


def _run(env):
    out = subprocess.run([sys.executable, "-c", RUN], env={**os.environ, **env}, capture_output=True, text=True)
    return out.returncode, out.stdout.strip(), out.stderr


def test_no_writable_cache_directory_compiles_in_memory():
    code, out, err = _run({"NUMBA_CACHE_DIR": "/dev/null/cache", "HOME": "/dev/null/home"})
    assert code == 0, err
    assert out == "True [-0.5, 1.0]"


def test_corrupted_cache_files_are_recompiled_and_repaired(tmp_path):
    env = {"NUMBA_CACHE_DIR": str(tmp_path)}
    assert _run(env)[:2] == (0, "True [-0.5, 1.0]")
    files = sorted(tmp_path.rglob("_kernel._solve_range*.nb*"))
    assert any(f.suffix == ".nbi" for f in files) and any(f.suffix == ".nbc" for f in files)
    for k, f in enumerate(files):  # truncate the index and data files, or flip bytes of the code
        data = bytearray(f.read_bytes())
        if k % 2:
            f.write_bytes(data[: len(data) // 2])
        else:
            data[len(data) // 2: len(data) // 2 + 64] = bytes(64)
            f.write_bytes(bytes(data))
    code, out, err = _run(env)
    assert (code, out) == (0, "True [-0.5, 1.0]"), err
    assert _run(env)[:2] == (0, "True [-0.5, 1.0]")  # and the rewritten cache loads


@pytest.mark.parametrize("name", ALL)
def test_every_backend_meets_the_protocol(name):
    backend_or_skip(name)
    backend = registry._load(name)
    assert isinstance(backend, Backend) and backend.name == name
    assert "tol" in backend.options or not backend.options
    out = backend.solve(np.eye(2)[None], np.array([[0.5, -3.0]]), -np.ones((1, 2)), np.ones((1, 2)),
                        **({"ftol": 1e-8} if backend.capabilities.self_checked else {}))
    assert isinstance(out, BackendOutput) and out.messages[0] == "solved"
    np.testing.assert_allclose(out.lam, [[-0.5, 1.0]], atol=1e-6)
    assert tolerance(name).accept > 0 and tolerance(name).forward > 0


LAYERS_ABOVE = ("model", "contact", "metrics", "wrenchsets", "studies", "plotting", "commands", "cli", "io")


def test_solvers_is_a_leaf():
    root = Path(fw.__file__).parent / "solvers"
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level >= 2 + (path.parent != root):
                assert node.module in ("errors", "_checks"), (path, node.module)
            names = [a.name for a in node.names] if isinstance(node, (ast.Import, ast.ImportFrom)) else []
            module = getattr(node, "module", None) or ""
            for full in [module] + names:
                assert not any(full.startswith(f"frictionwrench.{layer}") for layer in LAYERS_ABOVE), (path, full)


def test_a_box_narrower_than_the_round_off_of_its_row_is_solved():
    """A wheel bound of 1e-11 N beside forces of 1 N (scenario 2 at mu_s = 1e-12, met by the maxima
    search): lam_3 is resolved to the round-off of w_3 / D_33 only, about 1e-16 N, which is 1e-5 of
    its box; the answer is as exact as the data allow, so it is solved, and equals the closed form."""
    D = np.array([[0.8220364580950484, -0.08198339492017953, -0.04392051606606376],
                  [-0.08198339492017953, 0.442028985507246, -0.08198339492017942],
                  [-0.04392051606606376, -0.08198339492017942, 0.8120364580950493]])
    c = np.array([-0.6906716899315295, -0.2311425474505297, 0.03690183903951815])
    b = 9.81e-12
    lo, hi = np.array([0.0, -b, -b]), np.array([np.inf, b, b])
    res = fw.solve_box_lcp(D, c, lo, hi)
    assert res.status == "solved"
    # closed form: lam_2 at +b, lam_1 and lam_3 free: solve the 2x2 system with lam_2 fixed
    F = [0, 2]
    lam_F = np.linalg.solve(D[np.ix_(F, F)], -(c[F] + D[F, 1] * b))
    assert res.lam[1] == b and lo[2] < lam_F[1] < hi[2]
    np.testing.assert_allclose(res.lam[F], lam_F, rtol=0, atol=1e-15)
