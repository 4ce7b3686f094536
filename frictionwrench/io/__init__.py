"""Reading problem files and URDF files."""

from .problem import Problem, known_problems, load_problem
from .urdf import UrdfChain, load_urdf, read_urdf

__all__ = ["Problem", "load_problem", "known_problems", "UrdfChain", "load_urdf", "read_urdf"]
