"""Accuracy of the scenario 2 maxima on the 2-joint case study (784 configurations).

Compares the default ``maxima(system, method="sampled")`` with a reference: the larger of a brute-force
grid (2048 angles x 64 rings over the torque ellipse, no refinement) and a dense run of
the same method (1440 directions x 32 rings, 8 refined starts). Writes
``benchmarks/results/maxima_accuracy.md``. Run: ``python benchmarks/maxima_accuracy.py``.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report  # noqa: E402

import frictionwrench as fw  # noqa: E402


def brute_grid(systems, n_ang=2048, n_rad=64, chunk=8):
    psi, omega = [], []
    ang = 2 * np.pi * np.arange(n_ang) / n_ang
    ball = (np.arange(1, n_rad + 1)[:, None, None] / n_rad * np.stack([np.cos(ang), np.sin(ang)], 1)).reshape(-1, 2)
    for k in range(0, len(systems), chunk):
        for s in systems[k:k + chunk]:
            tau = np.linalg.solve(np.linalg.cholesky(s.W).T, ball.T).T
            res = fw.solve_box_lcp(s.D, s.c(tau), s.lo, s.hi)
            assert res.found
            lam = res.lam
            psi.append(np.einsum("si,ij,sj->s", lam, s.D, lam).max())
            a = lam @ s.G.T / np.diag(s.I_obj)
            omega.append(np.einsum("sr,rt,st->s", a, s.I_obj, a).max())
    return np.array(psi), np.array(omega)


def main():
    problem = fw.load_problem("reyes2017")
    task = problem.task
    q = np.hstack([np.zeros((len(problem.grid()), 3)), np.radians(problem.grid())])
    batch = fw.ContactSystem.assemble(task, q, 2)
    systems = [batch[k] for k in range(len(batch))]
    t0 = time.perf_counter()
    default = fw.maxima(batch, method="sampled")
    t_default = time.perf_counter() - t0
    dense = fw.maxima(batch, method="sampled", n_directions=1440, n_radii=32, refine=8)
    t1 = time.perf_counter()
    gp, go = brute_grid(systems)
    t_grid = time.perf_counter() - t1
    lines = ["# Scenario 2 maxima: accuracy on the case study (784 configurations)", "",
             machine_report(), "",
             "| metric | max relative deficit vs reference | median | configurations > 1e-6 | "
             "configurations > 1e-3 | default above brute grid |", "|---|---|---|---|---|---|"]
    for name, key, grid in (("Psi_max", "psi_max", gp), ("Omega_max", "omega_max", go)):
        d = np.array([getattr(m, key) for m in default])
        ref = np.maximum(np.array([getattr(m, key) for m in dense]), grid)
        deficit = (ref - d) / ref
        lines.append(f"| {name} | {deficit.max():.2e} | {np.median(deficit):.1e} | {(deficit > 1e-6).sum()} | "
                     f"{(deficit > 1e-3).sum()} | {(d >= grid * (1 - 1e-12)).sum()} of {len(d)} |")
    interior = [np.sqrt(m.tau_psi_max @ s.W @ m.tau_psi_max) for m, s in zip(default, systems)]
    lines += ["", f"Largest maximizer radius below 1 (interior maxima of Psi): "
              f"{sum(r < 1 - 1e-9 for r in interior)} of {len(interior)} configurations.",
              f"Time: default method {t_default:.1f} s for 784 configurations "
              f"({default[0].evaluations} box-LCP solves each); brute grid {t_grid:.1f} s."]
    text = "\n".join(lines) + "\n"
    out = Path(__file__).parent / "results" / "maxima_accuracy.md"
    out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
