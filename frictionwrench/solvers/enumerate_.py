"""``enumerate``: try every pattern of the box LCP (3^n of them), for checks on small n.

Each row is at its lower bound, free or at its upper bound; for each pattern the
free rows solve ``D_FF lam_F = -(c_F + D_FB lam_B)`` and the pattern is accepted
when the bounds and multiplier signs hold. Exponential: meant as an independent
cross-check of ``exact`` in tests, for n up to about 8.
"""

import itertools

import numpy as np

from .backend import BackendOutput, Capabilities

MAX_N = 10  #: 3^10 = 59049 patterns per problem


def _solve_one(D, c, lo, hi, tol):
    n = c.size
    scale = np.max(np.abs(c), initial=0.0) + np.max(np.abs(D), initial=0.0)
    for pattern in itertools.product((0, -1, 1), repeat=n):
        pat = np.array(pattern)
        if np.any((pat == -1) & ~np.isfinite(lo)) or np.any((pat == 1) & ~np.isfinite(hi)):
            continue
        lam = np.where(pat == -1, lo, np.where(pat == 1, hi, 0.0))
        F = pat == 0
        if F.any():
            rhs = -(c[F] + D[np.ix_(F, ~F)] @ lam[~F])
            sol, *_ = np.linalg.lstsq(D[np.ix_(F, F)], rhs, rcond=None)
            if np.max(np.abs(D[np.ix_(F, F)] @ sol - rhs), initial=0) > tol * scale:
                continue
            lam[F] = sol
        w = D @ lam + c
        s = tol * scale * max(1.0, np.max(np.abs(lam)))
        ok = (np.all(lam >= lo - s) and np.all(lam <= hi + s)
              and np.all(w[pat == -1] >= -s) and np.all(w[pat == 1] <= s))
        if ok:
            return lam, "solved"
    return np.full(n, np.nan), "no pattern satisfies the conditions"


class Enumerate:
    """The ``enumerate`` backend (see the module docstring)."""

    capabilities = Capabilities(symmetric_only=False, max_n=MAX_N)
    options = {"tol": None}

    def __init__(self, name="enumerate"):
        self.name = name

    def solve(self, D, c, lo, hi, tol=1e-9):
        N, n = c.shape
        lam = np.empty((N, n))
        status = np.empty(N, dtype=object)
        for k in range(N):
            kd, kb = k // (N // D.shape[0]), k // (N // lo.shape[0])
            lam[k], status[k] = _solve_one(D[kd], c[k], lo[kb], hi[kb], tol)
        return BackendOutput.from_strings(lam, status)


def make(name="enumerate"):
    return Enumerate(name)
