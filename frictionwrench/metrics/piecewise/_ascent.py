"""Local ascent by the region quadratics, with the kinks (region boundaries) handled exactly
(docs/algorithms.md: the local ascent)."""

import numpy as np

from ..quadratic import affine, affine_trs
from ._cells import _rank_within
from ._region import KINK_TOL, STEP_GAIN

def _snap(aff, x, ball):
    """Nearest point to ``x`` of the affine set ``aff`` on the sphere (in the ball with ``ball``)."""
    x0, Pn, ok = aff
    v = np.einsum("nab,nb->na", Pn, x)
    r2 = 1.0 - np.sum(x0 ** 2, axis=1)
    vn = np.linalg.norm(v, axis=1, keepdims=True)
    on = x0 + v * np.sqrt(np.clip(r2, 0, None))[:, None] / np.maximum(vn, 1e-300)
    if ball:
        inside = np.sum((x0 + v) ** 2, axis=1) <= 1
        on = np.where(inside[:, None], x0 + v, on)
    return on, ok & (vn[:, 0] > 0)



def _tangent_steps(H, h, aff, x, ball, lengths=(0.5, 0.2, 0.1, 0.03, 1e-2, 1e-3, 1e-4)):
    """Trial points from ``x``: Newton steps ``t = 1, 1/4, 1/16`` and gradient steps of lengths
    ``0.5 .. 10^-4`` of ``q`` on the manifold ``{|x| = 1, g_E = 0}`` (in the ball's interior,
    without the sphere), each mapped back onto it by :func:`_snap` (the kinks are kept exactly)."""
    N, m = x.shape
    Pn = aff[1]
    on_sphere = np.linalg.norm(x, axis=1) > 1 - 1e-12 if ball else np.ones(N, dtype=bool)
    v = np.einsum("nab,nb->na", Pn, x)
    vv = np.sum(v ** 2, axis=1)
    Pt = Pn - np.where((on_sphere & (vv > 1e-24))[:, None, None],
                       v[:, :, None] * v[:, None, :] / np.maximum(vv, 1e-300)[:, None, None], 0.0)
    grad = np.einsum("nab,nb->na", H, x) + h
    mu = np.where(on_sphere, np.sum(grad * x, axis=1), 0.0)
    gt = np.einsum("nab,nb->na", Pt, grad)
    Hs = Pt @ (H - mu[:, None, None] * np.eye(m)) @ Pt
    e, V = np.linalg.eigh(0.5 * (Hs + np.swapaxes(Hs, 1, 2)))
    scale = 1e-12 * (1 + np.abs(e).max(axis=1, keepdims=True))
    gv = np.einsum("nia,ni->na", V, gt)
    # Newton on the directions of negative curvature; a direction of nonnegative curvature
    # with a gradient component makes the model unbounded: then only gradient steps are tried
    neg = e < -scale
    d = np.einsum("nia,na->ni", V, np.where(neg, -gv / np.where(neg, e, -1.0), 0.0))
    ok = ~np.any(~neg & (np.abs(gv) > 1e-12 * (1 + np.abs(gv).max(axis=1, keepdims=True))), axis=1)
    d = np.where(ok[:, None], d, 0.0)
    gn = np.linalg.norm(gt, axis=1, keepdims=True)
    u = gt / np.maximum(gn, 1e-300)
    steps = [x + t * d for t in (1.0, 0.25, 1 / 16)] + [x + s * u for s in lengths]
    return [np.where(ok[:, None], y, x) for y, ok in (_snap(aff, y, ball) for y in steps)]



def _simple_patterns(prob):
    """Per configuration: every row free, and each row alone at each finite bound (rows with
    ``lo == hi`` stay at their bound): configuration indices and patterns."""
    K, n = prob.K, prob.n
    fixed = prob.lo == prob.hi                                             # (K, n)
    base = np.where(fixed, -1, 0).astype(np.int8)
    pats = [base]
    for i in range(n):
        for side, bound in ((-1, prob.lo), (1, prob.hi)):
            p = base.copy()
            p[:, i] = np.where(np.isfinite(bound[:, i]) & ~fixed[:, i], side, p[:, i])
            pats.append(p)
    pats = np.stack(pats, axis=1)                                          # (K, 1 + 2n, n)
    return np.repeat(np.arange(K), pats.shape[1]), pats.reshape(-1, n)



