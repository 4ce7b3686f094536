"""The globally convergent path of the cone-program kernel: a proximal point method whose steps are
solved by a projected Newton method on their concave duals (compiled; see :mod:`._kernel`).

Each step minimizes ``q(x) + delta / 2 sum_i jw_i (x_i - z_i)^2`` over the box rows and unit balls
(``q`` the program's objective in the scaled variables, ``jw`` its Jacobi weights, ``z`` the previous
step's answer): strongly convex whatever the rank of ``D``, so its dual

    theta(u) = min_x  q_delta(x) + sum_k nu_k (||x_k||^2 - 1) / 2 + sum_i a_i (lo_i - x_i) + b_i (x_i - hi_i)

is smooth and concave over the multipliers ``u = (nu, a, b) >= 0``, its Hessian ``-A^T H^-1 A``
(``H = D + delta diag(jw) + N(nu)``, ``A`` the constraints' gradients). Newton steps on the free
multipliers (for the balls on ``psi_k = 1 - 1 / ||x_k||``, as in :mod:`._pattern`), projected on
``u >= 0``, are accepted when ``theta`` increases, else Newton steps on ``theta`` itself with an
Armijo search: ``theta`` increases at every step, so the method converges (Bertsekas, projected
Newton methods). The proximal steps converge to a solution of the program itself (``delta``'s
contribution to ``w`` falls below round-off); from ``z = 0`` to the solution of least Jacobi norm
where ``lam`` is not unique. The kernel then solves the pattern found exactly (:mod:`._pattern`).
"""

import numpy as np

from .._jit import njit
from ._linalg import NEG_TOL, backward, chol, forward

NULL_CUT = 1e-9  #: eigenvalue of the Jacobi-scaled D, relative to the largest, below which a direction is regularized
NULL_WEIGHT = 1e-6  #: the proximal weight on those directions, relative to the largest eigenvalue
PROX_TOL = 1e-15  #: the proximal term's share of w, relative to each row's terms, at which the steps stop
DUAL_TOL = 1e-13  #: constraint violation (balls: ||x|| - 1; box rows: relative) at a dual optimum
MAX_PROX = 60
MAX_INNER = 100
ROBUST_OK, ROBUST_MAX_ITER, ROBUST_NOT_PSD = 0, 1, 2


@njit()
def _evaluate(H0, nU, nb, bst, brow, pos, bvec, lo, hi, u, H, L, xu):
    """``theta(u)`` and ``x(u)`` (into ``xu``), the factor of ``H(u)`` in ``L``; -inf if ``H`` is
    not positive definite."""
    for a in range(nU):
        for b in range(nU):
            H[a, b] = H0[a, b]
    for k in range(nb):
        for q in range(bst[k], bst[k + 1]):
            a = pos[brow[q]]
            H[a, a] += u[k]
    if not chol(H, nU, L):
        return -np.inf
    theta = 0.0
    for a in range(nU):
        xu[a] = bvec[a] + u[nb + a] - u[nb + nU + a]
        if u[nb + a] > 0.0:
            theta += u[nb + a] * lo[a]
        if u[nb + nU + a] > 0.0:
            theta -= u[nb + nU + a] * hi[a]
    rx = xu.copy()
    forward(L, nU, xu, 0)
    backward(L, nU, xu)
    for a in range(nU):
        theta -= 0.5 * rx[a] * xu[a]
    for k in range(nb):
        theta -= 0.5 * u[k]
    return theta


@njit()
def _constraint(j, nU, nb, bst, brow, pos, lo, hi, xu):
    """The value ``h_j`` of constraint ``j`` (a ball's ``(||x||^2 - 1) / 2``, ``lo - x``, ``x - hi``),
    and ``||x_k||`` for a ball (else 0)."""
    if j < nb:
        s = 0.0
        for q in range(bst[j], bst[j + 1]):
            s += xu[pos[brow[q]]] ** 2
        return 0.5 * (s - 1.0), np.sqrt(s)
    if j < nb + nU:
        return lo[j - nb] - xu[j - nb], 0.0
    return xu[j - nb - nU] - hi[j - nb - nU], 0.0


@njit()
def _column(j, nU, nb, bst, brow, pos, xu, col):
    """``col <- grad h_j`` (in the rows of U); returns its first nonzero row."""
    for a in range(nU):
        col[a] = 0.0
    if j < nb:
        first = nU
        for q in range(bst[j], bst[j + 1]):
            a = pos[brow[q]]
            col[a] = xu[a]
            first = min(first, a)
        return first
    if j < nb + nU:
        col[j - nb] = -1.0
        return j - nb
    col[j - nb - nU] = 1.0
    return j - nb - nU


