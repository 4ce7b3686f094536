"""The exact friction path ``lambda(mu_s)`` of one torque (docs/model.md section 3).

For fixed joint torques the box LCP of scenario 2 has the bounds
``-mu_s b_k <= lambda_k <= mu_s b_k`` (``b_k = m_k g``, eq. 11) that grow linearly in
``mu_s``, so its solution is piecewise affine in ``mu_s``. The homotopy follows it from
``mu_s = 0`` (scenario 1: wheels at zero-width bounds) upwards. On each piece the
pattern is fixed (contact active or separated; each wheel sticking, ``slide+`` at
``+mu_s b_k`` or ``slide-`` at ``-mu_s b_k``) and ``lambda`` is affine; a piece ends
where a sticking wheel reaches its bound, a sliding wheel's acceleration ``w_k`` reaches
0, or the contact force ``lambda_c`` or its acceleration ``w_c`` reaches 0. At a
breakpoint the slope of the next piece is the right derivative of the solution, which
solves the sensitivity box LCP ``dw = D dlambda`` on the rows that are at a bound with
zero acceleration (degenerate); so ties and degenerate starts are handled without
guessing. The path ends when every wheel sticks: beyond that ``lambda`` is the
scenario 3 solution.
"""

from dataclasses import dataclass

import numpy as np

from ..contact.system import ContactSystem
from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp


@dataclass
class FrictionPath:
    """``lambda(mu_s)`` of one torque, exact and piecewise affine.

    Attributes
    ----------
    tau : ndarray, (n_a,)
        The joint torques (N m).
    breakpoints : ndarray, (K,)
        ``mu_s = 0`` (the start) then every ``mu_s`` where the pattern changes; ``lambda``
        is affine between consecutive entries and constant after the last one.
    lam : ndarray, (K, n_c)
        ``lambda`` (N) at the breakpoints: object contact first, then the wheels.
    states : list of list of str
        The pattern of the piece that starts at each breakpoint: ``"active"`` or
        ``"separated"`` for the contact, then ``"stick"``, ``"slide+"`` or ``"slide-"``
        per wheel (the labels of :func:`frictionwrench.solve_contact`).
    row_names : list of str
    """

    tau: np.ndarray
    breakpoints: np.ndarray
    lam: np.ndarray
    states: list
    row_names: list

    def at(self, mu):
        """``lambda`` (N) at friction coefficients ``mu`` (scalar or (M,)), by the exact pieces."""
        mu = np.asarray(mu, dtype=float)
        if np.any(~np.isfinite(mu)) or np.any(mu < 0):
            raise InputError(f"mu must be finite and >= 0, got {mu.tolist()}")
        out = np.stack([np.interp(mu, self.breakpoints, self.lam[:, i]) for i in range(self.lam.shape[1])], -1)
        return out

    def to_dict(self):
        return {"breakpoints": self.breakpoints.tolist(), "lambda_at_breakpoints": self.lam.tolist(),
                "states": self.states, "rows": self.row_names, "tau": self.tau.tolist()}


def _states(on_lo, on_hi):
    contact = "separated" if on_lo[0] else "active"
    wheels = ["slide+" if hi else "slide-" if lo else "stick" for lo, hi in zip(on_lo[1:], on_hi[1:])]
    return [contact] + wheels


