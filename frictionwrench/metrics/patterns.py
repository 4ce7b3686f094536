"""Contact patterns of a system with several contacts or friction cones (docs/model.md section 9).

A pattern fixes each frictionless unilateral row active or separated and each cone separated, stick,
slide+ or slide-; where ``lambda(tau)`` is positively homogeneous (bounds 0 or infinite, no external
wrench) it is linear in ``tau`` on the pattern's polyhedral cone of torques (:func:`pattern_maps`),
where a quadratic form is maximized exactly on the ellipsoid (:func:`cone_max`). :func:`row_reach`
gives the largest force of each row, :func:`never_binding` the systems whose finite bounds are
reached nowhere on the ellipsoid (``mu_s >= mu_crit``: scenario 2 is then scenario 3 exactly).
"""

import itertools
from typing import NamedTuple

import numpy as np

from ..errors import InputError

#: largest number of contact patterns (each frictionless contact active or separated, each cone
#: separated, stick, slide+ or slide-) enumerated exactly; beyond, the maxima are sampled
MAX_PATTERNS = 4 ** 6


def pattern_layout(problem):
    """``(n_u, cones)``: the frictionless unilateral rows that are not a cone's normal row, and the
    number of cone pairs, of the batched problem of a system (the factors of its pattern count)."""
    _, unilateral, _ = problem.row_kinds()
    normal = set(problem.cones[0])
    return sum(1 for i in np.flatnonzero(unilateral) if i not in normal), len(normal)



def contact_patterns(problem):
    """Every contact pattern ``(codes of the unilateral rows (0, 1) ..., codes of the cones (0..3) ...)``
    of ``problem``, or :class:`InputError` naming their number where it exceeds :data:`MAX_PATTERNS`."""
    n_u, m = pattern_layout(problem)
    count = 2 ** n_u * 4 ** m
    if count > MAX_PATTERNS:
        raise InputError(f"{m} contacts with friction and {n_u} without have {count:.3g} contact patterns "
                         f"(4 per contact with friction, 2 per one without), too many to enumerate exactly "
                         f"(at most {MAX_PATTERNS})")
    return itertools.product(*[(0, 1)] * n_u, *[range(4)] * m)



def pattern_maps(problem, codes_u, codes_c):
    """``lambda = P tau`` (K, n, n_a) and ``w = Wp tau`` on the region of one pattern without
    affine terms (no external wrench, bounds 0 or infinite), and its constraints ``g tau >= 0``
    (K, m, n_a): unilateral rows active (``lambda >= 0``) or separated (``w >= 0``); cones
    separated (``w_n >= 0``), stick (``mu lambda_n -+ lambda_t >= 0``), slide+ (``lambda_n >= 0``,
    ``-w_t >= 0``), slide- (``lambda_n >= 0``, ``w_t >= 0``). None where the pattern is singular."""
    D, C = problem.D, problem.C
    K, n, n_a = C.shape
    _, unilateral, zero = problem.row_kinds()
    normal, tangent, mu = problem.cones
    uni = [i for i in np.flatnonzero(unilateral) if i not in set(normal)]
    eye = np.eye(n)
    A, R = D.copy(), -C.copy()
    fixed = list(np.flatnonzero(zero)) + [i for i, code in zip(uni, codes_u) if code == 0]
    for j, code in enumerate(codes_c):
        if code == 0:
            fixed += [normal[j], tangent[j]]
        elif code >= 2:
            A[:, tangent[j]] = eye[tangent[j]] - (1.0 if code == 2 else -1.0) * mu[j] * eye[normal[j]]
            R[:, tangent[j]] = 0.0
    for i in fixed:
        A[:, i], R[:, i] = eye[i], 0.0
    if np.any(np.linalg.cond(A) > 1e13):
        return None
    P = np.linalg.solve(A, R)
    Wp = D @ P + C
    g = [P[:, i] if code == 1 else Wp[:, i] for i, code in zip(uni, codes_u)]
    for j, code in enumerate(codes_c):
        i_n, i_t = normal[j], tangent[j]
        if code == 0:
            g.append(Wp[:, i_n])
        elif code == 1:
            g += [mu[j] * P[:, i_n] - P[:, i_t], mu[j] * P[:, i_n] + P[:, i_t]]
        else:
            g += [P[:, i_n], (-1.0 if code == 2 else 1.0) * Wp[:, i_t]]
    return P, np.stack(g, axis=1) if g else np.zeros((K, 0, n_a))



def cone_max(H, h):
    """Max of ``x^T H x`` over unit ``x`` with ``h x >= 0`` (batched, h (K, m, n_a)), and a maximizer.

    A maximizer is a top eigenvector of ``H`` restricted to the subspace where its active
    constraints vanish (the Rayleigh quotient has no other local maxima on a sphere), so every
    set S of at most ``n_a - 1`` constraints gives two candidates ``+-`` the top eigenvector on
    ``null(h_S)``; the feasible ones are compared. ``0`` (``tau = 0``) where none is feasible.
    """
    K, m, n_a = h.shape
    best, arg = np.zeros(K), np.zeros((K, n_a))
    scale = np.linalg.norm(h, axis=-1) + 1e-300
    for size in range(min(m, n_a - 1) + 1):
        for S in itertools.combinations(range(m), size):
            if size:
                U = np.linalg.svd(np.swapaxes(h[:, list(S)], 1, 2))[0]          # (K, n_a, n_a)
                N = U[:, :, size:]
            else:
                N = np.broadcast_to(np.eye(n_a), (K, n_a, n_a))
            Hs = np.swapaxes(N, 1, 2) @ H @ N
            vals, vecs = np.linalg.eigh(0.5 * (Hs + np.swapaxes(Hs, 1, 2)))
            x = np.einsum("kij,kj->ki", N, vecs[..., -1])
            for sign in (1.0, -1.0):
                ok = np.all(np.einsum("kmi,ki->km", h, sign * x) >= -1e-10 * scale, axis=1)
                better = ok & (vals[:, -1] > best)
                best = np.where(better, vals[:, -1], best)
                arg = np.where(better[:, None], sign * x, arg)
    return best, arg



