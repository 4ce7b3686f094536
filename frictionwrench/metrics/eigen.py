"""Method "eigen": exact maxima where ``lambda(tau)`` is positively homogeneous (eqs. 32-34).

Without an external wrench and with every bound 0 or infinite (scenarios 1 and 3, scenario 2 with
``mu = 0``, point contacts) ``lambda(tau)`` is linear on each contact pattern's cone of torques, so
each maximum is the largest generalized eigenvalue of a quadratic form against ``W`` per pattern:
one unilateral row gives the halves of the ellipsoid (contact active or separated); several contacts
or friction cones every pattern of :mod:`.patterns`, each maximized on its cone.
"""

import numpy as np

from .patterns import cone_max, contact_patterns, pattern_layout, pattern_maps
from .result import Maxima

def _top_eig(Q, W):
    """Largest generalized eigenpairs of ``Q v = e W v`` (batched), ``v^T W v = 1``."""
    L = np.linalg.cholesky(W)
    Li = np.linalg.inv(L)
    Qt = Li @ (0.5 * (Q + np.swapaxes(Q, -1, -2))) @ np.swapaxes(Li, -1, -2)
    vals, vecs = np.linalg.eigh(0.5 * (Qt + np.swapaxes(Qt, -1, -2)))
    v = np.einsum("...ba,...b->...a", Li, vecs[..., -1])            # L^-T y
    return np.maximum(vals[..., -1], 0.0), v



def eigen(problem):
    """Exact maxima by generalized eigenvalues per contact pattern (see the module doc)."""
    free, unilateral, _ = problem.row_kinds()
    if problem.cones[0].size or unilateral.sum() > 1:   # cone rows, several contacts: docs/model.md section 9
        return _eigen_patterns(problem)
    D, C, G, W = problem.D, problem.C, problem.G, problem.W
    (K, n, n_a) = C.shape
    rows = np.arange(n)
    # patterns: the unilateral row active (lambda_u >= 0) or separated (w_u >= 0), free rows always held
    patterns = [rows[free | unilateral]] + ([rows[free]] if unilateral.any() else [])
    u = int(np.flatnonzero(unilateral)[0]) if unilateral.any() else None
    best = {key: (np.zeros(K), np.zeros((K, n_a))) for key in ("psi", "omega")}
    Ioi = np.linalg.inv(problem.I_obj)
    for S in patterns:
        if S.size == 0:     # nothing held: lambda = 0
            continue
        Kmat = np.linalg.pinv(D[:, S[:, None], S]) @ C[:, S]         # lambda_S = -K tau
        GK = G[:, :, S] @ Kmat
        forms = {"psi": np.swapaxes(C[:, S], 1, 2) @ Kmat, "omega": np.swapaxes(GK, 1, 2) @ Ioi @ GK}
        for key, Q in forms.items():
            val, v = _top_eig(Q, W)
            if u is None:   # no unilateral row: the value is even in tau
                sign = np.ones(K)
            elif u in S:    # contact active: needs lambda_u = -(K tau)_u >= 0
                sign = -np.einsum("ka,ka->k", Kmat[:, list(S).index(u)], v)
            else:           # separated: needs w_u = C_u tau + D_uS lambda_S >= 0
                sign = (np.einsum("ka,ka->k", C[:, u], v)
                        - np.einsum("ki,ki->k", D[:, u, S], np.einsum("kia,ka->ki", Kmat, v)))
            v = np.where((sign >= 0)[:, None], v, -v)
            better = val > best[key][0]
            best[key] = (np.where(better, val, best[key][0]), np.where(better[:, None], v, best[key][1]))
    return Maxima(best["psi"][0], best["omega"][0], best["psi"][1], best["omega"][1], "eigen")



def _eigen_patterns(problem):
    """Exact maxima where ``lambda(tau)`` is positively homogeneous, for several unilateral rows
    and cone rows: every pattern (unilateral rows active or separated, cones separated, stick,
    slide+ or slide-) is linear in ``tau`` on a polyhedral cone of torques, where each metric is
    maximized exactly by :func:`_cone_max`; the best pattern wins. Where a torque has several
    solutions, this is the maximum over all of them."""
    n_u, _ = pattern_layout(problem)
    K, n, n_a = problem.C.shape
    L = np.linalg.cholesky(problem.W)
    Li = np.linalg.inv(L)                      # x = L^T tau on the unit sphere: tau = L^-T x
    Ioi = np.linalg.inv(problem.I_obj)
    best = {key: (np.zeros(K), np.zeros((K, n_a))) for key in ("psi", "omega")}
    for codes in contact_patterns(problem):
        maps = pattern_maps(problem, codes[:n_u], codes[n_u:])
        if maps is None:
            continue
        P, g = maps
        GP = problem.G @ P
        forms = {"psi": np.swapaxes(P, 1, 2) @ problem.D @ P, "omega": np.swapaxes(GP, 1, 2) @ Ioi @ GP}
        h = g @ np.swapaxes(Li, 1, 2)          # g tau = g L^-T x
        for key, Q in forms.items():
            val, x = cone_max(Li @ Q @ np.swapaxes(Li, 1, 2), h)
            better = val > best[key][0]
            tau = np.einsum("kba,kb->ka", Li, x)  # L^-T x
            best[key] = (np.where(better, val, best[key][0]), np.where(better[:, None], tau, best[key][1]))
    return Maxima(best["psi"][0], best["omega"][0], best["psi"][1], best["omega"][1], "eigen")

