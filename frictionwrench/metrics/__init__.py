"""Invariant metrics: maxima over the torque region (eqs. 32-34) and the paper's closed-form projectors.

One entry point, :func:`maxima` (:mod:`.maxima`), over one module per method (:mod:`.eigen`,
:mod:`.piecewise`, :mod:`.sampled`, and :mod:`.linear_max` for the exact ``Omega_max``), one result
type (:class:`Maxima`, of one system or a batch), one problem type (:class:`MaximaProblem`).
"""

from .maxima import SAMPLED_OPTIONS, check_options, choose_method, maxima, torque_region
from .patterns import MAX_PATTERNS, RowReach, contact_patterns, pattern_layout, row_reach
from .problem import MaximaProblem
from .result import Maxima, MaximaBatch

__all__ = ["Maxima", "MaximaBatch", "MaximaProblem", "maxima", "choose_method", "check_options", "SAMPLED_OPTIONS",
           "torque_region", "MAX_PATTERNS", "RowReach", "contact_patterns", "pattern_layout", "row_reach"]
