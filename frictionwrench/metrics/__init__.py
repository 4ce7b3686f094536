"""Invariant metrics: maxima over the torque region and the paper's closed-form projectors."""

from .maxima import Maxima, MaximaBatch, exact_maxima, maxima, sampled_maxima, torque_region

__all__ = ["Maxima", "MaximaBatch", "maxima", "exact_maxima", "sampled_maxima", "torque_region"]
from .piecewise import PiecewiseMaxima, piecewise_maxima  # noqa: E402

__all__ += ["PiecewiseMaxima", "piecewise_maxima"]