@njit()
def robust_solve(Dp, cp, lo_s, hi_s, fixed, jw, nb, bst, brow, x, u, pos, U, H0, H, L, Z, G, Lg,
                 bvec, lo, hi, xu, z, col, rhs, dirn, trial, terms):
    """Solve the program (module docstring) from ``z = 0``; ``x`` (n,) gets the answer (its fixed
    rows given), ``u`` (nb + 2 nU,) the multipliers (a start on entry). Returns ``(code, iterations)``."""
    n = Dp.shape[0]
    nU = 0
    for i in range(n):
        if not fixed[i]:
            pos[i] = nU
            U[nU] = i
            nU += 1
    nd = nb + 2 * nU
    for a in range(nU):
        i = U[a]
        lo[a], hi[a] = lo_s[i], hi_s[i]
        z[a] = 0.0
        for b in range(nU):
            H0[a, b] = Dp[i, U[b]] / np.sqrt(jw[i] * jw[U[b]])
    evals, evecs = np.linalg.eigh(H0[:nU, :nU].copy())
    top = max(evals[nU - 1], 0.0) if nU > 0 else 0.0
    if nU > 0 and evals[0] < -NEG_TOL * top:
        return ROBUST_NOT_PSD, 0
    for a in range(nU):  # H0 = D_UU + M, M = top J^-1 V_N V_N^T J^-1 over the (nearly) null directions
        for b in range(nU):
            s = 0.0
            for q in range(nU):
                if evals[q] <= NULL_CUT * top:
                    s += evecs[a, q] * evecs[b, q]
            H0[a, b] = Dp[U[a], U[b]] + NULL_WEIGHT * top * s * np.sqrt(jw[U[a]] * jw[U[b]])
    for j in range(nb, nd):  # multipliers of infinite bounds stay 0
        if (j < nb + nU and lo[j - nb] == -np.inf) or (j >= nb + nU and hi[j - nb - nU] == np.inf):
            u[j] = 0.0
    total = 0
    for outer in range(MAX_PROX):
        for a in range(nU):
            i = U[a]
            s = -cp[i]
            for b in range(nU):
                s += (H0[a, b] - Dp[i, U[b]]) * z[b]
            for j in range(n):
                if fixed[j]:
                    s -= Dp[i, j] * x[j]
            bvec[a] = s
        code, its = _dual_newton(H0, nU, nb, nd, bst, brow, pos, bvec, lo, hi, u, H, L, Z, G, Lg, xu, col, rhs,
                                 dirn, trial, Dp, cp, U, x, fixed, terms, jw)
        total += its
        if code != ROBUST_OK:
            return code, total
        worst = 0.0
        for a in range(nU):
            s = 0.0
            for b in range(nU):
                s += (H0[a, b] - Dp[U[a], U[b]]) * (xu[b] - z[b])
            worst = max(worst, abs(s) / max(terms[a], 1e-300))
        for a in range(nU):
            z[a] = xu[a]
        if worst <= PROX_TOL:
            break
    for a in range(nU):
        x[U[a]] = xu[a]
    return (ROBUST_OK if outer < MAX_PROX - 1 else ROBUST_MAX_ITER), total


@njit()
def _terms(Dp, cp, U, nU, x, fixed, xu, terms):
    """``|c_i| + sum_j |D_ij x_j|`` for the rows of U at ``x(u)``."""
    n = Dp.shape[0]
    for a in range(nU):
        i = U[a]
        s = abs(cp[i])
        for j in range(n):
            s += abs(Dp[i, j] * x[j]) if fixed[j] else 0.0
        for b in range(nU):
            s += abs(Dp[i, U[b]] * xu[b])
        terms[a] = s


@njit()
def _violation(nU, nb, nd, bst, brow, pos, lo, hi, u, xu, terms, jw, U):
    """The largest violation of the dual optimality conditions at ``u`` (``x(u)`` in ``xu``, its
    terms in ``terms``): ``|h_j|`` where ``u_j > 0``, ``max(h_j, 0)`` where ``u_j = 0``; box rows'
    relative to their terms (in x units) and value."""
    worst = 0.0
    for j in range(nd):
        if j >= nb and ((j < nb + nU and lo[j - nb] == -np.inf) or (j >= nb + nU and hi[j - nb - nU] == np.inf)):
            continue
        h = _constraint(j, nU, nb, bst, brow, pos, lo, hi, xu)[0]
        a = (j - nb) % nU if j >= nb else 0
        size = 1.0 if j < nb else terms[a] / jw[U[a]] + abs(xu[a])
        v = abs(h) if u[j] > 0.0 else max(h, 0.0)
        worst = max(worst, v / size if size > 0.0 else (np.inf if v > 0.0 else 0.0))
    return worst


