"""The one result type of every box-LCP backend, with residuals computed by frictionwrench."""

from dataclasses import dataclass, field

import numpy as np

from .tolerances import ROUNDOFF


def natural_map_residual(lam, w, lo, hi):
    """Infinity norm of the natural map ``lam - clip(lam - w, lo, hi)`` (per problem).

    Zero exactly when ``lam`` solves the box LCP with ``w = D lam + c``.
    """
    return np.max(np.abs(lam - np.clip(lam - w, lo, hi)), axis=-1, initial=0.0)


def row_residuals(D, c, lo, hi, lam):
    """Row-wise relative residual of an answer ``lam`` of one box LCP: invariant under
    scaling a row of ``(D, c)`` and under symmetric scaling of ``D`` (with the bounds).

    Row ``i`` with ``d = D_ii > 0``: its natural map in the Jacobi-scaled variables,
    ``e_i = |lam_i - clip(lam_i - w_i / d, lo_i, hi_i)|`` (units of ``lam_i``), against the
    row's own terms, ``d e_i / (|c_i| + sum_j |D_ij lam_j|)``, and, for a box finite on both
    sides, against the bounds, ``e_i / max(|lo_i|, |hi_i|)`` (the larger of the two), with ``w_i``
    shrunk towards 0 by its round-off (``ROUNDOFF`` times the row's terms): a box narrower than
    that over ``d`` cannot resolve ``lam_i`` better (a wheel bound of 1e-11 N beside forces of 1 N),
    while a ``w_i`` far above it still decides the bound. With
    ``d <= 0``: ``|w_i|`` if ``lam_i`` is free, the wrong-signed part of ``w_i`` at a bound,
    against the row's terms. A point outside the box gives ``inf``. The compiled kernel
    computes the same (``_kernel._check_one``).
    """
    D, c, lam = np.asarray(D, float), np.asarray(c, float), np.asarray(lam, float)
    terms = D * lam
    return rows_relative(c + terms.sum(axis=1), np.abs(c) + np.abs(terms).sum(axis=1), np.diag(D), lam, lo, hi)


def rows_relative(w, s, d, lam, lo, hi):
    """:func:`row_residuals` from ``w = D lam + c``, the rows' terms ``s = |c| + |D| |lam|`` and the
    diagonal ``d`` of ``D`` (arrays over the last axis, any leading axes): for callers that hold
    ``D`` sparse or apply it themselves."""
    lam = np.asarray(lam, float)
    lo, hi = np.broadcast_to(lo, lam.shape).astype(float), np.broadcast_to(hi, lam.shape).astype(float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        safe_d = np.where(d > 0, d, 1.0)
        el = np.abs(lam - np.clip(lam - w / safe_d, lo, hi))
        box = np.where(np.isfinite(lo) & np.isfinite(hi), np.maximum(np.abs(lo), np.abs(hi)), np.inf)
        ws = np.sign(w) * np.maximum(0.0, np.abs(w) - ROUNDOFF * s)           # w less its round-off
        el_box = np.abs(lam - np.clip(lam - ws / safe_d, lo, hi))
        q_pos = np.where(el > 0, np.maximum(d * el / s, el_box / box), 0.0)
        e = np.where((lam > lo) & (lam < hi), np.abs(w),
                     np.where(lo == hi, 0.0, np.where(lam <= lo, np.maximum(0, -w), np.maximum(0, w))))
        q_other = np.where(e > 0, e / s, 0.0)
        q = np.where(d > 0, q_pos, q_other)
        return np.where((lam < lo) | (lam > hi), np.inf, q)


class Statuses:
    """``status``, ``success`` and ``found`` from a result's ``code`` and ``messages``."""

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


@dataclass
class BoxLCPResult(Statuses):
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
        The largest row-wise relative residual (:func:`row_residuals`: each row's residual
        against its own terms and bounds, invariant under row and symmetric scaling); with
        ``extras["forward_error"]`` what decides whether an answer is solved.
    code : int or ndarray of int8
        Status code per problem: 0 solved, else an index into ``messages``.
    messages : tuple of str
        The text of each code; ``messages[0] == "solved"``.
    solver : str
    extras : dict
        Backend output: iterations, timings, and ``forward_error``: the estimated relative
        forward error of ``lam`` per problem (Jacobi-scaled norm, unique components only).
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
