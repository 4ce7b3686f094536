"""Siconos' own friction-contact solvers on Siconos files, for ``friction_contact.py``.

Runs with the system's Python (Debian's ``python3-siconos``), not frictionwrench's: prints one JSON
line per (file, solver): the solver's ``r``, its own error and status, the median time of its
driver call over ``repeats`` calls (each from ``r = 0``). Usage:
``/usr/bin/python3 _siconos_fc.py TOL MAX_ITER REPEATS FILE...``.
"""

import json
import sys
import time

import numpy as np
import siconos.numerics as sn

SOLVERS = {2: {"NSGS": "SICONOS_FRICTION_2D_NSGS", "Lemke": "SICONOS_FRICTION_2D_LEMKE"},
           3: {"NSGS": "SICONOS_FRICTION_3D_NSGS", "PROX": "SICONOS_FRICTION_3D_PROX",
               "DeSaxceFP": "SICONOS_FRICTION_3D_DSFP", "ACLMFP": "SICONOS_FRICTION_3D_ACLMFP",
               "AlartCurnierNewton": "SICONOS_FRICTION_3D_NSN_AC", "ADMM": "SICONOS_FRICTION_3D_ADMM"}}


def run(path, name, ident, tol, max_iter, repeats):
    problem = sn.frictionContactProblemFromFile(path)
    d, n = problem.dimension, problem.numberOfContacts
    driver = sn.fc2d_driver if d == 2 else sn.fc3d_driver
    times, info = [], None
    for _ in range(repeats):
        options = sn.SolverOptions(getattr(sn, ident))
        options.iparam[sn.SICONOS_IPARAM_MAX_ITER] = max_iter
        options.dparam[sn.SICONOS_DPARAM_TOL] = tol
        r, u = np.zeros(d * n), np.zeros(d * n)
        t0 = time.perf_counter()
        info = driver(problem, r, u, options)
        times.append(time.perf_counter() - t0)
    return {"file": path, "solver": name, "r": r.tolist(), "info": int(info),
            "own_error": float(options.dparam[sn.SICONOS_DPARAM_RESIDU]), "seconds": float(np.median(times))}


def main():
    tol, max_iter, repeats = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
    for path in sys.argv[4:]:
        d = int(open(path).read().split()[0])
        for name, ident in SOLVERS[d].items():
            try:
                out = run(path, name, ident, tol, max_iter, repeats)
            except Exception as exc:  # noqa: BLE001 -- a solver Siconos lacks or that crashes: reported
                out = {"file": path, "solver": name, "error_text": f"{type(exc).__name__}: {exc}"}
            print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