def _distinct_starts(k, f, active, count, fill=False):
    """Indices of the ``count`` best points of each configuration with distinct contact patterns;
    with ``fill``, configurations with fewer patterns get their next best points instead."""
    code = np.sum((active.astype(np.int64) + 1) * 3 ** np.arange(active.shape[1]), axis=1)
    order = np.lexsort((-f, code, k))                                      # best first within (k, pattern)
    first = np.r_[True, (np.diff(k[order]) != 0) | (np.diff(code[order]) != 0)]
    # distinct patterns first (by value), then the other points (by value)
    key = np.where(np.isin(np.arange(k.size), order[first]), f, -np.inf)
    rank_first = _rank_within(k, key)
    n_first = np.bincount(k[order[first]], minlength=k.max() + 1)
    if not fill:
        return np.flatnonzero((rank_first < count) & np.isfinite(key))
    rank_rest = _rank_within(k, np.where(np.isfinite(key), -np.inf, f))
    take = np.where(np.isfinite(key), rank_first < count, rank_rest < count - n_first[k])
    return np.flatnonzero(take)



def _releases(prob, which, kl, act_l, H, h, A, g0, flip, E, xl, ball, cap):
    """Trials releasing each kink of ``E``: the maximizer on the remaining kinks under the
    quadratic of either side, and local steps off the kink on either side (a kink
    intersection that is no maximum). Lists of (N, m) points and (N,) flags."""
    N = xl.shape[0]
    cands, oks = [], []
    e_idx = np.argsort(~E, axis=1, kind="stable")[:, :max(cap, 1)]
    for col in range(e_idx.shape[1]):
        e = e_idx[:, col]
        valid = E[np.arange(N), e]
        if not valid.any():
            continue
        Er = E.copy()
        Er[np.arange(N), e] = False
        aff_r = affine(A, g0, Er)
        x_r, ok_r = affine_trs(H, h, aff_r, xl)
        cands.append(x_r)
        oks.append(ok_r & valid)
        other = act_l.copy()
        row = e // 2
        other[np.arange(N), row] = np.where(valid, flip[np.arange(N), e], other[np.arange(N), row])
        H2, h2, *_ = prob.model(which, kl, other)
        # the kinks of E other than e, in the other pattern's constraint numbering: same rows, same sides
        x_o, ok_o = affine_trs(H2, h2, aff_r, xl)
        cands.append(x_o)
        oks.append(ok_o & valid)
        for Hq, hq in ((H, h), (H2, h2)):
            for step in _tangent_steps(Hq, hq, aff_r, xl, ball, lengths=(1e-2, 1e-3, 1e-4)):
                cands.append(step)
                oks.append(valid)
    return cands, oks



def _best_trial(prob, which, kl, cands, oks, xl, ball):
    """Evaluate the trials (lists of (N, m) points and (N,) flags): each start's best point, its
    value (-inf where no trial is valid), ``lambda`` and active bounds."""
    N, m = xl.shape
    X = np.stack(cands, axis=1)                                            # (N, Q, m)
    OK = np.stack(oks, axis=1)
    nrm = np.linalg.norm(X, axis=2, keepdims=True)
    X = X / np.maximum(nrm, 1.0) if ball else X / np.maximum(nrm, 1e-300)
    OK &= np.all(np.isfinite(X), axis=2)
    X = np.where(OK[..., None], X, xl[:, None])
    vals, lams, acts = prob.evaluate_grouped(which, kl, X, counted=OK)
    b = np.argmax(np.where(OK, vals, -np.inf), axis=1)
    r = np.arange(N)
    return X[r, b], np.where(OK[r, b], vals[r, b], -np.inf), lams[r, b], acts[r, b]



