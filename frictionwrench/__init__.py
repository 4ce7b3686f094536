"""frictionwrench: contact forces of a snake robot pushing an object with bounded wheel friction.

Data flow: problem file (``io``) -> model (``model``) -> contact system (``contact``) ->
box-LCP solvers (``solvers``) -> metrics (``metrics``), reachable sets (``wrenchsets``) ->
studies and command line (docs/model.md section 8; the model: docs/model.md).
"""

from .contact import ContactSolution, ContactSystem, solve_contact
from .errors import (FrictionWrenchError, InputError, MissingDependency, ProblemFileError, SolverError,
                     SolverNotAvailable)
from .io import Problem, UrdfChain, known_problems, load_problem, load_urdf, read_urdf
from .metrics import Maxima, MaximaBatch, maxima, torque_region
from .model import PushingTask, RigidObject, Snake
from .solvers import BoxLCPResult, available_solvers, solve_box_lcp, solve_lcp
from .wrenchsets import (Ellipsoid, Polytope, PolytopeUnion, TorqueLimitSet, compute_ellipsoid,
                         compute_static_polytope, compute_torque_polytope)
from .studies.continuation import CriticalFriction, FrictionCurves, critical_friction, friction_curves
from .studies.friction_path import FrictionPath, friction_path
from .studies.mu_crit_map import MuCritMap, mu_crit_map, mu_crit_summary, write_mu_crit_csv
from .studies import SweepResult, reproduce, sweep, write_sweep
from .model.contact import Contact

from ._version import __version__  # noqa: E402

#: names imported on first use (PEP 562): their modules import scipy.sparse, which the rest of the
#: package does without, so ``import frictionwrench`` and every command but ``fc2d`` skip it
_LAZY = {"solve_friction_contact": "solvers.fc2d", "FrictionContactResult": "solvers.fc2d",
         "read_siconos_friction_contact": "io.siconos", "FrictionContactFile": "io.siconos"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "Snake", "RigidObject", "PushingTask", "ContactSystem", "ContactSolution", "solve_contact",
    "solve_box_lcp", "solve_lcp", "available_solvers", "BoxLCPResult", "maxima",
    "torque_region", "Maxima", "MaximaBatch",
    "sweep", "write_sweep", "SweepResult", "reproduce", "Problem", "load_problem", "known_problems",
    "FrictionWrenchError", "InputError", "MissingDependency", "ProblemFileError", "SolverError",
    "SolverNotAvailable",
    "Ellipsoid", "Polytope", "PolytopeUnion", "TorqueLimitSet", "compute_ellipsoid", "compute_torque_polytope",
    "compute_static_polytope",
    "friction_path", "FrictionPath", "critical_friction", "CriticalFriction", "friction_curves",
    "FrictionCurves", "mu_crit_map", "MuCritMap", "write_mu_crit_csv", "mu_crit_summary",
    "solve_friction_contact", "FrictionContactResult", "read_siconos_friction_contact", "FrictionContactFile",
    "Contact", "load_urdf", "read_urdf", "UrdfChain",
]
