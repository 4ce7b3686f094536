"""``clarabel``: the cone program through Clarabel's own Python API, one problem at a time.

In the variables ``x = lam / sig`` (:meth:`._layout.Layout.problems`: every ball a unit ball) the
program is ``min 0.5 x^T P x + q^T x`` with ``P = sig D sig``, ``q = sig c``, box rows as a
nonnegative cone (finite bounds; a row with ``lo = hi`` as a zero cone) and each ball as the
second-order cone ``(1, x_k)``. The solver is set up once per structure (which bounds are finite,
which rows form balls) and updated in place with new ``q``, ``P`` and ``b`` (Clarabel's data
updating: presolve off, structural zeros kept); an interior-point method is not warm-started.
``tol`` sets ``tol_gap_abs``, ``tol_gap_rel`` and ``tol_feas``.
"""

import clarabel
import numpy as np
import scipy.sparse as sp

from .._batch import triu_csc, triu_values
from ..clarabel_ import run, updatable_settings
from ..backend import BackendOutput, Capabilities


class ClarabelSOCP:
    """The ``clarabel`` cone-program backend (see the module docstring)."""

    capabilities = Capabilities(sparse=True)
    options = {"tol": None, "max_iter": 500}

    def __init__(self, name="clarabel"):
        self.name = name

    def solve(self, L, tol=1e-12, max_iter=500):
        return BackendOutput.from_strings(*_solve(L, tol, max_iter))


def make(name="clarabel"):
    return ClarabelSOCP(name)


def cone_rows(lo, hi, balls, n):
    """The constraints ``A x + s = b``, ``s`` in the cones: ``(key, A (csc), b, cones)``, ``key``
    identifying the structure (for :func:`_solve`'s reuse of a solver)."""
    fixed = np.flatnonzero(lo == hi)
    up = np.flatnonzero(np.isfinite(hi) & (lo != hi))
    low = np.flatnonzero(np.isfinite(lo) & (lo != hi))
    rows, cols, vals, b = [], [], [], []
    for idx, sign, bound in ((fixed, 1.0, lo), (up, 1.0, hi), (low, -1.0, -lo)):
        for i in idx:
            rows.append(len(b)), cols.append(i), vals.append(sign), b.append(bound[i])
    cones = ([clarabel.ZeroConeT(fixed.size)] if fixed.size else []) + \
        ([clarabel.NonnegativeConeT(up.size + low.size)] if up.size + low.size else [])
    for ball in balls:
        b.append(1.0)
        for i in ball:
            rows.append(len(b)), cols.append(int(i)), vals.append(-1.0), b.append(0.0)
        cones.append(clarabel.SecondOrderConeT(len(ball) + 1))
    A = sp.csc_matrix((vals, (rows, cols)), shape=(len(b), n))
    key = (tuple(fixed), tuple(up), tuple(low), tuple(tuple(int(i) for i in ball) for ball in balls))
    return key, A, np.array(b), cones


def _solve(L, tol, max_iter):
    N, n = L.c.shape
    lam = np.full((N, n), np.nan)
    status = np.empty(N, dtype=object)
    iters = np.zeros(N, dtype=np.int64)
    settings = updatable_settings(tol, max_iter)
    solver, key = None, None
    for k, Dk, ck, lok, hik, sig, balls, new_D, new_b in L.problems():
        if new_D:
            P = sig[:, None] * Dk * sig[None, :]
        if new_b:
            key_k, A, b, cones = cone_rows(lok, hik, balls, n)
        if solver is None or key_k != key:
            key = key_k
            solver = clarabel.DefaultSolver(triu_csc(P), sig * ck, A, b, cones, settings)
        else:
            solver.update(q=sig * ck, **({"P": triu_values(P)} if new_D else {}), **({"b": b} if new_b else {}))
        x, status[k], iters[k] = run(solver)
        if x is None:
            solver = None
            continue
        lam[k] = sig * x
    return lam, status, {"iterations": iters}
