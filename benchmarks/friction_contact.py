"""Friction-contact solvers side by side on both Siconos collections (issue 28).

Problems: every file of ``tests/data/fc2d-siconos`` and ``tests/data/fc3d-siconos``. Solvers, in
one run: every frictionwrench backend (the 2-D ones through the public 2-D solver as it is on
this branch; ``convex`` is Clarabel on the convex relaxation, a different model), Siconos' own
``fc2d``/``fc3d`` solvers (Debian's ``python3-siconos``, run by the system's Python in a
subprocess on the same files: ``_siconos_fc.py``), Pinocchio's ``ADMMConstraintSolver`` and
``PGSConstraintSolver`` (3-D). One error function for all, computed from each solver's ``r``:
Acary-Bremond-Huber's ``||F(r)|| / ||q||`` and frictionwrench's row-wise residual. Times: median
of up to 5 calls after one untimed call (frictionwrench, Pinocchio), one driver call
(Siconos). Then a Dolan-More performance profile at ABH error <= 1e-8 and the issue's targets.

Writes ``benchmarks/results/friction_contact.md`` and ``friction_contact.png``. Run:
``python benchmarks/friction_contact.py`` (about ten minutes).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(Path(__file__).parent), str(ROOT / "tests")]
from _machine import machine_report, median_time, publish, revision  # noqa: E402
from helpers import pin_solve_3d  # noqa: E402

from frictionwrench import read_siconos_friction_contact, solve_friction_contact  # noqa: E402
from frictionwrench.solvers.fc2d._core import coulomb_residual as residual_2d  # noqa: E402
from frictionwrench.solvers.fc3d import _core as core3  # noqa: E402

PROFILE_TOL = 1e-8
FW = {2: [None, "nsgs", "lemke", "enumerate", "convex"], 3: [None, "nsgs", "newton", "fixed_point", "convex"]}
SICONOS_TOL, SICONOS_MAX_ITER = 1e-10, 2000


def errors(p, r):
    """``(ABH error, row-wise residual)`` of ``r`` for the problem ``p`` (2-D or 3-D)."""
    r = np.asarray(r, float)
    if not np.all(np.isfinite(r)):
        return np.inf, np.inf
    if p.dimension == 3:
        return core3.abh_error(p.M, p.q, p.mu, r), core3.coulomb_residual(p.M, p.q, p.mu, r)
    u = p.M @ r + p.q
    R, U = r.reshape(-1, 2), u.reshape(-1, 2)
    from frictionwrench.solvers.cone import project_cone
    v_n = R[:, 0] - U[:, 0] - p.mu * np.abs(U[:, 1])
    p_n, p_t = project_cone(v_n, R[:, 1] - U[:, 1], p.mu)
    F = np.hypot(np.linalg.norm(R[:, 0] - p_n), np.linalg.norm(R[:, 1] - p_t))
    return float(F / max(np.linalg.norm(p.q), 1e-300)), residual_2d(p.M, p.q, p.mu, r)


def applies(solver, p):
    n = p.n_contacts
    return not ((solver == "enumerate" and n > 6) or (solver == "lemke" and n > 700))


def frictionwrench_rows(p):
    rows = []
    for solver in FW[p.dimension]:
        if not applies(solver, p):
            continue
        try:
            first = solve_friction_contact(p, solver=solver)
        except Exception as exc:  # noqa: BLE001 -- refused (nonsymmetric M for convex): reported
            rows.append((f"fw {solver or 'default'}", np.nan, np.inf, np.inf, f"refused: {str(exc)[:50]}"))
            continue
        repeats = int(np.clip(2.0 / max(first.seconds, 1e-6), 1, 5))
        t, res = median_time(lambda: solve_friction_contact(p, solver=solver), repeats)
        abh, row = errors(p, res.r)
        label = "fw " + (solver or "default") + (" (Clarabel, relaxation)" if solver == "convex" else "")
        rows.append((label, t, abh, row, res.solver if solver is None else res.status[:40]))
    return rows


def pinocchio_rows(path):
    """Pinocchio's ADMM and PGS on the file ``path``, in a process of their own: Pinocchio 4 overflows
    its stack on the largest problems (a segfault, RockPile_tob1), which is then reported as a row."""
    import concurrent.futures
    import multiprocessing

    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        try:
            return pool.submit(_pinocchio_rows, str(path)).result()
        except concurrent.futures.process.BrokenProcessPool:
            return [(f"pinocchio {kind}", np.nan, np.inf, np.inf, "crashed (Pinocchio's process died)")
                    for kind in ("ADMM", "PGS")]


def _pinocchio_rows(path):
    p = read_siconos_friction_contact(path)
    rows = []
    for kind in ("admm", "pgs"):
        pin_solve_3d(p.M, p.q, p.mu, kind, max_iterations=20)    # warm-up
        t, (r, converged) = median_time(lambda: pin_solve_3d(p.M, p.q, p.mu, kind), 3)
        abh, row = errors(p, r)
        rows.append((f"pinocchio {kind.upper()}", t, abh, row, "converged" if converged else "not converged"))
    return rows


def siconos_rows(paths):
    """Siconos' solvers on every file: ``{path: [rows]}`` (empty where Siconos is not installed)."""
    cmd = ["/usr/bin/python3", str(Path(__file__).parent / "_siconos_fc.py"), str(SICONOS_TOL),
           str(SICONOS_MAX_ITER), "1", *map(str, paths)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=3600).stdout
    except (OSError, subprocess.TimeoutExpired):
        return {}
    found = {}
    for line in out.splitlines():
        d = json.loads(line)
        found.setdefault(d["file"], []).append(d)
    return found