def _trials(H, h, A, g0, xl, ball, cap):
    """The trial points of one step of :func:`_ascend` from ``xl`` (N, m) under the pattern quadratics
    ``(H, h)`` and region constraints ``A x + g0 <= 0``: the maximizer on the kinks ``E`` the points lie
    on, the one with the first kink crossed on the way there added, points on the way, Newton and
    gradient steps along the manifold, and a snap onto the nearest other kink with steps along it.
    Returns ``(candidates, their validity, E)``."""
    N, J = g0.shape
    g = np.einsum("nja,na->nj", A, xl) + g0
    near = np.abs(g) <= KINK_TOL
    order = np.argsort(np.where(near, np.abs(g), np.inf), axis=1)
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.arange(J)[None].repeat(N, 0), axis=1)
    E = near & (rank < cap)
    cands, oks = [], []
    aff_E = affine(A, g0, E)
    x_a, ok_a = affine_trs(H, h, aff_E, xl)
    cands.append(x_a)
    oks.append(ok_a)
    # first constraint crossed on the way to x_a
    ga = np.einsum("nja,na->nj", A, x_a) + g0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(~E & (ga > 0) & (g <= 0), -g / (ga - g), np.inf)
    j = np.argmin(t, axis=1)
    tj = t[np.arange(N), j]
    has = np.isfinite(tj) & (np.sum(E, axis=1) < cap + (1 if ball else 0))
    Ej = E.copy()
    Ej[np.arange(N), j] |= has
    aff_Ej = affine(A, g0, Ej)
    x_b, ok_b = affine_trs(H, h, aff_Ej, xl)
    cands.append(x_b)
    oks.append(ok_b & has)
    # the way towards x_a: its crossing point (mapped onto the manifold with the kink crossed,
    # so that it lies on that kink) and fractions of the way (mapped onto the manifold)
    x_t, ok_s = _snap(aff_Ej, xl + np.where(has, tj, 0.0)[:, None] * (x_a - xl), ball)
    cands.append(x_t)
    oks.append(has & ok_s)
    for frac in (0.5 ** i for i in range(1, 6)):
        x_t, ok_s = _snap(aff_E, xl + frac * (x_a - xl), ball)
        cands.append(x_t)
        oks.append(ok_a & ok_s)
    # Newton and gradient steps of q_P on the manifold {|x| = 1, g_E = 0} (local maxima of q_P
    # that are not its maximum on the sphere, and slow progress along kinks)
    for step in _tangent_steps(H, h, aff_E, xl, ball):
        cands.append(step)
        oks.append(np.ones(N, dtype=bool))
    # the nearest other kink: snap onto it (nearest point of the manifold) and step along it
    dist = np.where(E | ~np.isfinite(g), np.inf, np.abs(g))
    jn = np.argmin(dist, axis=1)
    has_n = np.isfinite(dist[np.arange(N), jn]) & (np.sum(E, axis=1) < cap)
    En = E.copy()
    En[np.arange(N), jn] |= has_n
    aff_n = affine(A, g0, En)
    x_s, ok_s = _snap(aff_n, xl, ball)
    ok_s &= has_n
    cands.append(x_s)
    oks.append(ok_s)
    for step in _tangent_steps(H, h, aff_n, np.where(ok_s[:, None], x_s, xl), ball)[:3]:
        cands.append(step)
        oks.append(ok_s)
    return cands, oks, E


def _ascend(prob, which, k, x, f, lam, active, ball, done_at, max_iter=60):
    """Local ascent by the region quadratics with kink handling (see module doc); batched over starts.

    The starts of configuration ``k`` stop as soon as one of them reaches ``done_at[k]`` (the value
    that certifies the maximum: the largest bound over ``1 + rtol``)."""
    m = x.shape[1]
    cap = m if ball else m - 1
    x, f, lam, active = x.copy(), f.copy(), lam.copy(), active.copy()
    live = np.arange(x.shape[0])
    for _ in range(max_iter):
        top = np.full(prob.K, -np.inf)
        np.maximum.at(top, k, f)
        live = live[top[k[live]] < done_at[k[live]]]
        if live.size == 0 or cap < 0:
            break
        kl, xl = k[live], x[live]
        H, h, q0, A, g0, flip = prob.model(which, kl, active[live])
        cands, oks, E = _trials(H, h, A, g0, xl, ball, cap)
        xb, fb, lb, ab = _best_trial(prob, which, kl, cands, oks, xl, ball)
        better = fb > f[live] * (1 + STEP_GAIN) + 1e-300
        # releases of the kinks only where the other trials gain nothing (they rarely do better)
        rest = np.flatnonzero(~better & np.any(E, axis=1))
        if rest.size:
            cands, oks = _releases(prob, which, kl[rest], active[live][rest], H[rest], h[rest], A[rest], g0[rest],
                                   flip[rest], E[rest], xl[rest], ball, cap)
            if cands:
                xr, fr, lr, ar = _best_trial(prob, which, kl[rest], cands, oks, xl[rest], ball)
                up = fr > fb[rest]
                xb[rest[up]], fb[rest[up]], lb[rest[up]], ab[rest[up]] = xr[up], fr[up], lr[up], ar[up]
                better = fb > f[live] * (1 + STEP_GAIN) + 1e-300
        idx = live[better]
        x[idx], f[idx], lam[idx], active[idx] = xb[better], fb[better], lb[better], ab[better]
        # starts of one configuration at the same point go on as one (their futures are equal)
        _, first = np.unique(np.column_stack([k[idx], x[idx]]), axis=0, return_index=True)
        live = idx[np.sort(first)]
    return x, f, lam, active
