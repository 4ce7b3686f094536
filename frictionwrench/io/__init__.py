"""Reading problem files."""

from .problem import Problem, known_problems, load_problem

__all__ = ["Problem", "load_problem", "known_problems"]
