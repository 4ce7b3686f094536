"""Speed and accuracy of every box-LCP backend on the same contact-force problems.

For n = 3, 5, 9 contact rows (snakes of 3, 5, 9 links: 2, 4, 8 joints; the object of
the case study, scenario 2): configurations (n = 3: the 784 of the paper's grid;
otherwise random ones) and torque samples uniform over each configuration's
ellipsoid ``tau^T W tau <= 1`` (eq. 34). Every available backend solves the same
problems (the slow ones the first few: column "instances"), plus ``daqp`` called
directly per instance from Python, the reference of the speed targets. A second
table times the whole contact-force pipeline per configuration (assembly of the
contact system, the solve of its samples and the post-processing of
``solve_contact``). ``exact`` is timed in the kernel version a sustained workload gets, the one
compiled for each ``n`` (``Budgets.unroll_after`` set to 0: every batch crosses the threshold
beyond which a process compiles it; a short run stays on the generic version, 1.1x to 1.5x
slower, ``benchmarks/results/kernel_paths.md``). Then the first call of ``exact`` in two fresh processes sharing
a new numba cache directory: the first compiles, the second loads the cache.

Writes ``benchmarks/results/solvers.md``. Run: ``python benchmarks/solvers.py``
(about two minutes on 2 cores; ``--quick`` for a smoke run).
"""

import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(Path(__file__).parent)]  # this checkout's frictionwrench
from _machine import machine_report, median_time, publish  # noqa: E402

import frictionwrench as fw  # noqa: E402
from frictionwrench.solvers import kernels, registry  # noqa: E402

QUICK = "--quick" in sys.argv
SIZES = {3: (784, 128), 5: (200, 500), 9: (200, 500)}   # n -> (configurations, samples each)
BUDGET = 0.3 if QUICK else 2.0                           # seconds per slow backend and table
REPEATS = 2 if QUICK else 7                              # runs of the batch solvers (median)
PACKAGES = ("numpy", "scipy", "numba", "daqp", "cvxpy", "clarabel", "osqp", "qpsolvers", "quadprog",
            "proxsuite", "piqp", "highspy", "scs")


def task(n_links):
    """The case study's object and friction on a uniform snake of ``n_links`` links, with a
    wheel on every link but the contact link: ``n_links`` contact rows."""
    base = fw.load_problem("reyes2017").task
    return base.with_(snake=fw.Snake.uniform(n_links, 0.15, 1.0, 0.002))


