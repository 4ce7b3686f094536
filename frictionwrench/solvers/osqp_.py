"""``osqp``: the ADMM solver OSQP through its own Python API.

Supports: dense PSD ``D`` (upper triangle), bounds as ``l <= I x <= u`` (infinite
bounds allowed). Set up once and updated in place (``Px``, ``q``, ``l``, ``u``);
warm-started from the previous problem's solution and duals, and solution
polishing on (an active-set refinement that makes the answer exact when it
succeeds). ``tol`` sets ``eps_abs`` and ``eps_rel``; OSQP's defaults (1e-3) are far
from 1e-6 accuracy in ``lam``.
"""

import numpy as np
import osqp
import scipy.sparse as sp

from ._batch import problems, quiet_stdout, triu_csc, triu_values
from .backend import BackendOutput, Capabilities


class OSQP:
    """The ``osqp`` backend (see the module docstring)."""

    capabilities = Capabilities(monotone_lcp=True, warm_start=True, sparse=True)
    options = {"tol": None, "max_iter": 20000, "polish": True}

    def __init__(self, name="osqp"):
        self.name = name

    def solve(self, D, c, lo, hi, tol=1e-9, max_iter=20000, polish=True):
        N, n = c.shape
        lam = np.full((N, n), np.nan)
        status = np.empty(N, dtype=object)
        iters = np.zeros(N, dtype=np.int64)
        with quiet_stdout():
            _run(D, c, lo, hi, tol, max_iter, polish, lam, status, iters)
        return BackendOutput.from_strings(lam, status, {"iterations": iters})

    def solve_qp(self, P, q, G, h, tol=1e-9, max_iter=20000, polish=True):
        return solve_qp(P, q, G, h, tol, max_iter, polish)


def make(name="osqp"):
    return OSQP(name)


def _run(D, c, lo, hi, tol, max_iter, polish, lam, status, iters):
    n = c.shape[1]
    prob = None
    for k, Dk, ck, lok, hik, new_D, new_b in problems(D, c, lo, hi):
        try:
            if prob is None:
                prob = osqp.OSQP()
                prob.setup(triu_csc(Dk), ck, sp.eye(n, format="csc"), lok, hik, verbose=False,
                           eps_abs=float(tol), eps_rel=float(tol), max_iter=int(max_iter),
                           polishing=bool(polish), warm_starting=True)
            else:
                prob.update(q=ck, **({"Px": triu_values(Dk)} if new_D else {}),
                            **({"l": lok, "u": hik} if new_b else {}))
            res = prob.solve(raise_error=False)
        except Exception as exc:  # noqa: BLE001 -- OSQP raises its own errors (non-convex data, ...)
            status[k], prob = f"osqp: {type(exc).__name__}: {exc}", None
            continue
        raw = res.info.status
        status[k] = "solved" if raw == "solved" else f"osqp: {raw}"
        lam[k] = res.x
        iters[k] = res.info.iter


def solve_qp(P, q, G, h, tol=1e-9, max_iter=20000, polish=True):
    """``min 0.5 x^T P x + q^T x  s.t.  G x <= h, x >= 0`` (one problem): ``(x, status)``."""
    n = q.size
    prob = osqp.OSQP()
    with quiet_stdout():
        prob.setup(sp.csc_matrix(np.triu(P)), q, sp.vstack([sp.csc_matrix(G), sp.eye(n)], format="csc"),
                   np.concatenate([np.full(h.size, -np.inf), np.zeros(n)]),
                   np.concatenate([h, np.full(n, np.inf)]), verbose=False, eps_abs=float(tol),
                   eps_rel=float(tol), max_iter=int(max_iter), polishing=bool(polish))
        res = prob.solve(raise_error=False)
    return res.x, "solved" if res.info.status == "solved" else f"osqp: {res.info.status}"
