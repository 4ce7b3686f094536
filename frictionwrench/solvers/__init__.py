"""Box-LCP and LCP solvers: one entry point over frictionwrench's own and established backends."""

from .lcp import solve_lcp
from .registry import available_solvers, register, solve_box_lcp
from .result import BoxLCPResult, natural_map_residual

__all__ = ["available_solvers", "register", "solve_box_lcp", "solve_lcp", "BoxLCPResult",
           "natural_map_residual"]
