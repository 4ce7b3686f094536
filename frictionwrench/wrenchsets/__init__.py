"""Reachable sets on the object: ellipsoids and polytopes of contact forces, wrenches, accelerations."""

from .ellipsoid import Ellipsoid
from .maps import MAPS
from .polytope import Polytope, PolytopeUnion
from .sets import TorqueLimitSet, compute_ellipsoid, compute_static_polytope, compute_torque_polytope

__all__ = ["Ellipsoid", "Polytope", "PolytopeUnion", "TorqueLimitSet", "MAPS", "compute_ellipsoid",
           "compute_torque_polytope", "compute_static_polytope"]
