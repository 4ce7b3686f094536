"""What every 3-D friction-contact backend shares: input checks, ``u = M r + q``, the
projection on the Coulomb cone, the natural map and its error, the row-wise Coulomb residual,
contact states and the equilibration.

The problem (Siconos' form, ``tests/data/fc3d-siconos/README.md``): ``u = M r + q`` with contact
``i`` at rows ``3i`` (normal), ``3i + 1``, ``3i + 2`` (tangential), and per contact De Saxce's
complementarity over the Coulomb cone ``K_i = {||r_t|| <= mu_i r_n}`` and its dual ``K_i*``:

    K_i  ∋  r_i   _|_   u_i + [mu_i ||u_t,i||, 0, 0]  ∈  K_i*,

that is one of three states (codes): ``separated`` (0: ``r_i = 0``, ``u_n >= 0``), ``stick``
(1: ``u_i = 0``, ``r_i`` in ``K_i``), ``slide`` (2: ``u_n = 0``, ``||r_t|| = mu r_n > 0``,
``r_t = -mu r_n u_t / ||u_t||``: the friction force opposes the sliding velocity).
"""

import numpy as np
import scipy.sparse as sp

from .._inputs import friction_problem

SEPARATED, STICK, SLIDE = 0, 1, 2
STATE_NAMES = ("separated", "stick", "slide")
DIM = 3


def check_problem(M, q, mu):
    """``(M, q, mu)`` checked (:func:`.._inputs.friction_problem`, ``DIM`` rows per contact)."""
    return friction_problem(M, q, mu, DIM, "normal, tangential 1, tangential 2")


def project_cone(v, mu):
    """Euclidean projection of the rows of ``v`` (n, 3) on the cones ``||x_t|| <= mu x_n``."""
    vn, vt = v[:, 0], v[:, 1:]
    s = np.hypot(vt[:, 0], vt[:, 1])
    inside = s <= mu * vn
    polar = mu * s <= -vn
    a = np.maximum(vn + mu * s, 0.0) / (1.0 + mu * mu)
    e = vt / np.where(s > 0, s, 1.0)[:, None]
    out = np.column_stack([a, (mu * a)[:, None] * e])
    out[inside] = v[inside]
    out[polar & ~inside] = 0.0
    return out


def natural_map(M, q, mu, r):
    """``F(r) = r - P_K(r - (u + [mu ||u_t||, 0, 0]))`` (3n,): zero exactly at the solutions."""
    u = (M @ r + q).reshape(-1, DIM)
    R = r.reshape(-1, DIM)
    v = u.copy()
    v[:, 0] += mu * np.hypot(u[:, 1], u[:, 2])
    return (R - project_cone(R - v, mu)).ravel()


def abh_error(M, q, mu, r):
    """Acary, Bremond and Huber's error ``||F(r)|| / ||q||`` (``||F||`` where ``q = 0``), the
    measure of their FCLib comparison; ``inf`` when ``r`` is not finite."""
    if not np.all(np.isfinite(r)):
        return np.inf
    with np.errstate(over="ignore", invalid="ignore"):
        err = float(np.linalg.norm(natural_map(M, q, mu, r)))
        nq = float(np.linalg.norm(q))
        err = err / nq if nq > 0 else err
    return err if np.isfinite(err) else np.inf


def coulomb_residual(M, q, mu, r):
    """Largest violation of De Saxce's conditions, contact by contact and row by row, each
    relative to its own terms (dimensionless, scale-invariant).

    Per contact ``i``: the force scale ``s_r = max(|r_n|, ||r_t||)``, the normal row's scale
    ``s_n = |q_k| + sum_j |M_kj r_j|`` (row ``k = 3i``) and the tangential pair's
    ``s_t = ||(s_3i+1, s_3i+2)||``; the conditions ``-r_n / s_r``, ``(||r_t|| - mu r_n) / s_r``,
    ``-u_n / s_n``, ``min(r_n / s_r, u_n / s_n)`` (complementarity), and
    ``min(||u_t|| / s_t, ||r_t + mu r_n u_t / ||u_t|| || / s_r)`` (stick, or slide against
    ``u_t``); the largest of them that is positive. Unchanged by a positive scaling of the normal
    row of ``(M, q)``, of the pair of tangential rows (one factor for both: scaling them apart
    turns the sliding direction, which changes the problem), and of a contact's force variables.
    ``inf`` when ``r`` is not finite.
    """
    if not np.all(np.isfinite(r)):
        return np.inf
    with np.errstate(over="ignore", invalid="ignore"):
        res = float(residuals(r, M @ r + q, np.abs(q) + abs(M) @ np.abs(r), mu))
    return res if np.isfinite(res) else np.inf


