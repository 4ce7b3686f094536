"""Box-LCP and LCP solvers: one entry point over frictionwrench's own and established backends.

A leaf of the package: imports nothing from model, contact, metrics or studies.
"""

from .kernels import compiled
from .backend import Backend, BackendOutput, Capabilities
from .lcp import solve_lcp
from .registry import available_solvers, register, solve_box_lcp
from .result import BoxLCPResult, natural_map_residual, row_residuals
from .tolerances import TOLERANCES, Tolerance

__all__ = ["compiled", "available_solvers", "register", "solve_box_lcp", "solve_lcp", "BoxLCPResult",
           "natural_map_residual", "row_residuals", "Backend", "BackendOutput", "Capabilities", "TOLERANCES",
           "Tolerance"]
