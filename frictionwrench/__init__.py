"""frictionwrench: contact forces of a snake robot pushing an object with bounded wheel friction.

Data flow: problem file (``io``) -> model (``model``) -> contact system (``contact``) ->
box-LCP solvers (``solvers``) -> metrics (``metrics``), reachable sets (``wrenchsets``) ->
studies and command line (docs/model.md section 8; the model: docs/model.md).

The public names are imported on first use (PEP 562), so ``import frictionwrench`` is quick and
the command line can take Ctrl-C from its first instant (numpy, scipy and numba load with the
first name that needs them).
"""

import importlib

from ._version import __version__

#: public name -> the module (relative to the package) that defines it
_PUBLIC = {
    **dict.fromkeys(["ContactSolution", "ContactSystem", "solve_contact"], "contact"),
    **dict.fromkeys(["FrictionWrenchError", "InputError", "MissingDependency", "ProblemFileError", "SolverError",
                     "SolverNotAvailable"], "errors"),
    **dict.fromkeys(["Problem", "known_problems", "load_problem", "UrdfChain", "load_urdf", "read_urdf"], "io"),
    **dict.fromkeys(["Maxima", "MaximaBatch", "maxima", "torque_region"], "metrics"),
    **dict.fromkeys(["PushingTask", "RigidObject", "Snake"], "model"),
    "Contact": "model.contact",
    **dict.fromkeys(["Box", "Disk", "Geometry", "HalfPlane", "Segment"], "model.shapes"),
    **dict.fromkeys(["Trajectory", "simulate", "simulate_batch"], "simulation"),
    **dict.fromkeys(["BoxLCPResult", "available_solvers", "solve_box_lcp", "solve_lcp"], "solvers"),
    **dict.fromkeys(["Ellipsoid", "Polytope", "PolytopeUnion", "TorqueLimitSet", "compute_ellipsoid",
                     "compute_static_polytope", "compute_torque_polytope"], "wrenchsets"),
    **dict.fromkeys(["CriticalFriction", "FrictionCurves", "critical_friction", "friction_curves"],
                    "studies.continuation"),
    **dict.fromkeys(["FrictionPath", "friction_path"], "studies.friction_path"),
    **dict.fromkeys(["MuCritMap", "mu_crit_map", "mu_crit_summary", "write_mu_crit_csv"], "studies.mu_crit_map"),
    **dict.fromkeys(["SweepResult", "reproduce", "sweep", "write_sweep"], "studies"),
    **dict.fromkeys(["solve_friction_contact", "FrictionContactResult"], "solvers.fc2d"),
    **dict.fromkeys(["read_siconos_friction_contact", "FrictionContactFile"], "io.siconos"),
}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name):
    if name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