def residuals(r, u, terms, mu):
    """:func:`coulomb_residual` from ``r``, ``u`` and the rows' terms ``|q| + |M| |r|``."""
    tiny = np.finfo(float).tiny
    R, U, T = r.reshape(-1, DIM), u.reshape(-1, DIM), terms.reshape(-1, DIM)
    rt = np.hypot(R[:, 1], R[:, 2])
    s_r = np.maximum(np.maximum(np.abs(R[:, 0]), rt), tiny)
    s_n = np.maximum(T[:, 0], tiny)
    s_t = np.maximum(np.hypot(T[:, 1], T[:, 2]), tiny)
    ut = np.hypot(U[:, 1], U[:, 2])
    e = U[:, 1:] / np.where(ut > 0, ut, 1.0)[:, None]
    slide = np.hypot(*(R[:, 1:] + (mu * R[:, 0])[:, None] * e).T) / s_r
    slide = np.where(ut > 0, slide, 0.0)
    parts = [-R[:, 0] / s_r, (rt - mu * R[:, 0]) / s_r, -U[:, 0] / s_n,
             np.minimum(R[:, 0] / s_r, U[:, 0] / s_n), np.minimum(ut / s_t, slide)]
    worst = np.maximum.reduce(parts).max(initial=0.0)
    return worst if np.isfinite(worst) else np.inf


def diagonal_blocks(M, n):
    """The 3x3 blocks ``W_ii`` of ``M`` (n, 3, 3)."""
    W = np.zeros((n, DIM, DIM))
    if sp.issparse(M):
        C = M.tocoo()
        own = C.row // DIM == C.col // DIM
        np.add.at(W, (C.row[own] // DIM, C.row[own] % DIM, C.col[own] % DIM), C.data[own])
        return W
    idx = DIM * np.arange(n)
    for a in range(DIM):
        for b in range(DIM):
            W[:, a, b] = M[idx + a, idx + b]
    return W


def identify(M, q, mu, r):
    """The state codes (n,) an approximate solution ``r`` points to: separated where
    ``r_n W_nn <= u_n`` (the smaller side of the complementarity, in velocity units), else stick
    where the cone's slack ``(mu r_n - ||r_t||) W_tt`` exceeds ``||u_t||``, else slide."""
    n = mu.size
    u = (M @ r + q).reshape(-1, DIM)
    R = r.reshape(-1, DIM)
    W = diagonal_blocks(M, n)
    wn = np.abs(W[:, 0, 0]) + 1e-300
    wt = np.abs(W[:, 1, 1]) + np.abs(W[:, 2, 2]) + 1e-300
    codes = np.where((mu * R[:, 0] - np.hypot(R[:, 1], R[:, 2])) * wt > np.hypot(u[:, 1], u[:, 2]), STICK, SLIDE)
    return np.where(R[:, 0] * wn <= u[:, 0], SEPARATED, codes).astype(np.int8)


def states(M, q, mu, r):
    """State name of each contact at the answer ``r``: separated where ``r_n`` is at round-off
    (``<= 1e-12 max|r|``), else stick where ``||u_t|| <= 1e-10 (|q|_inf + |M|_inf |r|_inf)``,
    else slide."""
    if not np.all(np.isfinite(r)):
        return []
    u = (M @ r + q).reshape(-1, DIM)
    r_abs = np.abs(r).max(initial=0.0)
    m_abs = abs(M).max() if sp.issparse(M) else np.abs(M).max(initial=0.0)
    u_scale = np.abs(q).max() + m_abs * r_abs
    codes = np.where(np.hypot(u[:, 1], u[:, 2]) <= 1e-10 * u_scale, STICK, SLIDE)
    codes = np.where(r.reshape(-1, DIM)[:, 0] <= 1e-12 * r_abs, SEPARATED, codes)
    return [STATE_NAMES[c] for c in codes]


def equilibrate(M, q, n):
    """The same problem with ``M`` and ``q`` scaled: ``(Ms, qs, scale)`` with ``Ms = D M D``,
    ``qs = D q / sigma``, ``r = scale * rs`` (``scale = sigma D``, per row). ``D`` is constant per
    contact (``1 / sqrt(max |W_ii|)``, else of the contact's rows), which keeps the cones, the
    symmetry and the definiteness of ``M``; ``sigma = max |D q|``. The backends then see a
    problem of unit scale, so their absolute thresholds act the same in any units."""
    W = np.abs(diagonal_blocks(M, n)).max(axis=(1, 2))
    rows = np.asarray(abs(M).max(axis=1).todense()).ravel() if sp.issparse(M) else np.abs(M).max(axis=1)
    rows = rows.reshape(-1, DIM).max(axis=1)
    size = np.where(W > 0, W, np.where(rows > 0, rows, 1.0))
    d = np.repeat(1.0 / np.sqrt(size), DIM)
    Ms = sp.csr_matrix(sp.diags(d) @ M @ sp.diags(d)) if sp.issparse(M) else d[:, None] * M * d[None, :]
    sigma = np.abs(d * q).max()
    sigma = sigma if 0 < sigma < np.inf else 1.0
    return Ms, d * q / sigma, sigma * d
