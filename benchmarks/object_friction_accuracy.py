"""Accuracy of the object-friction study's scenario 2 maxima (method "sampled", the mixed box-and-cone
solve) against a denser reference, with its defaults and with cheaper compass-search settings.

On the study's 10 x 10 sub-grid (``SCENARIO2_STEP``) of Table I for each ``mu_o > 0``: the defaults
(what ``reproduce`` runs), a dense reference (4x the directions, 2x the rings, 6 starts, up to
3000 compass steps down to 1e-12), and candidate settings. Reports, per setting, the time and the
largest shortfall ``1 - value / reference`` over the configurations (a sampled maximum is a lower
bound, so a positive shortfall is an error; a negative one means the setting beat the reference).
Run: ``python benchmarks/object_friction_accuracy.py``; prints only.
"""

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report  # noqa: E402

from frictionwrench import ContactSystem, load_problem, maxima  # noqa: E402
from frictionwrench.io.grid import grid_configurations  # noqa: E402
from frictionwrench.studies.object_friction import MU_OBJECT, SCENARIO2_STEP  # noqa: E402

SETTINGS = {
    "defaults (reproduce)": {},
    "dense reference": dict(n_directions=720, n_radii=16, refine=6, polish_iterations=3000, min_step=1e-12),
    "polish_iterations=100": dict(polish_iterations=100),
    "min_step=1e-8": dict(min_step=1e-8),
    "polish=1": dict(polish=1),
}


def main():
    print(machine_report())
    print(f"Load average (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    p = load_problem("reyes2017")
    grid = np.arange(p.grid_deg[0], p.grid_deg[-1] + 1e-9, SCENARIO2_STEP)
    joints = grid_configurations(grid, 2)
    q = np.hstack([np.zeros((len(joints), 3)), np.radians(joints)])
    print(f"{len(joints)} configurations, scenario 2")
    print("| mu_o | setting | s | solves / configuration | Psi_max shortfall | Omega_max shortfall |")
    print("|---|---|---|---|---|---|")
    for mu in (m for m in MU_OBJECT if m > 0):
        system = ContactSystem.assemble(p.task.with_mu_object(mu), q, 2)
        out = {}
        for name, options in SETTINGS.items():
            t0 = time.perf_counter()
            out[name] = (maxima(system, method="sampled", **options), time.perf_counter() - t0)
        ref = out["dense reference"][0]
        for name, (m, dt) in out.items():
            short = [float(np.max(1 - getattr(m, k) / getattr(ref, k))) for k in ("psi_max", "omega_max")]
            print(f"| {mu:g} | {name} | {dt:.2f} | {m.evaluations} | {short[0]:.1e} | {short[1]:.1e} |")


if __name__ == "__main__":
    main()