class RowReach(NamedTuple):
    """The largest ``|lambda_i|`` of some rows over the torque ellipsoid (:func:`row_reach`), per system:
    ``value`` (K, r) in N, the ``pattern`` (K, r) index that attains it (-1: none, ``lambda_i = 0``)
    and a torque ``tau`` (K, r, n_a) in N m on the ellipsoid's boundary where it is attained."""

    value: np.ndarray
    pattern: np.ndarray
    tau: np.ndarray



def row_reach(problem, rows):
    """:class:`RowReach` of ``rows`` where ``lambda(tau)`` is positively homogeneous (bounds 0 or
    infinite, no external wrench: scenario 3, or the wheels' boxes removed): on each contact pattern
    of :func:`contact_patterns` ``lambda = P tau`` on a polyhedral cone of torques, and the largest
    ``|(P tau)_i|`` there is the largest eigenvalue of ``P_i^T P_i`` on that cone (:func:`cone_max`),
    so ``value`` is exact. ``pattern`` indexes the patterns in the order ``contact_patterns`` gives them."""
    rows = np.asarray(rows, dtype=int)
    K, n, n_a = problem.C.shape
    Li = np.linalg.inv(np.linalg.cholesky(problem.W))        # x = L^T tau on the unit sphere: tau = L^-T x
    n_u, _ = pattern_layout(problem)
    value, pattern, tau = np.zeros((K, rows.size)), np.full((K, rows.size), -1), np.zeros((K, rows.size, n_a))
    for index, codes in enumerate(contact_patterns(problem) if rows.size else ()):
        maps = pattern_maps(problem, codes[:n_u], codes[n_u:])
        if maps is None:
            continue
        P, g = maps
        h = g @ np.swapaxes(Li, 1, 2)
        for r, i in enumerate(rows):
            grad = Li @ P[:, i, :, None]                                   # (K, n_a, 1): x-space gradient
            val, x = cone_max(grad @ np.swapaxes(grad, 1, 2), h)
            better = np.sqrt(val) > value[:, r]
            value[:, r] = np.where(better, np.sqrt(val), value[:, r])
            pattern[:, r] = np.where(better, index, pattern[:, r])
            tau[:, r] = np.where(better[:, None], np.einsum("kba,kb->ka", Li, x), tau[:, r])
    return RowReach(value, pattern, tau)



def eigen_reason(problem):
    """None where the method "eigen" applies to every system of ``problem``, else why not."""
    if problem.has_ground:
        return "the ground's limit sets (ellipses, ellipsoids) make lambda not homogeneous in tau"
    if np.any(problem.f_obj != 0):
        return "an external wrench on the object makes lambda affine, not homogeneous, in tau"
    free, unilateral, zero = problem.row_kinds()
    if not np.all(free | unilateral | zero):
        return "finite nonzero bounds (scenario 2 with mu > 0) make lambda not homogeneous in tau"
    n_u, m = pattern_layout(problem)
    if (m or n_u > 1) and 2 ** n_u * 4 ** m > MAX_PATTERNS:
        return (f"{m} contacts with friction and {n_u} without have {2 ** n_u * 4 ** m:.3g} contact patterns, "
                f"more than the {MAX_PATTERNS} enumerated exactly")
    return None


def never_binding(problem, margin=1e-9):
    """(K,) True where no finite nonzero bound is reached anywhere on the torque ellipsoid.

    Where the bounds are removed, ``lambda = -K_S tau`` on each contact pattern ``S`` (contact
    active or separated) and ``max |lambda_k|`` over ``tau^T W tau <= 1`` is ``sqrt(g^T W^-1 g)``
    for the row ``g`` of ``K_S`` (as :func:`~frictionwrench.critical_friction`, which this is for
    the bounds of the system). Where that stays below every bound (by the relative ``margin``,
    for round-off), the box LCP's solution is the unbounded one for every torque of the
    ellipsoid, so the maxima are those of the opened system, exact by the method "eigen".
    """
    K, n = problem.lo.shape
    if problem.has_ground:       # the sticking answer inside every limit set: not decided here
        return np.zeros(K, dtype=bool)
    opened = problem.opened()
    free, unilateral, _ = opened.row_kinds()
    at_lo, at_hi = problem.finite_bounds()
    room = np.minimum(np.where(at_hi, problem.hi, np.inf), np.where(at_lo, -problem.lo, np.inf))
    if eigen_reason(opened) is not None:
        return np.zeros(K, dtype=bool)
    if opened.cones[0].size or unilateral.sum() > 1:          # contact patterns: their exact reach
        bounded = np.flatnonzero(np.any(np.isfinite(room), axis=0))
        return np.all(row_reach(opened, bounded).value <= (1 - margin) * room[:, bounded], axis=1)
    rows = np.arange(n)
    reach = np.zeros((K, n))
    Winv = np.linalg.inv(problem.W)
    for S in [rows[free | unilateral]] + ([rows[free]] if unilateral.any() else []):
        if S.size == 0:
            continue
        g = np.linalg.pinv(problem.D[:, S[:, None], S]) @ problem.C[:, S]          # lambda_S = -g tau
        reach[:, S] = np.maximum(reach[:, S], np.sqrt(np.maximum(np.einsum("kia,kab,kib->ki", g, Winv, g), 0)))
    return np.all(reach <= (1 - margin) * room, axis=1)

