"""The one result type of every box-LCP backend, with residuals computed by frictionwrench."""

from dataclasses import dataclass, field

import numpy as np


def natural_map_residual(lam, w, lo, hi):
    """Infinity norm of the natural map ``lam - clip(lam - w, lo, hi)`` (per problem).

    Zero exactly when ``lam`` solves the box LCP with ``w = D lam + c``.
    """
    return np.max(np.abs(lam - np.clip(lam - w, lo, hi)), axis=-1, initial=0.0)


@dataclass
class BoxLCPResult:
    """Solution of one box LCP, or of a batch (leading axis N).

    Attributes
    ----------
    lam : ndarray, (n,) or (N, n)
        The multipliers ``lambda`` (contact forces); NaN where ``exact`` or ``lemke`` failed
        (other backends return what their solver gave, marked failed by ``code``).
    w : ndarray
        ``D lam + c``: the constraint accelerations.
    active : ndarray of int8
        -1 at the lower bound, +1 at the upper bound, 0 free (scipy's ``active_mask``;
        ``lo == hi`` gives -1).
    residual : float or ndarray
        Natural-map residual ``max_i |lam_i - clip(lam_i - w_i, lo_i, hi_i)|``, computed
        by frictionwrench (never taken from the backend); NaN where ``lam`` is not finite.
    relative_residual : float or ndarray
        ``residual`` divided by ``max|c| + max|D| max|lam|`` (1 where that is 0).
    code : int or ndarray of int8
        Status code per problem: 0 solved, else an index into ``messages``.
    messages : tuple of str
        The text of each code; ``messages[0] == "solved"``.
    solver : str
    extras : dict
        Backend output: iterations, raw statuses, timings.
    """

    lam: np.ndarray
    w: np.ndarray
    active: np.ndarray
    residual: object
    relative_residual: object
    code: object
    messages: tuple
    solver: str
    extras: dict = field(default_factory=dict)

    @property
    def status(self):
        """``"solved"`` or the reason of failure: a str, or an array of str for a batch."""
        if np.ndim(self.code) == 0:
            return self.messages[int(self.code)]
        return np.asarray(self.messages)[self.code]

    @property
    def success(self):
        """True where the problem was solved (per problem for a batch)."""
        return np.asarray(self.code) == 0

    @property
    def found(self):
        """True when every problem of the batch was solved."""
        return not np.any(self.code)
