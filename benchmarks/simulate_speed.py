"""Steps per second of ``frictionwrench.simulate`` (issue 26): one 2-joint simulation, one 9-link
simulation, and a batch of 10^3 simulations on one and on two threads, side by side in one run.

Also the reference engine (every step's contact problem solved by ``solve_box_lcp`` from Python) on
the 2-joint case, for scale. Medians of repeated runs after a warm-up (compiled kernels loaded).
Writes ``benchmarks/results/simulate_speed.md``. Run: ``python benchmarks/simulate_speed.py``
(``--quick``: fewer repeats and a batch of 200, not written).
"""

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import in_turn, machine_report, median_time, publish, revision  # noqa: E402

import frictionwrench as fw  # noqa: E402
from frictionwrench.simulation.batch import simulate_batch  # noqa: E402

TAU2 = np.array([0.05, -0.02])


def reyes():
    return fw.load_problem("reyes2017").task


def nine_links():
    task = reyes()
    return task.with_(snake=fw.Snake.uniform(9, 0.15, 1.0, 0.002))


def single(task, joints_deg, seconds, dt=1e-3, engine="compiled"):
    q0 = task.snake.configuration(np.radians(joints_deg))
    tau = np.resize(TAU2, task.snake.n_joints)
    return lambda: fw.simulate(task, q0, tau, seconds, dt, engine=engine)


def gil_released(task):
    """A Python thread counting while one long compiled simulation runs: its rate relative to its rate
    alone (about 0 if the loop held the GIL)."""
    import threading

    q0 = task.snake.configuration(np.radians([-135, -135]))
    count, stop = [0], [False]

    def spin():
        while not stop[0]:
            count[0] += 1

    thread = threading.Thread(target=spin)
    thread.start()
    t0 = time.perf_counter()
    time.sleep(0.3)                              # the thread alone (this one sleeps)
    alone = count[0] / (time.perf_counter() - t0)
    c0, t0 = count[0], time.perf_counter()
    fw.simulate(task, q0, TAU2, 20.0, 1e-3, record_every=100)
    rate = (count[0] - c0) / (time.perf_counter() - t0)
    stop[0] = True
    thread.join()
    return rate / alone


def main(quick=False):
    repeats = 3 if quick else 7
    K = 200 if quick else 1000
    task2, task9 = reyes(), nine_links()
    rows = []
    cases = [("2-joint, 1 s at dt = 1e-3 (1000 steps)", single(task2, [-135, -135], 1.0), 1000),
             ("2-joint, 10 s at dt = 1e-3 (10^4 steps)", single(task2, [-135, -135], 10.0), 10000),
             ("9-link, 1 s at dt = 1e-3 (1000 steps)", single(task9, [-30, 40, -30, 40, -30, 40, -30, 40], 1.0), 1000),
             ("2-joint reference engine, 0.2 s (200 steps)", single(task2, [-135, -135], 0.2, engine="reference"), 200)]
    for _, fn, _ in cases:
        fn()                                   # load (or compile) the kernels
    times = {name: [] for name, _, _ in cases}
    for i in range(repeats):
        for name, fn, _ in in_turn(cases, i):
            times[name].append(median_time(fn, 1)[0])
    for name, _, steps in cases:
        t = float(np.median(times[name]))
        rows.append(f"| {name} | {t * 1e3:.2f} ms | {steps / t:,.0f} | {t / steps * 1e6:.1f} | |")
    rng = np.random.default_rng(26)
    Q = np.array([task2.snake.configuration(rng.uniform(-2.36, 2.36, 2)) for _ in range(K)])
    torques = [rng.normal(scale=0.05, size=2) for _ in range(K)]
    batch = {w: (lambda w=w: simulate_batch(task2, Q, torques, 0.5, 1e-3, workers=w, record_every=10))
             for w in (1, 2)}
    batch[2]()
    bt, cpu = {1: [], 2: []}, {1: [], 2: []}
    for i in range(max(2, repeats // 2)):
        for w in in_turn([1, 2], i):
            c0 = time.process_time()
            bt[w].append(median_time(batch[w], 1)[0])
            cpu[w].append(time.process_time() - c0)
    steps = K * 500
    for w in (1, 2):
        t = float(np.median(bt[w]))
        rows.append(f"| batch of {K} 2-joint simulations, 0.5 s each, {w} thread{'s' if w > 1 else ''} | {t:.2f} s | "
                    f"{steps / t:,.0f} | {t / steps * 1e6:.1f} | {np.median(cpu[w]) / t:.2f} |")
    speedup = np.median(bt[1]) / np.median(bt[2])
    spin = gil_released(task2)
    lines = ["# Simulation speed (issue 26)", "",
             f"{machine_report()}; load average {os.getloadavg()[0]:.1f} at the start (2 cores shared)",
             f"frictionwrench at {revision(Path(__file__).parent.parent)}; "
             "command: `python benchmarks/simulate_speed.py`",
             "", "| case | median wall time | steps per second | us per step | CPU time / wall time |",
             "|---|---|---|---|---|", *rows, "",
             f"The batch on 2 threads is {speedup:.2f}x the batch on 1. The compiled loop releases the GIL (a Python "
             f"thread counted at {spin:.0%} of its rate alone while one simulation ran), so the threads can use both "
             "cores; how much they do depends on the "
             "machine's load: CPU time over wall time above 1 is the second core at work, and a load average above "
             "2 (other processes on the 2 cores) leaves it little.",
             f"Medians of {repeats} runs (the batch: {max(2, repeats // 2)}), alternating A B B A; the kernels loaded "
             "from the disk cache, not compiled, in the timed runs. Target of the issue: at least 10^4 steps "
             "per second for one 2-joint simulation."]
    publish(lines, "simulate_speed", write=not quick)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
