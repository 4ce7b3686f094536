"""Issue 14, compile less: the paths of the ``exact`` kernel (interpreted, compiled serially,
compiled in chunks on threads; the generic version or the one compiled for each ``n``) give the
same bits and statuses, a single solve compiles nothing, and the version per ``n`` is compiled
only once the generic one's work would cost more (rent or buy)."""

import os
import subprocess
import sys

import numpy as np
import pytest
from helpers import C0, cold_dispatch, D0, ill_conditioned, random_box_lcp, run_sizes, SCALED

import frictionwrench as fw
from frictionwrench.solvers import _codes, _kernel, jit, kernels, lemke
from frictionwrench.solvers.kernels import Budgets, Dispatch, using

FIELDS = ("lam", "w", "active", "residual", "relative_residual", "code")


@pytest.fixture
def on_path():
    """``solve(path, *args)``: ``fw.solve_box_lcp`` (or ``call``) with the compiled kernels run
    ``"interpreted"`` or ``"compiled"`` only, the box-LCP kernel compiled in its generic version
    (as in a cold start) or, ``"unrolled"``, in the version for each ``n``."""
    def solve(path, *args, call=None):
        dispatch = cold_dispatch(interpreted=10 ** 12 if path == "interpreted" else 0,
                                 unroll_after=0 if path == "unrolled" else 10 ** 30)
        with using(dispatch):
            out = (call or fw.solve_box_lcp)(*args)
        versions = {n for name, n in dispatch.compiled if name == "_solve_range"}
        assert bool(dispatch.interpreted_runs) == (path == "interpreted")
        assert versions <= ({0} if path == "compiled" else set() if path == "interpreted" else versions - {0})
        return out
    return solve


def assert_same(a, b):
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.status.tolist() == b.status.tolist()
    for name in ("forward_error", "iterations"):
        np.testing.assert_array_equal(a.extras[name], b.extras[name], err_msg=name)


def stack(cases):
    D, c, lo, hi = (np.stack(x) for x in zip(*cases))
    return D, c, lo, hi


