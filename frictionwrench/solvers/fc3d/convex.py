"""``convex``: the convex relaxation of the 3-D Coulomb problem, a DIFFERENT MODEL.

Dropping De Saxce's term ``mu ||u_t||`` gives the cone complementarity problem
``K ∋ r _|_ u = M r + q ∈ K*`` (Anitescu, Math. Program. 105, 2006), for symmetric positive
semidefinite ``M`` the optimality condition of the second-order cone program

    min 0.5 r^T M r + q^T r   s.t.  (mu_i r_n,i, r_t,i) in SOC_3.

A sliding contact then gets ``u_n = mu ||u_t|| > 0``: it separates while it slides, which
Coulomb's law forbids, so the answer is a Coulomb solution only where nothing slides (the
``fixed_point`` backend iterates this program to one that is). Its ``error`` and ``residual``
are the Coulomb ones, as for every backend, and ``success`` only where they are within
``tol``; ``extras["relaxation_error"]`` is the error in its own model. ``M``'s symmetric part is
used (``fixed_point.split``); ``engine``: ``"clarabel"`` or ``"cvxpy"``.
"""

import numpy as np

from ._core import DIM, coulomb_residual, project_cone
from .fixed_point import SOCP, split

OPTIONS = {"tol": 1e-10, "engine": "clarabel", "ipm_tol": 1e-10}


def relaxation_error(M, q, mu, r):
    """``||r - P_K(r - u)|| / ||q||``: zero at the relaxation's solutions."""
    R = r.reshape(-1, DIM)
    F = R - project_cone(R - (M @ r + q).reshape(-1, DIM), mu)
    return float(np.linalg.norm(F) / max(np.linalg.norm(q), 1e-300))


def solve(M, q, mu, tol=1e-10, engine="clarabel", ipm_tol=1e-10):
    """``(r, status, extras)``: the relaxation's answer, not polished to a Coulomb pattern."""
    S, A = split(M)
    r, raw = SOCP(S, mu, engine, ipm_tol).solve(q)
    extras = {"engine": engine, "model": "convex relaxation", "asymmetry_dropped": float(abs(A).max()) if A.nnz else 0.0,
              "relaxation_error": relaxation_error(M, q, mu, r) if np.all(np.isfinite(r)) else np.inf}
    if raw != "solved":
        return r, f"convex relaxation: {engine} stopped with {raw}", extras
    if coulomb_residual(M, q, mu, r) <= tol:
        return r, "solved (the convex relaxation's answer is a Coulomb solution here)", extras
    return r, ("convex relaxation solved; its answer is not a Coulomb solution (the relaxation lets a "
               "sliding contact separate)"), extras
