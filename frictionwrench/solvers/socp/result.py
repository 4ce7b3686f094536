"""The one result type of every cone-program backend, with residuals computed by frictionwrench."""

from dataclasses import dataclass, field

import numpy as np

from ..result import Statuses

#: block states (``SOCPResult.state``): the contact does not move against the ground, or it slides
STICK, SLIDE = 0, 1
STATE_NAMES = ("stick", "slide")


@dataclass
class SOCPResult(Statuses):
    """Solution of one cone program, or of a batch (leading axis N).

    Attributes
    ----------
    lam : ndarray, (n,) or (N, n)
        The multipliers (contact forces, N, and moments, N m); NaN where ``exact`` failed.
    w : ndarray
        ``D lam + c``: the constraint accelerations (unique even where ``lam`` is not).
    active : ndarray of int8
        Box rows: -1 at ``lo``, +1 at ``hi``, 0 inside; rows of balls: 0.
    state : ndarray of int8, (n_blocks,) or (N, n_blocks)
        Each ellipsoid block's state, STICK (0) or SLIDE (1) (:attr:`block_states` by name): a block
        slides where its acceleration ``S_k w_k`` exceeds ``SLIDE_TOL`` times its terms
        (:mod:`.residual`); a block without a finite positive semi-axis carries no friction and is
        reported as sticking.
    nu : ndarray, (n_blocks,) or (N, n_blocks)
        The ``exact`` solver's multiplier of each sliding ball, ``w_k = -nu_k S_k^-2 lam_k`` (0 where
        it sticks, NaN for the other backends).
    residual : float or ndarray
        The largest row-wise relative residual (:func:`.residual.cone_residuals`: each box row and
        each ball against its own terms, invariant under scaling and units), computed by
        frictionwrench, never taken from the backend; what decides whether an answer is solved.
    row_residuals : ndarray, (n,) or (N, n)
        Each row's relative residual (a ball's at each of its rows).
    code : int or ndarray of int8
        0 solved, else an index into ``messages``.
    messages : tuple of str
    solver : str
    extras : dict
        Backend output (iterations, timings; ``exact``: ``path`` 0 warm start, 1 cold, 2 fallback,
        and ``forward_error``, an estimate of the relative error of ``lam`` on its unique part).
    """

    lam: np.ndarray
    w: np.ndarray
    active: np.ndarray
    state: np.ndarray
    nu: np.ndarray
    residual: object
    row_residuals: np.ndarray
    code: object
    messages: tuple
    solver: str
    extras: dict = field(default_factory=dict)

    @property
    def relative_residual(self):
        """The same as :attr:`residual` (the name ``BoxLCPResult`` uses)."""
        return self.residual

    @property
    def block_states(self):
        """The block states by name (``"stick"``, ``"slide"``)."""
        return np.asarray(STATE_NAMES)[self.state]
