"""The one table of tolerances of every box-LCP backend.

``tol`` is the default of the backend's own ``tol`` option (mapped onto its settings;
None: a backend without one). ``accept`` is the largest row-wise relative residual
(:func:`frictionwrench.solvers.result.row_residuals`) of an answer reported as solved:
round-off level for the pivoting methods, 1e-6 for the iterative and interior-point
backends, whose default ``tol`` keeps them near 1e-7 or below on the benchmark problems
(benchmarks/solvers.py). ``forward`` is the largest estimated relative forward error of
``lam`` (in the Jacobi-scaled norm, unique components only) of a solved answer.
``lcp_tol`` is the default ``tol`` on the QP of a monotone LCP (``solve_lcp``): Clarabel
stalls there at 1e-12 (2 of 40 random monotone LCPs end on InsufficientProgress with
errors of 0.04; 1e-10 solves them to 7e-11).
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerance:
    """Tolerances of one backend (see the module docstring)."""

    tol: object = 1e-10
    accept: float = 1e-6
    forward: float = 1e-4
    lcp_tol: object = None

    @property
    def lcp(self):
        """The default ``tol`` of ``solve_lcp``'s QP."""
        return self.tol if self.lcp_tol is None else self.lcp_tol


#: Clarabel's defaults (1e-8) leave errors above 1e-6 in ``lam``, and so does 1e-10 for proxqp,
#: piqp and clarabel on a few of 10^4 benchmark problems; 1e-12 none (benchmarks/solvers.py)
_TIGHT = Tolerance(tol=1e-12)
TOLERANCES = {
    "exact": Tolerance(tol=1e-12, accept=1e-10, forward=1e-8),
    "lemke": Tolerance(tol=1e-11, accept=1e-10, forward=1e-8),
    "enumerate": Tolerance(tol=1e-9, accept=1e-8, forward=1e-6),
    "clarabel": Tolerance(tol=1e-12, lcp_tol=1e-10),
    "osqp": Tolerance(tol=1e-9),
    "cvxpy-clarabel": Tolerance(tol=1e-12, lcp_tol=1e-10),
    "cvxpy-proxqp": _TIGHT,
    "cvxpy-piqp": _TIGHT,
    "qpsolvers-clarabel": Tolerance(tol=1e-12, lcp_tol=1e-10),
    "qpsolvers-proxqp": _TIGHT,
    "qpsolvers-piqp": _TIGHT,
    "qpsolvers-quadprog": Tolerance(tol=None),
}
DEFAULT = Tolerance()  #: every backend not listed (iterative and interior-point ones)


def tolerance(name):
    """The tolerances of backend ``name``."""
    return TOLERANCES.get(name, DEFAULT)

#: relative round-off of a row's sum: ``w_i`` is known to about ``ROUNDOFF`` times ``|c_i| + sum_j
#: |D_ij lam_j|``, so ``lam_i`` to that over ``D_ii``; a box narrower than that cannot resolve ``lam_i``
#: better (the row-wise acceptance test, ``result.row_residuals`` and ``_kernel._check_one``)
ROUNDOFF = 64 * 2.0 ** -52
