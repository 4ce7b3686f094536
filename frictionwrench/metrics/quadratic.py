"""The quadratic model of a contact pattern and the trust-region subproblems of the searches.

On the region of a box pattern (each row free or at one of its bounds), ``lambda`` is affine in the
ball coordinates ``x`` (:func:`pattern_map`), so ``Psi`` and ``Omega`` are convex quadratics
``x^T H x + 2 h^T x + q0`` there (:func:`metric_quadratic`); their maxima on the sphere, or on the
ball within an affine set, are trust-region problems solved by the secular equation
(:func:`sphere_trs`, :func:`affine_trs`). The sampled and the piecewise methods share them.
"""

import numpy as np

from ._trs import sphere_multiplier


def pattern_map(D, CT, c_ext, lo, hi, active):
    """``lambda = P x + p`` (``P`` (N, n, m), ``p`` (N, n)) on the region of the box patterns ``active``
    (N, n) in {-1, 0, 1} (at ``lo``, free, at ``hi``): ``lambda_F = -D_FF^-1 (CT_F x + c_ext_F + D_FB
    beta_B)``, ``lambda_B = beta_B`` (the bounds); the pseudo-inverse where ``D_FF`` is singular
    (dependent rows: the minimum-norm multipliers)."""
    n = active.shape[-1]
    free = active == 0
    both = free[:, :, None] & free[:, None, :]
    M = np.where(both, D, np.eye(n))
    try:
        Minv = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        Minv = np.linalg.pinv(M)
    beta = np.where(active < 0, lo, np.where(active > 0, hi, 0.0))
    rhs_P = np.where(free[:, :, None], -CT, 0.0)
    rhs_p = np.where(free, -(c_ext + np.einsum("nij,nj->ni", D, beta)), beta)
    return Minv @ rhs_P, np.einsum("nij,nj->ni", Minv, rhs_p)


def metric_quadratic(which, P, p, D, G, Ioi, f_obj):
    """``(H (N, m, m), h (N, m), q0 (N,))`` of ``Psi = lambda^T D lambda`` (``which`` 0) or
    ``Omega = y^T I_obj^-1 y``, ``y = G lambda + f_obj`` (1), for ``lambda = P x + p``."""
    if which == 0:
        Y, y, Wm = P, p, D
    else:
        Y = G @ P
        y = np.einsum("nri,ni->nr", G, p) + f_obj
        Wm = np.broadcast_to(Ioi, (P.shape[0], 3, 3))
    WY = Wm @ Y
    H = np.swapaxes(Y, 1, 2) @ WY
    H = 0.5 * (H + np.swapaxes(H, 1, 2))
    return H, np.einsum("nia,ni->na", WY, y), np.einsum("ni,nij,nj->n", y, Wm, y)


def quad(H, h, q0, x):
    """``x^T H x + 2 h^T x + q0`` (batched)."""
    return np.einsum("na,nab,nb->n", x, H, x) + 2 * np.einsum("na,na->n", h, x) + q0


def sphere_trs(H, h, rho, x_ref, iterations=64):
    """Maximize ``x^T H x + 2 h^T x`` on ``|x| = rho`` (batched); returns ``x`` and the multiplier.

    ``x = V beta / (mu - e)`` with ``mu >= e_max`` solving ``|x| = rho`` by bisection; in the
    hard case (``h`` orthogonal to the top eigenvector) that eigenvector is added, with the
    sign of ``x_ref``.
    """
    e, V = np.linalg.eigh(H)
    beta = np.einsum("nia,ni->na", V, h)
    mu = sphere_multiplier(e, beta, np.ascontiguousarray(rho, dtype=float), iterations)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where((mu[:, None] - e > 0) & (beta != 0), beta / (mu[:, None] - e), 0.0)
    short = np.clip(rho[:, None] ** 2 - np.sum(z ** 2, axis=1, keepdims=True), 0, None)
    top = V[:, :, -1]
    sign = np.where(np.sum(top * x_ref, axis=1, keepdims=True) >= 0, 1.0, -1.0)
    x = np.einsum("nia,na->ni", V, z) + np.sqrt(short) * sign * top
    nrm = np.linalg.norm(x, axis=1, keepdims=True)
    x = np.where(nrm > 0, x * rho[:, None] / np.maximum(nrm, 1e-300), x)
    return x, mu



def affine(A, g0, mask):
    """The affine set ``{A_j x + g0_j = 0, j in mask}`` (unit rows ``A_j``): its least-norm point
    ``x0`` (N, m), the projector ``Pn`` onto its directions (N, m, m), and ``ok`` where it is
    consistent and meets the unit ball. By the eigenvectors of ``A_E^T A_E``."""
    Am = np.where(mask[..., None], A, 0.0)
    bm = np.where(mask, -g0, 0.0)
    e, V = np.linalg.eigh(np.swapaxes(Am, 1, 2) @ Am)
    keep = e > 1e-10 * np.maximum(e[:, -1:], 1.0)
    inv = np.where(keep, 1.0 / np.where(keep, e, 1.0), 0.0)
    x0 = np.einsum("nab,nb,ncb,nc->na", V, inv, V, np.einsum("nja,nj->na", Am, bm))
    Pn = np.einsum("nab,nb,ncb->nac", V, (~keep).astype(float), V)
    resid = np.max(np.abs(np.where(mask, np.einsum("nja,na->nj", Am, x0) - bm, 0.0)), axis=1, initial=0.0)
    ok = (np.sum(x0 ** 2, axis=1) <= 1 + 1e-12) & (resid <= 1e-9)
    return x0, Pn, ok



def affine_trs(H, h, aff, x_ref):
    """Maximize the convex ``x^T H x + 2 h^T x`` on the unit ball within the affine set ``aff``.

    The maximum lies on the sphere (fact 1): ``x = x0 + z`` with ``x0`` the least-norm point
    of the affine set and ``z`` in its direction space, ``|z|^2 = 1 - |x0|^2`` (a sphere
    trust-region problem after shifting the excluded directions below every eigenvalue).
    Returns ``x`` (N, m) and ``ok`` (the affine set meets the ball).
    """
    x0, Pn, ok = aff
    m = h.shape[1]
    rho = np.sqrt(np.clip(1.0 - np.sum(x0 ** 2, axis=1), 0, None))
    shift = 1.0 + np.trace(H, axis1=1, axis2=2)
    Hr = Pn @ H @ Pn - shift[:, None, None] * (np.eye(m) - Pn)
    hr = np.einsum("nab,nb->na", Pn, np.einsum("nab,nb->na", H, x0) + h)
    z, _ = sphere_trs(0.5 * (Hr + np.swapaxes(Hr, 1, 2)), hr, rho, x_ref - x0)
    z = np.einsum("nab,nb->na", Pn, z)
    nz = np.linalg.norm(z, axis=1, keepdims=True)
    z = np.where(nz > 0, z * rho[:, None] / np.maximum(nz, 1e-300), z)
    return x0 + z, ok