@pytest.mark.parametrize("n", [1, 2, 3, 5, 9, 12])
def test_interpreted_and_compiled_kernels_agree_bit_for_bit_on_random_problems(on_path, n):
    """Bit for bit is the property: the dispatch may run either path, so an answer must not depend on it."""
    rng = np.random.default_rng(300 + n)
    cases = [random_box_lcp(rng, n) for _ in range(25)]
    cases += [random_box_lcp(rng, n, psd_rank=max(1, n // 2)) for _ in range(15)]  # singular, consistent
    for D, c, lo, hi in cases[::4]:
        lo[-1] = hi[-1] = 0.25  # fixed rows
    D, c, lo, hi = stack(cases)
    paths = ("interpreted", "compiled") + (("unrolled",) if n <= _kernel.UNROLL_N else ())
    a, *others = (on_path(path, D, c, lo, hi) for path in paths)
    for b in others:
        assert_same(a, b)
    assert a.success.sum() >= 35
    # shared matrix and bounds: the factor cache of the kernel in use
    c2 = rng.normal(size=(60, n))
    a, *others = (on_path(path, D[:3], c2, lo[:2], hi[:2]) for path in paths)
    for b in others:
        assert_same(a, b)


@pytest.mark.parametrize("n", [1, 3, 5, 9])
def test_generic_and_unrolled_kernels_agree_bit_for_bit_on_many_random_problems(on_path, n):
    # 3000 problems: positive definite (scaled over decades), singular consistent, ill-conditioned;
    # infinite and fixed bounds; D shared by blocks of 10 problems and bounds by blocks of 5
    """Bit for bit is the property: the version compiled for n replaces the generic one mid-process."""
    rng = np.random.default_rng(350 + n)
    M = 300
    A = rng.normal(size=(M, n, n)) * rng.lognormal(0, 2, size=(M, 1, 1))
    D = A @ np.swapaxes(A, 1, 2) + 1e-3 * np.eye(n)
    for m in range(0, M, 3):  # singular: rank about n / 2
        D[m] = random_box_lcp(rng, n, psd_rank=max(1, n // 2))[0]
    for m in range(1, M, 6):  # condition numbers 1e12..1e14
        Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
        D[m] = Q @ np.diag(np.logspace(0, -rng.uniform(12, 14), n)) @ Q.T
        D[m] = (D[m] + D[m].T) / 2
    bounds = [random_box_lcp(rng, n)[2:] for _ in range(M * 2)]
    lo, hi = np.stack([b[0] for b in bounds]), np.stack([b[1] for b in bounds])
    lo[1::2], hi[1::2] = -rng.uniform(0, 1, (M, n)), rng.uniform(0, 1, (M, n))  # finite boxes
    lo[::7, -1] = hi[::7, -1] = 0.5  # fixed rows
    c = rng.normal(size=(M * 10, n)) * 3
    c[::3] = np.einsum("kij,kj->ki", np.repeat(D, 10, axis=0), rng.normal(size=(M * 10, n)))[::3]  # in range
    a, b = (on_path(path, D, c, lo, hi) for path in ("compiled", "unrolled"))
    assert_same(a, b)
    assert a.success.mean() > 0.5 and len(np.unique(a.active, axis=0)) >= 3
    assert n == 1 or len(set(a.status.tolist())) >= 2, set(a.status.tolist())


def test_interpreted_and_compiled_kernels_agree_on_the_hard_cases(on_path):
    """Bit for bit is the property, on the statuses and values of singular, ill-conditioned, scaled and
    refused data."""
    rng = np.random.default_rng(310)
    singular = []  # integer singular data: unbounded rays and exact minimizers on free sets
    for _ in range(60):
        A = rng.integers(-2, 3, size=(4, int(rng.integers(1, 4))))
        singular.append(((A @ A.T).astype(float), rng.integers(-2, 3, size=4).astype(float),
                         np.where(rng.random(4) < 0.5, -np.inf, -rng.integers(0, 3, size=4)),
                         np.where(rng.random(4) < 0.5, np.inf, rng.integers(0, 3, size=4))))
    groups = [singular, [case[:4] for case in ill_conditioned(rng, n=5)]]
    statuses = set()
    for cases in groups:
        D, c, lo, hi = (np.stack([np.asarray(x, float) for x in xs]) for xs in zip(*cases))
        a, b, u = (on_path(path, D, c, lo, hi) for path in ("interpreted", "compiled", "unrolled"))
        assert_same(a, b)
        assert_same(a, u)
        statuses |= set(a.status.tolist())
    assert {"solved", _codes.STATUS_TEXT[_kernel.UNBOUNDED]} <= statuses
    singles = [(D, c, lo, hi) for D, c, lo, hi, _ in SCALED.values()] + [
        (D0, C0 * 1e200, -1, 1),                                  # beyond 2^500: solved again scaled
        (D0, C0 * 1e-320, -1, 1),                                 # subnormal
        (np.diag([1e-10, 1.0]), [1e300, 1.0], -np.inf, np.inf),   # lam overflows
        (np.diag([1.0, -1.0]), [0.5, 0.5], -np.inf, np.inf)]      # indefinite
    for D, c, lo, hi in singles:
        a, b, u = (on_path(path, D, c, lo, hi) for path in ("interpreted", "compiled", "unrolled"))
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
            np.testing.assert_array_equal(getattr(a, name), getattr(u, name), err_msg=name)
        assert a.status == b.status == u.status
        statuses.add(a.status)
    assert len(statuses) >= 4
    # data the public entry refuses, straight to the kernel: non-finite, infeasible, beyond 2^500
    D = np.stack([D0, D0, D0 * 1e200, D0])
    c = np.stack([[np.nan, 0.0, 1.0], C0, C0, C0])
    lo, hi = np.array([[-1.0, 0, 0], [2, 0, 0], [-1, -1, -1], [np.nan, 0, 0]]), np.ones((4, 3))
    a, b, u = (on_path(path, D, c, lo, hi, 1e-12, 1e-8, 110, call=kernels.solve_batch)
               for path in ("interpreted", "compiled", "unrolled"))
    for p, q, r in zip(a, b, u):
        np.testing.assert_array_equal(p, q)
        np.testing.assert_array_equal(p, r)
    assert a[6].tolist() == [_kernel.NOT_FINITE, _kernel.INFEASIBLE, _kernel.RESCALE, _kernel.NOT_FINITE]


def test_interpreted_and_compiled_checks_agree(on_path):
    """Bit for bit is the property: the check of any backend's answer must not depend on the path it runs
    on."""
    rng = np.random.default_rng(320)
    n, N = 4, 90
    D = np.stack([random_box_lcp(rng, n)[0] for _ in range(3)])
    lo, hi = -rng.uniform(0, 1, (5, n)), rng.uniform(0, 1, (5, n))
    lo[:, 0], hi[:, 1] = -np.inf, np.inf
    c = rng.normal(size=(N, n))
    x = np.clip(rng.uniform(-1.2, 1.2, size=(N, n)), np.repeat(lo, N // 5, axis=0), np.repeat(hi, N // 5, axis=0))
    x[::5] = rng.uniform(-1.2, 1.2, size=(N // 5, n))  # inside and outside the box
    x[1::5] = fw.solve_box_lcp(D, c, lo, hi).lam[1::5]  # solutions
    x[::7, 2] = np.nan
    a, b = (on_path(path, D, c, lo, hi, x, call=kernels.check_batch) for path in ("interpreted", "compiled"))
    for u, v in zip(a, b):
        np.testing.assert_array_equal(u, v)
    assert np.isinf(a[3]).any() and np.isnan(a[3]).any() and (a[3] < 1e-3).any()


@pytest.mark.parametrize("threads", [2, 3])
def test_threaded_chunks_give_the_serial_bits(monkeypatch, threads):
    """Bit for bit is the property: threads only share out the chunks of a batch."""
    # grouped matrices (blocks of 9) and bounds (blocks of 4) straddle the chunks of 7
    rng = np.random.default_rng(330)
    n, N = 3, 252
    D = np.stack([random_box_lcp(rng, n)[0] for _ in range(N // 9)])
    bounds = [random_box_lcp(rng, n)[2:] for _ in range(N // 4)]
    lo, hi = np.stack([b[0] for b in bounds]), np.stack([b[1] for b in bounds])
    c = rng.normal(size=(N, n))
    x = np.clip(rng.normal(size=(N, n)), np.repeat(lo, 4, axis=0), np.repeat(hi, 4, axis=0))
    out = {}
    for workers in (1, threads):
        with using(Dispatch(Budgets(interpreted=0, chunk=7, parallel_min=1, threads=workers), record=True)) as d:
            out[workers] = (kernels.solve_batch(D, c, lo, hi, 1e-12, 1e-8, 110), kernels.check_batch(D, c, lo, hi, x))
    chunks = sorted((start, stop) for key, start, stop in d.runs if key[0] == "_solve_range")
    assert chunks == [(s, min(s + 7, N)) for s in range(0, N, 7)]  # every chunk once
    for u, v in zip(out[1][0] + out[1][1], out[threads][0] + out[threads][1]):
        np.testing.assert_array_equal(u, v)
    assert (out[1][0][6] == _kernel.SOLVED).all()


def test_lemke_on_threaded_chunks_gives_the_serial_bits(monkeypatch):
    """Lemke's batches (grouped matrices, blocks of 9, straddling the chunks of 7; bimatrix games
    among them) on 3 threads: the serial bits, every status and pivot count."""
    rng = np.random.default_rng(350)
    n, N = 4, 252
    A = rng.normal(size=(N // 9, n, n))
    M = A @ np.swapaxes(A, 1, 2) + 0.1 * np.eye(n)
    M[::5] = np.block([[np.zeros((2, 2)), rng.uniform(1, 2, (2, 2))], [rng.uniform(1, 2, (2, 2)), np.zeros((2, 2))]])
    q = rng.normal(size=(N, n))
    args = (M, q, lemke.bimatrix_split(M), 1e-11, lemke.max_pivots(n, None))
    out = {}
    for workers in (1, 3):
        with using(Dispatch(Budgets(interpreted=0, chunk=7, parallel_min=1, threads=workers), record=True)) as d:
            out[workers] = lemke.solve_lcp_batch(*args)
    assert run_sizes(d) == [7] * 36
    for u, v in zip(out[1], out[3]):
        np.testing.assert_array_equal(u, v)
    assert out[1][3].any() and (out[1][1] == lemke.SOLVED).mean() > 0.5


def test_the_figure_workers_lemke_check_has_the_types_of_the_object_friction_step(monkeypatch):
    """``reproduce``'s figure worker loads Lemke's kernel first where the disk cache holds it for the
    types its declaration gives (``jit.ahead``): those of the mixed solve's own calls."""
    from frictionwrench.solvers.mixed import solve_mixed

    seen, run = [], kernels.call_range
    monkeypatch.setattr(kernels, "call_range", lambda kernel, work, N, head, tail:
                        seen.append((*head, 0, N, *tail)) or run(kernel, work, N, head, tail))
    D = np.array([[[2.0, 0.5, 0.1], [0.5, 1.5, 0.2], [0.1, 0.2, 1.0]]])
    solve_mixed(D, np.array([[-1.0, 0.3, 0.2]]), np.array([[0.0, -np.inf, -0.5]]), np.array([[np.inf, np.inf, 0.5]]),
                np.array([0]), np.array([1]), np.array([0.2]))
    types = lambda args: tuple(lemke._solve_lcp_range.typeof_pyval(a) for a in args)  # noqa: E731
    kernel, example = jit.ahead("_solve_lcp_range")
    assert kernel is lemke._solve_lcp_range and len(seen) == 1 and types(seen[0]) == types(example)


def test_solves_compile_only_when_the_interpreted_work_would_cost_more():
    with using(cold_dispatch(interpreted=4 * 25 + 16)) as d:  # four problems of n = 3, one of n = 2
        for _ in range(6):
            fw.solve_box_lcp(D0, C0, -1, 1)
        assert run_sizes(d) == [1, 1]  # problems 5 and 6 compiled
        fw.solve_box_lcp(np.eye(2), [1.0, 2.0], -1, 1)  # another n, within the budget left: the generic
        assert run_sizes(d) == [1, 1, 1]                 # version compiled for n = 3 serves it
        d.compiled.clear()
        fw.solve_box_lcp(np.eye(2), [1.0, 2.0], -1, 1)  # (not compiled yet:) within the budget left
        assert run_sizes(d) == [1, 1, 1]
        fw.solve_box_lcp(D0, np.tile(C0, (3, 1)), -1, 1)  # beyond it: compiled from now on
        assert run_sizes(d) == [1, 1, 1, 3]
    assert kernels.current() is kernels.DEFAULT



def test_compiled_runs_every_kernel_compiled_and_restores_the_budget():
    """``solvers.compiled``: within the budget a cold process would interpret the box LCP and
    Lemke's kernel; inside it both run compiled, other threads still interpret, and afterwards
    (also after an error) the calling thread interprets again. The first (cold) ``reproduce``
    compiles both this way (``_compile_here``)."""
    import threading

    from frictionwrench.studies.figure_worker import _compile_here

    with using(cold_dispatch()) as d:
        _compile_here()
        assert d.interpreted_runs == [] and d.interpreted_work == 0
        assert {("_solve_range", 0), ("_solve_lcp_range", 0)} <= d.compiled
        assert d.budgets == Budgets()
        with pytest.raises(fw.InputError):
            fw.solvers.compiled(fw.solve_box_lcp, D0, C0, 1, -1)  # lo > hi
        d.compiled.clear()
        fw.solve_box_lcp(D0, C0, -1, 1)  # outside it: interpreted again
        assert d.interpreted_runs == ["_matrix_scales", "_solve_range"]

        def other_thread():             # runs while the main thread is inside compiled()
            d.compiled.clear()
            t = threading.Thread(target=fw.solve_box_lcp, args=(D0, C0, -1, 1))
            t.start()
            t.join()

        d.interpreted_runs.clear()
        fw.solvers.compiled(other_thread)
        assert d.interpreted_runs == ["_matrix_scales", "_solve_range"]


def test_the_version_per_n_is_compiled_once_the_generic_work_would_cost_more():
    versions = lambda d: [key[1] for key, _, _ in d.runs]  # noqa: E731
    c3, c2 = np.tile(C0, (100, 1)), np.ones((100, 2))
    with using(cold_dispatch(interpreted=0, unroll_after=100 * 25 * 2.5)) as d:  # 250 problems of n = 3
        for _ in range(3):
            fw.solve_box_lcp(D0, c3, -1, 1)
        assert versions(d) == [0, 0, 3]  # the third batch would cross it: the version for n = 3
        assert d.generic_work == {3: 200 * 25}
        fw.solve_box_lcp(np.eye(2), c2, -1, 1)  # each n counts its own work
        fw.solve_box_lcp(D0, c3[:1], -1, 1)  # compiled for n = 3 in this process: used from now on
        assert versions(d) == [0, 0, 3, 0, 3]
    # a new process (nothing compiled, no work) whose disk cache holds the version for n = 2
    d = Dispatch(Budgets(interpreted=0, unroll_after=100 * 25 * 2.5), cached=lambda kernel, args: args[-2] == (0, 0),
                 record=True)
    with using(d):
        fw.solve_box_lcp(np.eye(2), c2, -1, 1)
        fw.solve_box_lcp(D0, c3, -1, 1)
        fw.solve_box_lcp(np.ones((1, 12, 12)) + np.eye(12), np.ones((5, 12)), -1, 1)  # n > UNROLL_N: generic
    assert versions(d) == [2, 0, 0]
    assert d.on_disk == {("_solve_range", 2): True, ("_solve_range", 3): False}  # asked once per n


def test_lemke_interpreted_and_compiled_agree_bit_for_bit(on_path):
    """Bit for bit is the property: Lemke's kernel too may run interpreted for a process's first batches."""
    rng = np.random.default_rng(340)
    n, N = 4, 40
    D = np.stack([random_box_lcp(rng, n)[0] for _ in range(N)])
    A = rng.normal(size=(N, n, n))
    M = np.concatenate([D[:20], A[20:] @ np.swapaxes(A[20:], 1, 2) - 0.5 * np.eye(n)])  # PSD, then not
    q = rng.normal(size=(N, n))
    args = (M, q, lemke.bimatrix_split(M), 1e-11, lemke.max_pivots(n, None))
    a, b = (on_path(path, *args, call=lemke.solve_lcp_batch) for path in ("interpreted", "compiled"))
    for u, v in zip(a, b):
        np.testing.assert_array_equal(u, v)
    assert (a[1][:20] == lemke.SOLVED).all() and (a[1][20:] != lemke.SOLVED).any()
    lo, hi = -rng.uniform(0, 1, (N, n)), rng.uniform(0, 1, (N, n))
    lo[:, 0], hi[:, 1] = -np.inf, np.inf
    c = rng.normal(size=(N, n))
    box = lambda *a: fw.solve_box_lcp(*a, solver="lemke")  # noqa: E731
    a, b = (on_path(path, D, c, lo, hi, call=box) for path in ("interpreted", "compiled"))
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.found


RUN = ("import numpy as np, frictionwrench as fw; from pathlib import Path; import sys; "
       "from frictionwrench.solvers import kernels; "
       "r = fw.solve_box_lcp(np.eye(2), [0.5, -3.0], -1, 1); "
       "print(r.lam.tolist(), kernels.DEFAULT.interpreted_work, len(list(Path(sys.argv[1]).rglob('*.nb*'))), end=' '); "
       "r = fw.solve_box_lcp(np.eye(2), [[0.5, -3.0]] * 20000, -1, 1); "
       "print(r.found, len(list(Path(sys.argv[1]).rglob('_kernel._solve_range*.nbi'))))")


def test_a_single_solve_compiles_nothing_a_large_batch_compiles_a_warm_start_loads(tmp_path):
    def run():
        out = subprocess.run([sys.executable, "-c", RUN, str(tmp_path)], capture_output=True, text=True,
                             env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)})
        assert out.returncode == 0, out.stderr
        return out.stdout.strip()
    assert run() == "[-0.5, 1.0] 16 0 True 1"  # cold: interpreted, nothing compiled, then compiled
    assert run().startswith("[-0.5, 1.0] 0 ")  # warm: the cached kernel loaded for the single solve


def test_only_the_problems_that_need_it_go_to_the_complete_kernel(on_path, monkeypatch):
    """The kernel compiled without refinement and singular steps hands exactly its problems with a
    singular or ill-conditioned free block to the complete one, in one batch with the others: the
    same bits as the complete kernel alone (interpreted), and well-conditioned batches never reach it."""
    rng = np.random.default_rng(311)
    again = []
    complete = Dispatch._complete
    monkeypatch.setattr(Dispatch, "_complete", lambda self, rows, *a: again.append(rows) or complete(self, rows, *a))
    A = rng.normal(size=(40, 4, 4))
    D = A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(4)
    B = rng.integers(-2, 3, size=(40, 4, 2)).astype(float)
    D[::2] = B[::2] @ np.swapaxes(B[::2], 1, 2)                      # every other one singular
    c = rng.normal(size=(40, 4))
    lo, hi = -rng.uniform(0.1, 2, (40, 4)), rng.uniform(0.1, 2, (40, 4))
    a, b = (on_path(path, D, c, lo, hi) for path in ("interpreted", "compiled"))
    assert_same(a, b)
    assert len(again) == 1 and np.array_equal(again[0], np.arange(0, 40, 2))   # the singular ones
    again.clear()
    on_path("compiled", D[1::2], c[1::2], lo[1::2], hi[1::2])
    assert again == []
