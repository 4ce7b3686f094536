"""Invariant metrics: maxima over the torque region and the paper's closed-form projectors."""

from .maxima import SAMPLED_OPTIONS, Maxima, MaximaBatch, choose_method, maxima, torque_region

__all__ = ["Maxima", "MaximaBatch", "maxima", "choose_method", "SAMPLED_OPTIONS", "torque_region"]
