"""The exact answer of a state pattern: Newton's method on the smooth system of the identified
states, shared by the 3-D backends as their last step.

Per contact, by state (``_core``): separated ``r_i = 0``; stick ``u_i = 0``; slide ``u_n = 0``,
``||r_t|| - mu r_n = 0`` and ``u_t x r_t = u_t1 r_t2 - u_t2 r_t1 = 0`` (the velocity along the
force's line; its sign, against the force, is checked by the residual after). The system is
smooth near a sliding force, so Newton's method from an iterate of NSGS or of a fixed point ends
at round-off in a few steps. ``M`` may be singular (more contact rows than degrees of freedom):
the steps solve ``(J + eps E) d = -G`` with ``E`` the identity on the velocity equations of stick
and slide contacts, a proximal regularization whose repetition converges on consistent systems.
"""

import warnings

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._core import DIM, SEPARATED, SLIDE, STICK, coulomb_residual, identify

#: the proximal regularization of the steps, relative to the diagonal of the equilibrated ``M``
PROXIMAL = 1e-10


def pattern_system(M, q, mu, r, codes):
    """``(G, J, E)``: the pattern's equations at ``r`` (3n,), their Jacobian and the diagonal
    ``E`` (3n,) of the rows to regularize (sparse ``J`` where ``M`` is sparse)."""
    n = mu.size
    u = M @ r + q
    R, U = r.reshape(-1, DIM), u.reshape(-1, DIM)
    sep, stick, slide = codes == SEPARATED, codes == STICK, codes == SLIDE
    i = np.arange(n)
    G = np.where(np.repeat(sep, DIM), r, u)
    rt = np.hypot(R[:, 1], R[:, 2])
    G[DIM * i[slide] + 1] = rt[slide] - mu[slide] * R[slide, 0]
    G[DIM * i[slide] + 2] = U[slide, 1] * R[slide, 2] - U[slide, 2] * R[slide, 1]
    # J = S M + C: S takes rows of M (velocity equations), C the terms in r alone
    s_rows, s_cols, s_vals, c_rows, c_cols, c_vals = [], [], [], [], [], []
    for a in range(DIM):
        on = stick | (slide if a == 0 else False)
        s_rows.append(DIM * i[on] + a), s_cols.append(DIM * i[on] + a), s_vals.append(np.ones(on.sum()))
        c_rows.append(DIM * i[sep] + a), c_cols.append(DIM * i[sep] + a), c_vals.append(np.ones(sep.sum()))
    k = i[slide]
    e = R[slide, 1:] / np.where(rt[slide] > 0, rt[slide], 1.0)[:, None]
    s_rows += [DIM * k + 2, DIM * k + 2]
    s_cols += [DIM * k + 1, DIM * k + 2]
    s_vals += [R[slide, 2], -R[slide, 1]]
    c_rows += [DIM * k + 1] * 3 + [DIM * k + 2] * 2
    c_cols += [DIM * k, DIM * k + 1, DIM * k + 2, DIM * k + 2, DIM * k + 1]
    c_vals += [-mu[slide], e[:, 0], e[:, 1], U[slide, 1], -U[slide, 2]]
    m = DIM * n
    S = sp.csr_matrix((np.concatenate(s_vals), (np.concatenate(s_rows), np.concatenate(s_cols))), shape=(m, m))
    C = sp.csr_matrix((np.concatenate(c_vals), (np.concatenate(c_rows), np.concatenate(c_cols))), shape=(m, m))
    J = S @ M + C
    E = np.zeros(m)
    E[DIM * i[stick]], E[DIM * i[stick] + 1], E[DIM * i[stick] + 2] = 1.0, 1.0, 1.0
    E[DIM * i[slide]] = 1.0
    return G, (sp.csc_matrix(J) if sp.issparse(M) else np.asarray(J)), E


def _factor(J, E, eps):
    """A solve function for ``J + eps diag(E)``, or None where it is singular."""
    if sp.issparse(J):
        try:
            return spla.splu(sp.csc_matrix(J + sp.diags(eps * E))).solve
        except RuntimeError:
            return None
    A = J + np.diag(eps * E)
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():   # singular: refused below
            warnings.simplefilter("ignore", la.LinAlgWarning)
            lu = la.lu_factor(A, check_finite=False)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not np.all(np.isfinite(lu[0])) or np.abs(np.diag(lu[0])).min() == 0.0:
        return None
    return lambda rhs: la.lu_solve(lu, rhs, check_finite=False)


def newton_pattern(M, q, mu, r, codes, max_iter=30):
    """Newton's method on :func:`pattern_system` from ``r``: the last iterate, separated forces
    set to exactly zero (None where a step is singular or the iterate is not finite)."""
    r = r.copy()
    scale = max(np.abs(r).max(initial=0.0), 1e-300)
    sep = np.repeat(codes == SEPARATED, DIM)
    r[sep] = 0.0
    best, best_norm = r.copy(), np.inf
    for _ in range(max_iter):
        G, J, E = pattern_system(M, q, mu, r, codes)
        norm = np.abs(G).max(initial=0.0)
        if not np.isfinite(norm):
            return None
        if norm < best_norm:
            best, best_norm = r.copy(), norm
        solve = _factor(J, E, PROXIMAL)
        if solve is None:
            return None
        step = solve(-G)
        if not np.all(np.isfinite(step)):
            return None
        r = r + step
        r[sep] = 0.0
        if np.abs(step).max() <= 1e-15 * scale:
            break
    return best if best_norm < np.abs(pattern_system(M, q, mu, r, codes)[0]).max() else r


def exact_rows(r, mu, codes):
    """``r`` with the pattern's force conditions made exact: ``r_i = 0`` separated,
    ``||r_t|| = mu r_n`` sliding, and a sticking force inside its cone (a change at round-off of
    the force, which a solve leaves there: at a contact whose force is far below the others'
    it is not round-off of that contact's own scale)."""
    R = r.reshape(-1, DIM).copy()
    R[codes == SEPARATED] = 0.0
    R[:, 0] = np.maximum(R[:, 0], 0.0)
    rt = np.hypot(R[:, 1], R[:, 2])
    cap = mu * R[:, 0]
    fix = (codes == SLIDE) & (rt > 0) | (rt > cap)
    R[fix, 1:] *= (cap[fix] / np.where(rt[fix] > 0, rt[fix], 1.0))[:, None]
    return R.ravel()


def polish(M, q, mu, r, codes=None):
    """The exact answer of the pattern ``r`` points to where it is better (row-wise Coulomb
    residual) than ``r``: ``(r, residual, polished)``."""
    res = coulomb_residual(M, q, mu, r)
    if not np.all(np.isfinite(r)):
        return r, res, False
    codes = identify(M, q, mu, r) if codes is None else codes
    best, best_res, polished = r, res, False
    new = newton_pattern(M, q, mu, r, codes)
    for cand in ([exact_rows(r, mu, codes)] if new is None else [exact_rows(new, mu, codes), exact_rows(r, mu, codes)]):
        cand_res = coulomb_residual(M, q, mu, cand)
        if cand_res < best_res:
            best, best_res, polished = cand, cand_res, True
    return best, best_res, polished