def _piece(D, c, beta, lam, mu, tol, tol_lam, tol_w):
    """The piece of the path that starts at ``mu`` with ``lam``: ``(its pattern, the mu_s where it ends,
    lambda there)``, the last two None where it never ends (the pattern holds for every larger mu_s).

    The right derivative ``d = dlambda/dmu_s`` solves the sensitivity box LCP; along the piece
    ``mu = mu_j + t`` the pattern's conditions are ``h0 + t h1 >= 0``, and the first to fail ends it,
    where ``lambda`` is solved again on the piece's pattern (re-anchored at the breakpoint)."""
    n = len(c)
    wheel = np.arange(n) > 0
    w = D @ lam + c
    at_lo = lam - np.where(wheel, -mu * beta, 0.0) <= tol_lam
    at_hi = wheel & (mu * beta - lam <= tol_lam)
    L = np.where(at_lo, -beta, -np.inf)
    H = np.where(at_hi, beta, np.inf)
    slide_hi = at_hi & (w < -tol_w)
    slide_lo = at_lo & (w > tol_w)
    L, H = np.where(slide_hi, beta, L), np.where(slide_hi, beta, H)
    L, H = np.where(slide_lo, -beta, L), np.where(slide_lo, -beta, H)
    res = solve_box_lcp(D, np.zeros(n), L, H)
    if not res.found:
        raise SolverError(f"friction path at mu_s = {mu:.6g}: sensitivity LCP failed ({res.status})",
                          status=res.status, residual=res.residual)
    d = res.lam
    dw = D @ d
    d_scale = np.max(beta) + np.max(np.abs(d))
    on_hi = at_hi & (d >= beta - tol * d_scale)
    on_lo = at_lo & ~on_hi & (d <= -beta + tol * d_scale)
    free = ~(on_hi | on_lo)
    h0 = np.concatenate([np.where(on_hi, -w, np.where(on_lo, w, np.inf)),      # bounded rows: sign of w
                         np.where(free, lam + np.where(wheel, mu * beta, 0.0), np.inf),  # free: above lo
                         np.where(free & wheel, mu * beta - lam, np.inf)])     # free wheels: below hi
    h1 = np.concatenate([np.where(on_hi, -dw, np.where(on_lo, dw, 0.0)), np.where(free, d + beta, 0.0),
                         np.where(free & wheel, beta - d, 0.0)])
    slope_tol = np.concatenate([np.full(n, tol * np.max(np.abs(D)) * d_scale), np.full(2 * n, tol * d_scale)])
    falling = h1 < -slope_tol
    pattern = _states(on_lo, on_hi)
    if not falling.any():
        if np.max(np.abs(d)) > tol * d_scale:
            raise SolverError(f"friction path at mu_s = {mu:.6g}: a wheel slides for every larger mu_s "
                              "(inconsistent data)", status="unbounded path", residual=None)
        return pattern, None, None
    mu = mu + np.min(np.maximum(h0[falling], 0.0) / -h1[falling])
    lam_new = np.where(on_hi, mu * beta, np.where(on_lo, np.where(wheel, -mu * beta, 0.0), 0.0))
    F = np.flatnonzero(free)
    if F.size:
        rhs = -(c[F] + D[np.ix_(F, ~free)] @ lam_new[~free])
        lam_new[F] = np.linalg.lstsq(D[np.ix_(F, F)], rhs, rcond=None)[0]
    return pattern, mu, lam_new


def friction_path(system: ContactSystem, tau, *, tol=1e-10, max_pieces=None):
    """The exact path ``lambda(mu_s)``, ``mu_s >= 0``, of the scenario 2 box LCP for torques ``tau``.

    Parameters
    ----------
    system : ContactSystem
        A scenario 2 system of one configuration (its own ``mu`` is not used; the bounds
        are ``mu_s m_k g``).
    tau : array_like, (n_a,)
        Joint torques (N m).
    tol : float
        Relative tolerance that decides whether a row is at a bound or its acceleration is zero.
    max_pieces : int, optional
        Guard against cycling (default ``50 (n_c + 1)``); reaching it raises :class:`SolverError`.

    Returns
    -------
    FrictionPath
    """
    system.require_single("friction_path")
    if system.scenario != 2:
        raise InputError(f"friction_path needs a scenario 2 system (bounded wheels), got scenario {system.scenario}")
    if system.task.ground is not None:
        raise InputError("friction_path follows the wheels' box rows; a ground of coulomb or limit-surface friction "
                         "has no such path (its limit sets are not polyhedral): use friction_curves")
    if system.n_contact_rows != 1:
        raise InputError(f"friction_path follows the unilateral normal contact (contact_type='normal'), "
                         f"got contact_type={system.task.contact_type!r}")
    tau = system.check_tau(tau)
    if tau.ndim != 1:
        raise InputError(f"friction_path takes one torque of shape ({system.B.shape[1]},), got {tau.shape}")
    D, c = system.D, system.c(tau)
    n = len(c)
    beta = np.concatenate([[0.0], system.task.friction_bounds(1.0)])   # bound growth per unit mu_s
    max_pieces = 50 * (n + 1) if max_pieces is None else int(max_pieces)
    lam = np.zeros(n)
    lam[0] = max(0.0, -c[0] / D[0, 0])          # mu_s = 0: only the contact row can carry force
    lam_scale = np.max(np.abs(np.linalg.solve(D, c)), initial=0.0) + 1e-300
    tol_lam, tol_w = tol * lam_scale, tol * (np.max(np.abs(c), initial=0.0) + np.max(np.abs(D)) * lam_scale)
    mu = 0.0
    mus, lams, states = [0.0], [lam.copy()], []
    for _ in range(max_pieces):
        piece = _piece(D, c, beta, lam, mu, tol, tol_lam, tol_w)
        states.append(piece[0])
        if piece[1] is None:
            break
        mu, lam = piece[1], piece[2]
        mus.append(mu)
        lams.append(lam.copy())
    else:
        raise SolverError(f"friction path did not end within {max_pieces} pieces (last mu_s = {mu:.6g})",
                          status="iteration limit reached", residual=None)
    # drop pattern changes that are not real (same pattern on both sides)
    keep = [0] + [j for j in range(1, len(states)) if states[j] != states[j - 1]]
    return FrictionPath(tau, np.array(mus)[keep], np.array(lams)[keep], [states[j] for j in keep],
                        system.row_names)
