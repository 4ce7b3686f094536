"""Time-stepping simulation of the push after the first instant (docs/simulation.md).

Above ``contact`` and ``metrics`` in the package's layers (it uses the solvers and the model; the
plotting and the studies use it).
"""

from .batch import simulate_batch
from .scene import Scene, build_scene
from .simulate import ENGINES, simulate
from .trajectory import ENERGY_NAMES, STATE_NAMES, Trajectory

__all__ = ["simulate", "simulate_batch", "Trajectory", "Scene", "build_scene", "ENGINES", "STATE_NAMES", "ENERGY_NAMES"]
