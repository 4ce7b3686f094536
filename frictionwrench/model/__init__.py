"""The mechanical model: snake kinematics and dynamics, the object, the pushing task."""

from .body import RigidObject
from .contact import Contact
from .snake import Snake
from .task import SCENARIOS, PushingTask, check_scenario

__all__ = ["Snake", "RigidObject", "PushingTask", "SCENARIOS", "check_scenario", "Contact"]
