"""Invariant metrics: maxima over the torque region and the paper's closed-form projectors."""

from .maxima import Maxima, exact_maxima, maxima, sampled_maxima, torque_region

__all__ = ["Maxima", "maxima", "exact_maxima", "sampled_maxima", "torque_region"]
