"""Accuracy and speed of the sweep's scenario 2 settings (frictionwrench.studies.sweep.SAMPLING).

2 joints: all 784 configurations of the case study; 4 joints: 200 random configurations
of the 10^4 (seeded). Reference per configuration: the larger of a dense run of the same
method (2 joints: 720 directions x 16 rings, 4 joints: 3000 directions x 8 rings; 6 refined
starts, compass search down to 1e-10) and, for 2 joints, a brute-force grid of 2048 angles
x 64 rings without refinement. Writes ``benchmarks/results/sweep_accuracy.md``.
Run: ``python benchmarks/sweep_accuracy.py``.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report  # noqa: E402

import frictionwrench as fw  # noqa: E402
from frictionwrench.studies.sweep import SAMPLING  # noqa: E402


def brute_grid(batch, n_ang=2048, n_rad=64):
    ang = 2 * np.pi * np.arange(n_ang) / n_ang
    ball = (np.arange(1, n_rad + 1)[:, None, None] / n_rad * np.stack([np.cos(ang), np.sin(ang)], 1)).reshape(-1, 2)
    psi, omega = [], []
    Ioi = np.linalg.inv(batch.I_obj)
    for k in range(len(batch)):
        T = np.linalg.inv(np.linalg.cholesky(batch.W[k])).T
        res = fw.solve_box_lcp(batch.D[k], (ball @ T.T) @ batch.C[k].T, batch.lo[k], batch.hi[k])
        assert res.found
        a = res.lam @ batch.G[k].T @ Ioi.T
        psi.append(np.einsum("si,ij,sj->s", res.lam, batch.D[k], res.lam).max())
        omega.append(np.einsum("sr,rt,st->s", a, batch.I_obj, a).max())
    return np.array(psi), np.array(omega)


def main():
    lines = ["# Sweep settings for scenario 2: accuracy against a dense reference", "", machine_report(), ""]
    lines += ["| joints | configurations | settings | evaluations / configuration | ms / configuration | "
              "metric | max relative deficit | median | > 1e-6 | > 1e-3 | > 1e-2 |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, n_conf, dense in (("reyes2017", None, dict(n_directions=720, n_radii=16, refine=6)),
                                ("reyes2017_4joint", 200, dict(n_directions=3000, n_radii=8, refine=6))):
        p = fw.load_problem(name)
        joints = p.grid()
        if n_conf is not None:
            joints = joints[np.sort(np.random.default_rng(0).choice(len(joints), n_conf, replace=False))]
        q = np.hstack([np.zeros((len(joints), 3)), np.radians(joints)])
        batch = fw.ContactSystem.assemble(p.task, q, 2)
        n_a = joints.shape[1]
        fw.maxima(fw.ContactSystem.assemble(p.task, q[:2], 2), method="sampled", **SAMPLING[n_a])   # compile
        t0 = time.perf_counter()
        got = fw.maxima(batch, method="sampled", **SAMPLING[n_a])
        t = time.perf_counter() - t0
        ref = fw.maxima(batch, method="sampled", **dense)
        grid = brute_grid(batch) if n_a == 2 else (ref.psi_max, ref.omega_max)
        for metric, g in (("psi_max", grid[0]), ("omega_max", grid[1])):
            mine = getattr(got, metric)
            best = np.maximum.reduce([getattr(ref, metric), g, mine])
            d = (best - mine) / best
            lines.append(f"| {n_a} | {len(joints)} | {SAMPLING[n_a]} | {got.evaluations} | {1e3 * t / len(joints):.2f} | "
                         f"{metric} | {d.max():.2e} | {np.median(d):.1e} | {(d > 1e-6).sum()} | {(d > 1e-3).sum()} | "
                         f"{(d > 1e-2).sum()} |")
        print("\n".join(lines[-2:]), flush=True)
    lines += ["", "Deficit: (reference - sweep value) / reference, the reference being the largest value any of "
              "the methods found (the sweep's own value included), so it is >= 0.", ""]
    text = "\n".join(lines) + "\n"
    (Path(__file__).parent / "results" / "sweep_accuracy.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
