"""Contact assembly (A, G, J_s, Delassus matrix) and contact-force solves."""

from .batch import SystemBatch, assemble_batch, com_polar_batch
from .forces import ContactSolution, solve_contact
from .system import ContactSystem

__all__ = ["ContactSystem", "ContactSolution", "solve_contact", "SystemBatch", "assemble_batch",
           "com_polar_batch"]
