"""Contact-system assembly: one vectorized ``ContactSystem.assemble`` for K configurations.

Times the batch assembly (scenario 2, the paper's links, wheels on every link but the
contact link) for K = 784 (the case study's grid) and K = 10^4 configurations and 3, 5
and 9 links, against a loop of single assemblies; checks beside it that the batch equals
the single assemblies and that a base at 1e15 m gives the matrices of a base at 0.
Writes ``benchmarks/results/assembly.md``. Run: ``python benchmarks/assembly.py``.
"""

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish  # noqa: E402

import frictionwrench as fw  # noqa: E402


def best_time(fn, repeats):
    """Smallest wall time of ``repeats`` calls (s): the least disturbed by other load on the machine."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    rng = np.random.default_rng(0)
    lines = ["# Contact-system assembly: a batch of K configurations", "", machine_report(),
             f"Load average at the start (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}; "
             "times are the best of 15 calls.", "",
             "| links | K | batch assembly (ms) | per configuration (us) | loop of single assemblies, per "
             "configuration (us) | batch vs single, max rel. diff of D, C, W | base at 1e15 m vs 0, max abs. diff |",
             "|---|---|---|---|---|---|---|"]
    for n_links in (3, 5, 9):
        task = fw.PushingTask(fw.Snake.uniform(n_links, 0.15, 1.0, 0.002), fw.RigidObject(100.0, 0.2), mu=0.1)
        for K in (784, 10_000):
            q = np.hstack([np.zeros((K, 3)), rng.uniform(-2.356, 2.356, (K, n_links - 1))])
            q[:, 2] = rng.uniform(-np.pi, np.pi, K)
            t_batch = best_time(lambda: fw.ContactSystem.assemble(task, q, 2), 15)
            batch = fw.ContactSystem.assemble(task, q, 2)
            sub = np.arange(0, K, K // 50)
            t_single = best_time(lambda: [fw.ContactSystem.assemble(task, q[k], 2) for k in sub], 3) / sub.size
            diff = 0.0
            for k in sub:
                s = fw.ContactSystem.assemble(task, q[k], 2)
                for name in ("D", "C", "W"):
                    a, b = getattr(batch, name)[k], getattr(s, name)
                    diff = max(diff, np.abs(a - b).max() / np.abs(b).max())
            far = q.copy()
            far[:, :2] += 1e15
            moved = fw.ContactSystem.assemble(task, far, 2)
            shift = max(np.abs(getattr(moved, n) - getattr(batch, n)).max() for n in ("D", "C", "W"))
            lines.append(f"| {n_links} | {K} | {t_batch * 1e3:.2f} | {t_batch / K * 1e6:.2f} | {t_single * 1e6:.0f} | "
                         f"{diff:.1e} | {shift:.1e} |")
            print(lines[-1], flush=True)
    publish(lines, "assembly")


if __name__ == "__main__":
    main()
