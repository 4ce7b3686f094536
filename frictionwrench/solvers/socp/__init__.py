"""Second-order-cone programs of ground friction (docs/socp.md): box rows and ellipsoid blocks.

A leaf of the solvers layer like the box-LCP solvers: imports nothing of model, contact or above.
"""

from .registry import BACKENDS, TOLERANCES, available_socp_solvers, solve_socp
from .residual import cone_residuals
from .result import SOCPResult, STATE_NAMES

__all__ = ["solve_socp", "available_socp_solvers", "cone_residuals", "SOCPResult", "STATE_NAMES", "BACKENDS",
           "TOLERANCES"]
