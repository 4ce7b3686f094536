"""The contract between ``solve_box_lcp`` and a backend: a Protocol, its capabilities and
the one output type.

A backend solves a batch of box LCPs given as arrays ``D`` (M, n, n), ``c`` (N, n),
``lo``, ``hi`` (M', n) with M and M' dividing N (consecutive blocks of N / M problems
share a matrix, likewise the bounds), already checked, symmetrized when it needs that
and equilibrated (see :mod:`.scaling`), and returns a :class:`BackendOutput`. Whether the
answer is accepted is decided by frictionwrench (:mod:`.registry`), never by the backend.
"""

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Capabilities:
    """What a backend can do; ``solve_box_lcp`` and ``solve_lcp`` route by these.

    Attributes
    ----------
    symmetric_only : bool
        Solves the box QP of a symmetric PSD ``D`` only (False: any square ``D``, an LCP method).
    monotone_lcp : bool
        Has ``solve_qp``: solves monotone LCPs (``M + M^T`` PSD) through a QP (``solve_lcp``).
    self_checked : bool
        Its output carries frictionwrench's check (``w``, residuals), computed while solving.
    equilibrate : bool
        Wants the problems equilibrated before solving (False: scale-invariant by itself).
    pivoting : bool
        A pivoting method: it solves the standard LCP itself (a ``solve_lcp(M, q, **options)``
        returning ``(z, code, messages, info)``), and a failed answer is no answer (NaN).
    warm_start : bool
        Reuses the previous problem's solution or factorization.
    sparse : bool
        Takes sparse matrices.
    max_n : int or None
        Largest number of rows it accepts.
    """

    symmetric_only: bool = True
    monotone_lcp: bool = False
    self_checked: bool = False
    equilibrate: bool = True
    pivoting: bool = False
    warm_start: bool = False
    sparse: bool = False
    max_n: object = None


@dataclass
class BackendOutput:
    """What a backend returns for a batch of N problems.

    Attributes
    ----------
    lam : ndarray (N, n)
        Its answer (NaN where it has none).
    code : ndarray of int8 (N,)
        Status per problem, an index into ``messages`` (0: the backend says solved).
    messages : tuple of str
        ``messages[0] == "solved"``.
    info : dict
        Iterations, timings and other backend output (goes to ``BoxLCPResult.extras``).
    check : tuple or None
        ``(w, active, residual, relative residual, forward error)`` when the backend
        computed frictionwrench's check itself (``Capabilities.self_checked``).
    """

    lam: np.ndarray
    code: np.ndarray
    messages: tuple = ("solved",)
    info: dict = field(default_factory=dict)
    check: object = None

    @classmethod
    def from_strings(cls, lam, status, info=None):
        """From one status string per problem (``"solved"`` or the reason of failure)."""
        status = np.asarray(status, dtype=object).astype(str).reshape(-1)
        others = sorted(set(status.tolist()) - {"solved"})
        messages = ("solved", *others)
        lookup = {m: i for i, m in enumerate(messages)}
        code = np.array([lookup[s] for s in status], dtype=np.int8)
        return cls(np.asarray(lam, dtype=float), code, messages, info or {})


@runtime_checkable
class Backend(Protocol):
    """A box-LCP backend (optionally with ``solve_qp(P, q, G, h, tol=None, **options) ->
    (x, status str)`` for ``min 0.5 x^T P x + q^T x s.t. G x <= h, x >= 0`` when
    ``capabilities.monotone_lcp``)."""

    name: str
    capabilities: Capabilities
    options: dict  #: option name -> default (``tol`` defaults to the tolerance table's)

    def solve(self, D, c, lo, hi, **options) -> BackendOutput:
        """Solve the batch (see the module docstring)."""
        ...


class QPModelBackend:
    """A backend that solves the box LCP as a QP through one ``method`` of a modelling layer
    (``cvxpy-<method>``, ``qpsolvers-<method>``): ``solve_box(D, c, lo, hi, method, tol)`` returns
    ``(lam, status)``, ``solve_qp(P, q, G, h, method, tol)`` solves the QP of a monotone LCP."""

    capabilities = Capabilities(monotone_lcp=True)
    options = {"tol": None}

    def __init__(self, name, method, solve_box, solve_qp):
        self.name, self.method = name, method
        self._solve_box, self._solve_qp = solve_box, solve_qp

    def solve(self, D, c, lo, hi, tol=1e-10):
        return BackendOutput.from_strings(*self._solve_box(D, c, lo, hi, self.method, tol))

    def solve_qp(self, P, q, G, h, tol=1e-10):
        return self._solve_qp(P, q, G, h, self.method, tol)
