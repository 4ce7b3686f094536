"""Contact assembly (A, G, J_s, Delassus matrix) for one configuration or a batch, and contact-force solves."""

from .forces import ContactSolution, solve_contact
from .system import ContactSystem

__all__ = ["ContactSystem", "ContactSolution", "solve_contact"]
