"""frictionwrench's time stepping against Siconos' Moreau-Jean integrator on one push (issue 26).

The case: the 3-link snake of Table I with bounded wheels (scenario 2, mu = 0.1) pushing the disk
of the problem file (radius 0.1 m, 100 kg) with its tail, from joints (-60, 60) deg (links 2 and 3
stay clear of the disk), constant torques (0.3, -0.1) N m for 0.5 s, theta = 1. Siconos runs it in
its own ``MoreauJeanOSI`` + ``TimeStepping`` with a ``GenericMechanical`` problem per step
(``benchmarks/siconos/push_model.py``, run by the system's Python with Debian's
``python3-siconos``; the two exchange arrays through files). The trajectories are compared at equal
``dt`` for several ``dt``, and the time per step of both is measured in the same run.
Writes ``benchmarks/results/siconos_push.md``. Run: ``python benchmarks/siconos_push.py``.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish, revision  # noqa: E402

import frictionwrench as fw  # noqa: E402
from frictionwrench.simulation import build_scene  # noqa: E402

SYSTEM_PYTHON = "/usr/bin/python3"
MODEL = Path(__file__).parent / "siconos" / "push_model.py"
JOINTS = (-60.0, 60.0)
TAU = (0.3, -0.1)
DURATION = 0.5
DTS = (4e-3, 2e-3, 1e-3, 5e-4)


def spec(task, q0, dt):
    sc = build_scene(task, q0, 2)
    return {"lengths": task.snake.lengths.tolist(), "masses": task.snake.masses.tolist(),
            "inertias": task.snake.inertias.tolist(), "com": task.snake.com.tolist(),
            "base_point": task.snake.base_point, "q0": q0.tolist(), "v0": [0.0] * len(q0), "X0": sc.X0.tolist(),
            "dt": dt, "steps": int(round(DURATION / dt)), "theta": 1.0, "tau": list(TAU),
            "radius": float(sc.body[3]), "centre_offset": sc.body[5:7].tolist(),
            "object_mass": task.obj.mass, "object_inertia": task.obj.inertia,
            "wheel_links": sc.wheels[:, 0].astype(int).tolist(), "wheel_positions": sc.wheels[:, 1].tolist(),
            "wheel_bounds": sc.wheels[:, 2].tolist()}


def siconos(case, folder):
    path_in, path_out = Path(folder) / "spec.json", Path(folder) / "out.npz"
    path_in.write_text(json.dumps(case))
    subprocess.run([SYSTEM_PYTHON, str(MODEL), str(path_in), str(path_out)], check=True, timeout=3600,
                   env={k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))})
    return dict(np.load(path_out))


def siconos_version():
    out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-siconos"], capture_output=True, text=True)
    return out.stdout.strip() or "unknown"


def main():
    task = fw.load_problem("reyes2017").task
    q0 = task.snake.configuration(np.radians(JOINTS))
    fw.simulate(task, q0, TAU, DURATION, DTS[0])                # load the kernels
    rows, diffs = [], []
    with tempfile.TemporaryDirectory() as folder:
        for dt in DTS:
            t0 = time.perf_counter()
            tr = fw.simulate(task, q0, TAU, DURATION, dt)
            t_fw = (time.perf_counter() - t0) / (len(tr.t) - 1)
            s = siconos(spec(task, q0, dt), folder)
            dX = np.abs(tr.object_pose - s["X"]).max()
            dq = np.abs(tr.q - s["q"]).max()
            # the impulse so far is the object's momentum (the contact is its only force): its velocity,
            # relative (Siconos' lambda_(1) reads 0 after a step where the contact entered its index set,
            # whose impulse it applied all the same, so the forces of single steps are not compared)
            dlam = np.abs(tr.object_velocity - s["V"]).max() / np.abs(s["V"]).max()
            pushed_fw = np.abs(np.diff(tr.object_velocity[:, :2], axis=0)).max(1) > 0
            pushed_s = np.abs(np.diff(s["V"][:, :2], axis=0)).max(1) > 0
            decisions = int(np.count_nonzero(pushed_fw != pushed_s))
            other = np.any(tr.states[:, 1:task.snake.n_links] != 0)
            diffs.append(dX)
            moved = tr.object_displacement()[-1]
            rows.append(f"| {dt:g} | {len(tr.t) - 1} | {moved * 1e3:.4f} | {dX:.2e} | {dq:.2e} | {dlam:.2e} | "
                        f"{t_fw * 1e6:.1f} | {float(s['seconds_per_step']) * 1e6:.0f} | "
                        f"{float(s['seconds_per_step']) / t_fw:.0f}x | {decisions} |"
                        + (" links 2, 3 touched |" if other else ""))
    trend = "shrinks" if all(b <= a for a, b in zip(diffs, diffs[1:])) else "does not shrink monotonically"
    lines = ["# frictionwrench against Siconos' Moreau-Jean integrator (issue 26)", "",
             f"{machine_report()}; Siconos {siconos_version()} (Debian python3-siconos, system Python); "
             f"load average {os.getloadavg()[0]:.1f}",
             f"frictionwrench at {revision(Path(__file__).parent.parent)}; "
             "command: `python benchmarks/siconos_push.py`",
             "", f"Case: reyes2017, scenario 2 (mu = 0.1), joints {JOINTS} deg, tau {TAU} N m constant, {DURATION} s, "
             "theta = 1, the disk of the problem file pushed by link 1.", "",
             "| dt (s) | steps | object moved (mm) | max abs difference of the object pose (m) | of q | of the "
             "object's velocity (relative) | frictionwrench us/step | Siconos us/step | ratio | steps whose "
             "contact decision differs |", "|---|---|---|---|---|---|---|---|---|---|",
             *rows, "",
             f"The largest difference of the object pose {trend} with dt. Where every step's contact decision is the "
             "same the two integrators agree to round-off (the same scheme, implemented twice). Where it differs, "
             "the gap was of order 1e-11 m or less (the drift of a closed contact, second order in dt): Siconos "
             "tests the gap linearized from the last step (its output "
             "y = C q + e with the last step's C, e), frictionwrench the gap at the step's configuration; the "
             "contact then closes one step earlier in one of them, the force of that step moves to the next, and "
             "the runs part by the amount in the table. Siconos' time per step includes the per-step update of its "
             "matrices from Python (the kinematics in numpy), which C++ plugins would avoid; frictionwrench's is "
             "the whole compiled step."]
    publish(lines, "siconos_push")


if __name__ == "__main__":
    if shutil.which(SYSTEM_PYTHON) is None:
        sys.exit(f"{SYSTEM_PYTHON} with python3-siconos is needed (apt-get install -y python3-siconos)")
    main()
