"""frictionwrench: contact forces of a snake robot pushing an object with bounded wheel friction.

Data flow: problem file (``io``) -> model (``model``) -> contact system (``contact``) ->
box-LCP solvers (``solvers``) -> metrics (``metrics``) -> studies and command line.
"""

from .contact import ContactSolution, ContactSystem, solve_contact
from .errors import FrictionWrenchError, InputError, ProblemFileError, SolverError, SolverNotAvailable
from .io import Problem, known_problems, load_problem
from .metrics import Maxima, exact_maxima, maxima, sampled_maxima, torque_region
from .model import PushingTask, RigidObject, Snake
from .solvers import BoxLCPResult, available_solvers, solve_box_lcp, solve_lcp

__version__ = "0.1.0"

__all__ = [
    "Snake", "RigidObject", "PushingTask", "ContactSystem", "ContactSolution", "solve_contact",
    "solve_box_lcp", "solve_lcp", "available_solvers", "BoxLCPResult", "maxima", "exact_maxima",
    "sampled_maxima", "torque_region", "Maxima", "Problem", "load_problem", "known_problems",
    "FrictionWrenchError", "InputError", "ProblemFileError", "SolverError", "SolverNotAvailable",
]
