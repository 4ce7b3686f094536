"""The one result type of every box-LCP backend, with residuals computed here."""

from dataclasses import dataclass, field

import numpy as np


def natural_map_residual(lam, w, lo, hi):
    """Infinity norm of the natural map ``lam - clip(lam - w, lo, hi)`` (per problem).

    Zero exactly when ``lam`` solves the box LCP with ``w = D lam + c``.
    """
    return np.max(np.abs(lam - np.clip(lam - w, lo, hi)), axis=-1, initial=0.0)


def active_set(lam, lo, hi):
    """Which bound holds each row: -1 at ``lo``, +1 at ``hi``, 0 free (``lo == hi`` gives -1)."""
    return np.where(lam <= lo, -1, np.where(lam >= hi, 1, 0)).astype(np.int8)


@dataclass
class BoxLCPResult:
    """Solution of one box LCP, or of a batch (leading axis N).

    Attributes
    ----------
    lam : ndarray, (n,) or (N, n)
        The multipliers ``lambda`` (contact forces).
    w : ndarray
        ``D lam + c``: the constraint accelerations.
    active : ndarray of int8
        -1 at the lower bound, +1 at the upper bound, 0 free (scipy's ``active_mask``).
    residual : float or ndarray
        Natural-map residual (infinity norm), computed by frictionwrench.
    relative_residual : float or ndarray
        ``residual`` divided by ``max|c| + max|D| max|lam|`` (1 where that is 0).
    status : str or ndarray of str
        ``"solved"`` or the reason of failure, per problem.
    solver : str
    extras : dict
        Backend output: iterations, raw statuses, timings.
    """

    lam: np.ndarray
    w: np.ndarray
    active: np.ndarray
    residual: object
    relative_residual: object
    status: object
    solver: str
    extras: dict = field(default_factory=dict)

    @property
    def success(self):
        """True where the problem was solved (per problem for a batch)."""
        return np.asarray(self.status) == "solved"

    @property
    def found(self):
        """True when every problem of the batch was solved."""
        return bool(np.all(self.success))