def systems(n, rng):
    n_conf, _ = SIZES[n]
    if n == 3:
        problem = fw.load_problem("reyes2017")
        joints = problem.grid()
        t = problem.task
    else:
        t = task(n)
        joints = rng.uniform(-135, 135, size=(n_conf, n - 1))
    if QUICK:
        joints = joints[:: max(1, len(joints) // 20)]
    return [fw.ContactSystem.assemble(t, t.snake.configuration(np.radians(j)), 2) for j in joints], t


def torques(system, n_samples, rng):
    """Uniform samples of the ellipsoid ``tau^T W tau <= 1`` (N m)."""
    n_a = system.W.shape[0]
    x = rng.normal(size=(n_samples, n_a))
    x *= (rng.random(n_samples) ** (1 / n_a) / np.linalg.norm(x, axis=1))[:, None]
    return np.linalg.solve(np.linalg.cholesky(system.W).T, x.T).T


def daqp_direct(D, c, lo, hi):
    """``daqp.solve(H, f, A, bupper, blower, sense)`` once per problem from Python (the speed
    reference), its leanest call: arrays prepared before the loop (contiguous rows, no general
    constraints, infinite bounds as +-1e30, the sense flags given)."""
    import daqp

    N, n = c.shape
    gd, gb = N // D.shape[0], N // lo.shape[0]
    Ds = [np.ascontiguousarray(d) for d in D]
    up = [np.ascontiguousarray(b) for b in np.where(np.isfinite(hi), hi, 1e30)]
    low = [np.ascontiguousarray(b) for b in np.where(np.isfinite(lo), lo, -1e30)]
    cs = np.ascontiguousarray(c)
    A, sense = np.zeros((0, n)), np.zeros(n, dtype=np.int32)
    lam = np.empty((N, n))
    flags = np.empty(N, dtype=int)
    for k in range(N):
        lam[k], _, flags[k], _ = daqp.solve(Ds[k // gd], cs[k], A, up[k // gb], low[k // gb], sense)
    status = np.where(flags == 1, "solved", np.char.add("daqp exitflag ", flags.astype(str))).astype(object)
    return lam, status


def count_for(per_problem, N):
    return int(min(N, max(20, BUDGET / max(per_problem, 1e-9))))


def lcp_table(n, D, c, lo, hi, names):
    N = c.shape[0]
    g = N // D.shape[0]
    ref = fw.solve_box_lcp(D, c, lo, hi)
    assert ref.found
    rows = []
    for name in ["daqp (direct)"] + names:
        if name in ("exact", "lemke"):
            fw.solve_box_lcp(D[:1], c[:g], lo[:1], hi[:1], solver=name)  # load the compiled kernel
            m = N if name == "exact" else min(N, 20000) // g * g
            t, res = median_time(lambda: fw.solve_box_lcp(D[: m // g], c[:m], lo[: m // g], hi[: m // g], solver=name),
                           REPEATS)
            lam, ok, rel = res.lam, res.success, res.relative_residual
        else:
            def run(m):  # the first m problems, whole configurations (D shared as in real use)
                k = -(-m // g)
                Dm, cm, lom, him = D[:k], c[: k * g], lo[:k], hi[:k]
                if name == "daqp (direct)":
                    lam, status = daqp_direct(Dm, cm, lom, him)
                    chk = registry.judge(Dm, cm, lom, him, lam, status, name)
                    return chk
                return fw.solve_box_lcp(Dm, cm, lom, him, solver=name)
            t20, _ = median_time(lambda: run(g), 1)
            m = count_for(t20 / g, N)
            # the speed reference is timed as a median of 3 runs, like the batch kernels
            t, res = median_time(lambda: run(m), 3 if name == "daqp (direct)" or m >= N else 1)
            lam, ok, rel = res.lam, res.success, res.relative_residual
        err = np.nanmax(np.abs(lam - ref.lam[: len(lam)]), initial=0.0) if name != "exact" else 0.0
        rows.append((name, len(lam), t / len(lam), err, float(np.nanmax(rel)), int((~ok).sum())))
    return rows


def pipeline_table(n, syss, names, rng):
    _, n_samples = SIZES[n]
    taus = [torques(s, n_samples, rng) for s in syss]
    t_ = task(n) if n != 3 else fw.load_problem("reyes2017").task

    def run(name, k):
        fell_back = 0
        for s, tau in zip(syss[:k], taus[:k]):
            system = fw.ContactSystem.assemble(t_, s.q, 2)
            if name == "daqp (direct)":
                daqp_direct(system.D[None], system.c(tau), system.lo[None], system.hi[None])
            else:
                fell_back += fw.solve_contact(system, tau, solver=name).solver != name
        return fell_back

    rows = []
    for name in ["daqp (direct)"] + names:
        t1, _ = median_time(lambda: run(name, 1), 1)
        k = min(len(syss), max(1, int(BUDGET / max(t1, 1e-9))))
        t, fell_back = median_time(lambda: run(name, k), 1 if k < len(syss) else min(REPEATS, 3))
        rows.append((name, k, t / k, fell_back))
    return rows, n_samples


def fmt_lcp(rows):
    best = min(r[2] for r in rows)
    lines = ["| backend | instances | median µs/problem | problems/s | × fastest | max abs(lam - lam_exact) "
             "| max rel. residual | failures |", "|---|---|---|---|---|---|---|---|"]
    for name, m, t, err, rel, fail in sorted(rows, key=lambda r: r[2]):
        lines.append(f"| {name} | {m} | {t * 1e6:.3g} | {1 / t:.3g} | {t / best:.3g} | "
                     f"{'reference' if name == 'exact' else f'{err:.1e}'} | {rel:.1e} | {fail} |")
    return lines


def fmt_pipe(rows, n_samples):
    best = min(r[2] for r in rows)
    lines = [f"| backend | configurations | ms per configuration ({n_samples} torques) | configurations/s "
             "| × fastest | fell back to exact |", "|---|---|---|---|---|---|"]
    for name, k, t, fell_back in sorted(rows, key=lambda r: r[2]):
        lines.append(f"| {name} | {k} | {t * 1e3:.3g} | {1 / t:.3g} | {t / best:.3g} | "
                     f"{'-' if name == 'daqp (direct)' else fell_back} |")
    return lines


FIRST_CALL = """
import time; t0 = time.perf_counter()
import numpy as np, frictionwrench as fw
fw.solve_box_lcp(np.eye(3), np.ones((4, 3)), -1.0, 1.0)        # interpreted (nothing compiled)
fw.solve_box_lcp(np.eye(3), np.ones((10000, 3)), -1.0, 1.0)    # compiled, on threads
print(time.perf_counter() - t0)
"""


def first_calls():
    """Seconds of import + first ``exact`` call in two fresh processes with a new cache dir."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        return [float(subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True,
                                     text=True, check=True).stdout.split()[-1]) for _ in range(2)]


def main():
    warnings.filterwarnings("ignore")
    import numba

    # exact's kernel as a sustained workload runs it: the version compiled for each n (a process
    # compiles it once its work at that n exceeds unroll_after; here the first batch does)
    kernels.DEFAULT.budgets.unroll_after = 0
    rng = np.random.default_rng(2017)
    names = fw.available_solvers()
    names.remove("enumerate")
    load = os.getloadavg()
    out = ["# Box-LCP backends: speed and accuracy on the contact-force problems", "",
           machine_report(PACKAGES) + f"; numba threads {numba.get_num_threads()}; "
           f"load average at start {load[0]:.1f} (the machine is shared)", "",
           "Same instances for every backend (scenario 2, torque samples uniform over each "
           "configuration's ellipsoid). `exact` and `lemke` are batched compiled kernels (`exact` "
           "on all instances, timed as the median of repeated runs, in its kernel version compiled for each "
           "n, the one a sustained workload gets: `Budgets.unroll_after` set to 0); the others run once per "
           "problem from Python and are timed on the first `instances` problems within a time "
           "budget. `daqp (direct)` is `daqp.solve` called per instance from Python: the "
           "reference of the speed targets. Accuracy against `exact`; relative residual = "
           "the largest row-wise residual (each row against its own terms and bounds), computed "
           "by frictionwrench; a failure is a status other than solved, including answers above "
           "the backend's acceptance or forward-error tolerance.", ""]
    summary, combined = [], {}
    for n in SIZES:
        syss, _ = systems(n, rng)
        _, n_samples = SIZES[n]
        D = np.stack([s.D for s in syss])
        lo, hi = np.stack([s.lo for s in syss]), np.stack([s.hi for s in syss])
        c = np.concatenate([s.c(torques(s, n_samples, rng)) for s in syss])
        rows = lcp_table(n, D, c, lo, hi, names)
        assert ("_solve_range", n) in kernels.DEFAULT.compiled  # exact ran its version for this n
        t = {r[0]: r[2] for r in rows}
        for name, m, tt, err, _, fail in rows:
            combined.setdefault(name, {})[n] = (tt, err, fail, m)
        ratio = t["daqp (direct)"] / t["exact"]
        target = 100 if n == 3 else 20
        summary.append(f"- n = {n}: exact {t['exact'] * 1e9:.0f} ns/problem, daqp direct "
                       f"{t['daqp (direct)'] * 1e6:.1f} µs/problem: ratio {ratio:.0f} (target >= {target}: "
                       f"{'met' if ratio >= target else 'NOT met'})")
        out += [f"## n = {n} ({n} links, {n - 1} joints): {len(syss)} configurations x {n_samples} "
                f"torques = {c.shape[0]} problems", ""] + fmt_lcp(rows) + [""]
        prow, ns = pipeline_table(n, syss, names, rng)
        out += [f"Whole pipeline per configuration: `ContactSystem.assemble` + `solve_contact` of {ns} "
                "torques (its default `fallback=True` re-solves a configuration with `exact` when the "
                "backend fails on one of them: last column); `daqp (direct)`: assembly + the daqp "
                "loop, no post-processing.", ""]
        out += fmt_pipe(prow, ns) + [""]
        print("\n".join(out[-len(prow) - 8:]), flush=True)
    out += ["## Summary: µs per problem (largest abs(lam - lam_exact); failures / instances)", "",
            "| backend | " + " | ".join(f"n = {n}" for n in SIZES) + " |", "|---" * (len(SIZES) + 1) + "|"]
    for name in sorted(combined, key=lambda k: combined[k][3][0]):
        cells = [f"{tt * 1e6:.3g} ({'ref.' if name == 'exact' else f'{err:.0e}'}; {fail}/{m})"
                 for tt, err, fail, m in (combined[name][n] for n in SIZES)]
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    out.append("")
    first = first_calls()
    out += ["## Speed targets (exact vs daqp called directly, same instances, same run)", ""] + summary + [
        "", f"First call of `exact` (import + solve) in two fresh processes sharing a new numba cache "
        f"directory: {first[0]:.2f} s (compiles and writes the cache), then {first[1]:.2f} s (loads it).", ""]
    publish(out[:-1], "solvers", not QUICK)


if __name__ == "__main__":
    main()