@njit()
def _dual_newton(H0, nU, nb, nd, bst, brow, pos, bvec, lo, hi, u, H, L, Z, G, Lg, xu, col, rhs, dirn, trial,
                 Dp, cp, U, x, fixed, terms, jw):
    """The projected Newton method on ``theta`` (module docstring) from ``u``; ``xu`` its ``x``."""
    theta = _evaluate(H0, nU, nb, bst, brow, pos, bvec, lo, hi, u, H, L, xu)
    if theta == -np.inf:
        return ROBUST_NOT_PSD, 0
    free = np.empty(nd, dtype=np.int64)
    _terms(Dp, cp, U, nU, x, fixed, xu, terms)
    viol = _violation(nU, nb, nd, bst, brow, pos, lo, hi, u, xu, terms, jw, U)
    for it in range(MAX_INNER):
        if viol <= DUAL_TOL:
            return ROBUST_OK, it
        m = 0
        for j in range(nd):
            if j >= nb and ((j < nb + nU and lo[j - nb] == -np.inf) or (j >= nb + nU and hi[j - nb - nU] == np.inf)):
                continue
            h, nrm = _constraint(j, nU, nb, bst, brow, pos, lo, hi, xu)
            a = (j - nb) % nU if j >= nb else 0
            tol = DUAL_TOL if j < nb else DUAL_TOL * (terms[a] / jw[U[a]] + abs(xu[a]))
            if u[j] > 0.0 or h > tol:
                free[m] = j
                rhs[m] = nrm * nrm * (nrm - 1.0) if j < nb else h
                m += 1
        if m == 0:
            return ROBUST_OK, it
        for q in range(m):  # Z = L^-1 A_R, G = Z^T Z
            first = _column(free[q], nU, nb, bst, brow, pos, xu, col)
            forward(L, nU, col, first)
            for a in range(nU):
                Z[a, q] = col[a]
        top = 0.0
        for q in range(m):
            for r in range(q + 1):
                s = 0.0
                for a in range(nU):
                    s += Z[a, q] * Z[a, r]
                G[q, r] = s
                G[r, q] = s
            top = max(top, G[q, q])
        if not chol(G, m, Lg):
            for q in range(m):
                G[q, q] += 1e-14 * top
            if not chol(G, m, Lg):
                return ROBUST_NOT_PSD, it
        theta, viol, accepted = _step(H0, nU, nb, nd, bst, brow, pos, bvec, lo, hi, u, H, L, Lg, xu, free, m, rhs,
                                      dirn, trial, theta, viol, Dp, cp, U, x, fixed, terms, jw)
        if not accepted:
            return ROBUST_OK, it   # no progress left: at the optimum to round-off
    return ROBUST_MAX_ITER, MAX_INNER


@njit()
def _step(H0, nU, nb, nd, bst, brow, pos, bvec, lo, hi, u, H, L, Lg, xu, free, m, rhs, dirn, trial, theta, viol,
          Dp, cp, U, x, fixed, terms, jw):
    """One projected Newton step from ``u``: the psi-Newton step where ``theta`` increases (or, at
    round-off level, the violation falls), else an Armijo search along the Newton step on ``theta``.
    Returns ``(theta, violation, accepted)``; ``u``, ``xu``, ``L``, ``terms`` at the new point."""
    scale = abs(theta)
    for a in range(nU):
        scale += abs(bvec[a] * xu[a])
    noise = 1e-13 * scale
    for q in range(m):
        dirn[q] = rhs[q]
    _solve(Lg, m, dirn)
    for j in range(nd):
        trial[j] = u[j]
    for q in range(m):
        trial[free[q]] = max(0.0, u[free[q]] + dirn[q])
    t1 = _evaluate(H0, nU, nb, bst, brow, pos, bvec, lo, hi, trial, H, L, xu)
    if t1 > theta - noise:
        _terms(Dp, cp, U, nU, x, fixed, xu, terms)
        v1 = _violation(nU, nb, nd, bst, brow, pos, lo, hi, trial, xu, terms, jw, U)
        if t1 > theta + noise or v1 < 0.5 * viol:
            for j in range(nd):
                u[j] = trial[j]
            return t1, v1, True
    gh = np.empty(m)  # the gradient of theta on the free multipliers, at u
    _evaluate(H0, nU, nb, bst, brow, pos, bvec, lo, hi, u, H, L, xu)
    for q in range(m):
        gh[q] = _constraint(free[q], nU, nb, bst, brow, pos, lo, hi, xu)[0]
        dirn[q] = gh[q]
    _solve(Lg, m, dirn)
    step = 1.0
    for ls in range(40):
        gain = 0.0
        for q in range(m):
            j = free[q]
            trial[j] = max(0.0, u[j] + step * dirn[q])
            gain += gh[q] * (trial[j] - u[j])
        t1 = _evaluate(H0, nU, nb, bst, brow, pos, bvec, lo, hi, trial, H, L, xu)
        if t1 >= theta + 1e-4 * gain and t1 > theta + noise:
            for j in range(nd):
                u[j] = trial[j]
            _terms(Dp, cp, U, nU, x, fixed, xu, terms)
            return t1, _violation(nU, nb, nd, bst, brow, pos, lo, hi, u, xu, terms, jw, U), True
        step *= 0.5
    _evaluate(H0, nU, nb, bst, brow, pos, bvec, lo, hi, u, H, L, xu)
    _terms(Dp, cp, U, nU, x, fixed, xu, terms)
    return theta, viol, False


@njit()
def _solve(Lg, m, v):
    forward(Lg, m, v, 0)
    backward(Lg, m, v)