def siconos_version():
    try:
        return subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-siconos"], capture_output=True,
                              text=True).stdout or "(absent)"
    except OSError:
        return "(absent)"


def profile(table, taus):
    """Dolan-More: per solver, the fraction of problems solved (ABH <= PROFILE_TOL) within a factor
    tau of the fastest solver on that problem."""
    solvers = sorted({s for rows in table.values() for s, *_ in rows})
    best = {}
    for name, rows in table.items():
        ok = [t for s, t, abh, *_ in rows if abh <= PROFILE_TOL and np.isfinite(t)]
        best[name] = min(ok) if ok else None
    out = {}
    for s in solvers:
        ratios = []
        for name, rows in table.items():
            hit = [t for s2, t, abh, *_ in rows if s2 == s and abh <= PROFILE_TOL and np.isfinite(t)]
            ratios.append(hit[0] / best[name] if hit and best[name] else np.inf)
        out[s] = [float(np.mean(np.array(ratios) <= tau)) for tau in taus]
    return out


def plot(prof, taus, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 5))
    for s, frac in prof.items():
        ax.step(taus, frac, where="post", label=s, lw=2 if s == "fw default" else 1)
    ax.set_xscale("log")
    ax.set_xlabel("tau (time relative to the fastest solver on the problem)")
    ax.set_ylabel(f"fraction of problems solved (ABH error <= {PROFILE_TOL:g})")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    files = sorted((ROOT / "tests/data/fc2d-siconos").glob("*.dat")) + sorted((ROOT / "tests/data/fc3d-siconos").glob("*.dat"))
    sic = siconos_rows(files)
    table = {}
    for path in files:
        p = read_siconos_friction_contact(path)
        rows = frictionwrench_rows(p)
        for d in sic.get(str(path), []):
            if "r" in d:
                abh, row = errors(p, d["r"])
                rows.append((f"siconos {d['solver']}", d["seconds"], abh, row, f"info {d['info']}"))
        if p.dimension == 3:
            rows += pinocchio_rows(path)
        table[path.name] = rows
        print(path.name, "done", file=sys.stderr, flush=True)
    lines = ["# Friction-contact solvers side by side (2-D and 3-D Siconos collections)", "",
             "Written by `python benchmarks/friction_contact.py`. " + machine_report(("numpy", "scipy", "numba", "clarabel", "pin")),
             f"Siconos {siconos_version()} (Debian python3-siconos, system Python); load average before the run: "
             f"{os.getloadavg()[0]:.2f}; frictionwrench at {revision(ROOT)}.", "",
             f"Error: Acary-Bremond-Huber `||F(r)|| / ||q||` and frictionwrench's row-wise residual, both computed "
             f"here from each solver's `r`. Siconos: tolerance {SICONOS_TOL:g} on its own error, at most "
             f"{SICONOS_MAX_ITER} iterations; Pinocchio: tolerances 1e-10, at most 10000 iterations.", ""]
    for name, rows in table.items():
        lines += [f"## {name}", "", "| solver | time (s) | ABH error | row residual | note |", "|---|---|---|---|---|"]
        lines += [f"| {s} | {t:.3g} | {abh:.1e} | {row:.1e} | {note} |" for s, t, abh, row, note in rows]
        lines.append("")
    taus = [1, 2, 5, 10, 100, 1000]
    prof = profile(table, taus)
    lines += [f"## Performance profile (Dolan-More, ABH error <= {PROFILE_TOL:g}, {len(table)} problems)", "",
              "| solver | " + " | ".join(f"tau={t}" for t in taus) + " |", "|---|" + "---|" * len(taus)]
    lines += [f"| {s} | " + " | ".join(f"{f:.2f}" for f in frac) + " |" for s, frac in prof.items()]
    fine = np.logspace(0, 3, 200)
    plot(profile(table, fine), fine, Path(__file__).parent / "results" / "friction_contact.png")
    lines += ["", "![profile](friction_contact.png)", "", "## Targets", ""]
    unsolved = [n for n, rows in table.items() if not any(s == "fw default" and row <= 1e-10 for s, _, _, row, _ in rows)]
    lines.append(f"- default at row residual <= 1e-10: {len(table) - len(unsolved)} of {len(table)} problems; not: "
                 + (", ".join(f"{n} (best peer ABH error {min(a for s, _, a, _, _ in table[n] if not s.startswith('fw')):.1e})"
                             for n in unsolved) or "none"))
    big = []
    for name, rows in table.items():
        p_n = read_siconos_friction_contact(next(f for f in files if f.name == name)).n_contacts
        peers = [t for s, t, abh, *_ in rows if not s.startswith("fw") and abh <= PROFILE_TOL]
        mine = [t for s, t, *_ in rows if s == "fw default"]
        if p_n >= 50:
            big.append((name, p_n, mine[0], min(peers) if peers else None))
    for name, n, t, peer in big:
        lines.append(f"- {name} ({n} contacts): default {t:.3g} s, fastest peer at {PROFILE_TOL:g}: "
                     + (f"{peer:.3g} s (ratio {t / peer:.2f})" if peer else "none reaches it"))
    ratios = [t / peer for _, _, t, peer in big if peer]
    if ratios:
        lines.append(f"- median ratio default / fastest peer over the {len(ratios)} problems with >= 50 contacts "
                     f"that a peer solves: {np.median(ratios):.2f} (target <= 1)")
    publish(lines, "friction_contact")


if __name__ == "__main__":
    main()
