"""Studies: configuration sweeps, torque maps, the friction continuation and the reproduction of the case study."""

from .reproduce import STEPS, Context, Step, reproduce
from .sweep import SweepResult, read_sweep, sweep, write_sweep
from .torque_map import TorqueMap, torque_map

__all__ = ["sweep", "write_sweep", "read_sweep", "SweepResult",
           "torque_map", "TorqueMap", "reproduce", "STEPS", "Step", "Context"]
