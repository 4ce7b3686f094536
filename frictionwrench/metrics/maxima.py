"""Maxima of the invariant lengths over the torque region (eqs. 32-34).

``Psi_max = max ||lambda||^2`` and ``Omega_max = max ||a_obj||^2`` over
``tau_bar = {tau : tau^T W tau <= 1}``, ``W = B^T M_s^-1 B`` (W/s).

* Scenarios 1 and 3 (and scenario 2 with ``mu = 0``), no external wrench:
  ``lambda(tau)`` is linear on each half of ``tau_bar`` (contact active or separated),
  so each maximum is the largest generalized eigenvalue of a quadratic form against
  ``W``, per contact pattern. Exact (``method = "eigen"``).
* Scenario 2: ``lambda(tau)`` is piecewise affine and not homogeneous, so the box LCP
  is solved at torque samples over the whole ellipsoid (rings of radii ``1/n_radii ..
  1`` in the metric of ``W``, interior included); the best samples climb by the exact
  quadratic of their region (with a backtracking line search), and the best of those
  are polished by a compass search that halves its step down to ``min_step``
  (``method = "sampled"``). Without an external wrench, ``lambda(tau)`` is the
  D-metric projection of the linear ``-D^-1 C tau`` onto the box of bounds, a convex
  set containing 0, so ``||lambda||^2`` does not decrease along any ray from 0 (the
  norm of the projection of ``t y`` onto such a set grows with ``t``; tested): Psi is
  then searched on the boundary of the ellipsoid only. ``Omega`` has no such property
  (interior maxima occur with 4 joints) and is searched in the whole ellipsoid.
  Accuracy: ``benchmarks/maxima_accuracy.py`` (2 joints, defaults) and
  ``benchmarks/sweep_accuracy.py`` (the sweep settings).
* All functions take a list of systems or a :class:`~frictionwrench.contact.SystemBatch`
  and work on all configurations at once.
"""

from dataclasses import dataclass

import numpy as np

from ..contact.batch import SystemBatch
from ..contact.system import ContactSystem
from ..solvers import solve_box_lcp
from ..errors import InputError, SolverError


@dataclass
class Maxima:
    """``psi_max``, ``omega_max`` (W/s) and the torques (N m) that attain them."""

    psi_max: float
    omega_max: float
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    method: str
    evaluations: int = 0

    def to_dict(self):
        return {"psi_max": float(self.psi_max), "omega_max": float(self.omega_max),
                "tau_psi_max": np.asarray(self.tau_psi_max).tolist(),
                "tau_omega_max": np.asarray(self.tau_omega_max).tolist(),
                "method": self.method, "evaluations": int(self.evaluations)}


@dataclass
class MaximaBatch:
    """Maxima of ``K`` configurations: ``psi_max``, ``omega_max`` (K,) in W/s and the
    maximizing torques ``tau_psi_max``, ``tau_omega_max`` (K, n_a) in N m."""

    psi_max: np.ndarray
    omega_max: np.ndarray
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    method: str
    evaluations: int = 0

    def __len__(self):
        return self.psi_max.shape[0]

    def __getitem__(self, k):
        return Maxima(float(self.psi_max[k]), float(self.omega_max[k]), self.tau_psi_max[k],
                      self.tau_omega_max[k], self.method, self.evaluations)


def torque_region(system: ContactSystem):
    """The metric ``W = B^T M_s^-1 B`` of the torque ellipsoid ``tau^T W tau <= 1`` (eq. 34)."""
    return system.W


def _top_eig(Q, W):
    """Largest generalized eigenpairs of ``Q v = e W v`` (batched), ``v^T W v = 1``."""
    L = np.linalg.cholesky(W)
    Li = np.linalg.inv(L)
    Qt = Li @ (0.5 * (Q + np.swapaxes(Q, -1, -2))) @ np.swapaxes(Li, -1, -2)
    vals, vecs = np.linalg.eigh(0.5 * (Qt + np.swapaxes(Qt, -1, -2)))
    v = np.einsum("...ba,...b->...a", Li, vecs[..., -1])            # L^-T y
    return np.maximum(vals[..., -1], 0.0), v


def _as_batch(systems):
    """(SystemBatch, single?) from a ContactSystem, a SystemBatch or a list of systems."""
    if isinstance(systems, SystemBatch):
        return systems, False
    if isinstance(systems, ContactSystem):
        return SystemBatch.from_systems([systems]), True
    return SystemBatch.from_systems(systems), False


def exact_maxima(system):
    """Exact maxima by generalized eigenvalues per contact pattern (scenarios 1, 3; 2 with mu = 0).

    ``system`` is a :class:`ContactSystem` (returns :class:`Maxima`) or a
    :class:`~frictionwrench.contact.SystemBatch` (returns :class:`MaximaBatch`, the
    eigenproblems of all configurations solved together).
    """
    batch, single = _as_batch(system)
    if np.any(np.asarray(batch.task.external_wrench) != 0):
        raise InputError("exact maxima need external_wrench = 0 (lambda is then homogeneous in tau); "
                         "use sampled_maxima")
    lo, hi = batch.lo, batch.hi
    free = np.all(np.isneginf(lo) & np.isposinf(hi), axis=0)       # bilateral rows (ideal wheels)
    unilateral = np.all((lo == 0) & np.isposinf(hi), axis=0)         # the object contact
    zero = np.all((lo == 0) & (hi == 0), axis=0)                      # wheels with mu = 0
    if not np.all(free | unilateral | zero) or unilateral.sum() > 1:
        raise InputError("exact maxima apply to scenarios 1 and 3 (or scenario 2 with mu = 0): rows free, "
                         "zero or at most one unilateral contact")
    n, (K, n_a) = batch.n_rows, batch.W.shape[:2]
    rows = np.arange(n)
    # patterns: the unilateral row active (lambda_u >= 0) or separated (w_u >= 0), free rows always held
    patterns = [rows[free | unilateral]] + ([rows[free]] if unilateral.any() and free.any() else [])
    u = int(np.flatnonzero(unilateral)[0]) if unilateral.any() else None
    best = {key: (np.zeros(K), np.zeros((K, n_a))) for key in ("psi", "omega")}
    Ioi = np.linalg.inv(batch.I_obj)
    for S in patterns:
        D_SS = batch.D[:, S[:, None], S]
        C_S = batch.C[:, S]
        Kmat = np.linalg.pinv(D_SS) @ C_S                        # lambda_S = -K tau
        GK = batch.G[:, :, S] @ Kmat
        forms = {"psi": np.swapaxes(C_S, 1, 2) @ Kmat, "omega": np.swapaxes(GK, 1, 2) @ Ioi @ GK}
        for key, Q in forms.items():
            val, v = _top_eig(Q, batch.W)
            if u is None:   # no unilateral row: the value is even in tau
                sign = np.ones(K)
            elif u in S:    # contact active: needs lambda_u = -(K tau)_u >= 0
                sign = -np.einsum("ka,ka->k", Kmat[:, list(S).index(u)], v)
            else:           # separated: needs w_u = C_u tau + D_uS lambda_S >= 0
                sign = (np.einsum("ka,ka->k", batch.C[:, u], v)
                        - np.einsum("ki,ki->k", batch.D[:, u, S], np.einsum("kia,ka->ki", Kmat, v)))
            v = np.where((sign >= 0)[:, None], v, -v)
            better = val > best[key][0]
            best[key] = (np.where(better, val, best[key][0]), np.where(better[:, None], v, best[key][1]))
    out = MaximaBatch(best["psi"][0], best["omega"][0], best["psi"][1], best["omega"][1], "eigen")
    return out[0] if single else out


class _Stack:
    """The systems of a batch, evaluated together on torque samples."""

    def __init__(self, batch, solver):
        self.solver = solver
        self.D, self.C, self.c_ext, self.lo, self.hi, self.G = (batch.D, batch.C, batch.c_ext, batch.lo,
                                                                batch.hi, batch.G)
        # tau = T x maps the unit ball onto the ellipsoid: T = L^-T with W = L L^T
        self.T = np.swapaxes(np.linalg.inv(np.linalg.cholesky(batch.W)), 1, 2)
        self.CT_t = np.swapaxes(self.C @ self.T, 1, 2)          # (K, n_a, n): x @ CT_t = (C T x)^T
        self.G_t = np.swapaxes(self.G, 1, 2)
        self.I_obj = batch.I_obj
        self.Ioi = np.linalg.inv(batch.I_obj)
        self.f_obj = np.asarray(batch.task.external_wrench, dtype=float)
        self.evaluations = 0

    def evaluate(self, x, patterns=False):
        """``(psi, omega)`` at ball points ``x`` (K, S, n_a), each (K, S); with ``patterns`` also
        the multipliers (K, S, n) and the active bounds (K, S, n) in {-1, 0, 1}."""
        K, S, n_a = x.shape
        c = x @ self.CT_t + self.c_ext[:, None]                  # C T x + c_ext
        n = c.shape[-1]
        res = solve_box_lcp(self.D, c.reshape(K * S, n), self.lo, self.hi, solver=self.solver)
        if not res.found:
            bad = np.flatnonzero(~res.success)[0]
            raise SolverError(f"box LCP failed during the maxima search: {res.status[bad]}",
                              status=res.status[bad], residual=res.residual[bad])
        lam = res.lam.reshape(K, S, n)
        self.evaluations += K * S
        psi = np.sum((lam @ self.D) * lam, axis=-1)
        a = (lam @ self.G_t + self.f_obj) @ self.Ioi.T
        omega = np.sum((a @ self.I_obj) * a, axis=-1)
        if patterns:
            return psi, omega, lam, res.active.reshape(K, S, n)
        return psi, omega

    def local_quadratic(self, which, lam, active):
        """Exact quadratic ``x^T H x + 2 h^T x + k`` of a metric on the region of a pattern.

        On the region where the active bounds are ``active``, ``lambda = P tau + p`` with
        ``P_F = -D_FF^+ C_F``, ``p_F = -D_FF^+ (c_ext_F + D_FB lambda_B)``, ``lambda_B`` fixed.
        Returns ``H`` (K, S, n_a, n_a) and ``h`` (K, S, n_a) in ball coordinates.
        """
        free = active == 0                                      # (K, S, n)
        both = free[..., :, None] & free[..., None, :]
        n = free.shape[-1]
        M = np.where(both, self.D[:, None], np.eye(n))          # D_FF, identity elsewhere
        try:
            Minv = np.linalg.inv(M)
        except np.linalg.LinAlgError:   # dependent rows: the minimum-norm multipliers
            Minv = np.linalg.pinv(M)
        lam_B = np.where(free, 0.0, lam)
        rhs_P = np.where(free[..., None], -self.C[:, None], 0.0)
        rhs_p = np.where(free, -(self.c_ext[:, None] + np.einsum("kij,ksj->ksi", self.D, lam_B)), lam_B)
        P = Minv @ rhs_P @ self.T[:, None]   # d lambda / d x
        p = np.einsum("ksij,ksj->ksi", Minv, rhs_p)
        if which == 0:
            Y, y, Wm = P, p, self.D[:, None]
        else:
            Y = np.einsum("kri,ksia->ksra", self.G, P)
            y = np.einsum("kri,ksi->ksr", self.G, p) + self.f_obj
            Wm = self.Ioi
        H = np.swapaxes(Y, -1, -2) @ Wm @ Y
        h = np.einsum("ksia,ksi->ksa", Y, np.einsum("...ij,...j->...i", Wm, y))
        return 0.5 * (H + np.swapaxes(H, -1, -2)), h


def _ball_samples(n_a, n_directions, n_radii):
    """Points of the unit ball: ``n_directions`` unit vectors times radii ``1/n_radii .. 1``."""
    if n_a == 1:
        dirs = np.array([[1.0], [-1.0]])
    elif n_a == 2:
        ang = 2 * np.pi * np.arange(n_directions) / n_directions
        dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    else:
        dirs = np.random.default_rng(0).normal(size=(n_directions, n_a))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radii = np.arange(1, n_radii + 1) / n_radii
    return (radii[:, None, None] * dirs[None]).reshape(-1, n_a)


def _project_ball(x):
    r = np.linalg.norm(x, axis=-1, keepdims=True)
    return np.where(r > 1, x / np.maximum(r, 1e-300), x)


def _sphere_max(H, h, x_ref):
    """Maximize the convex quadratic ``x^T H x + 2 h^T x`` on the unit sphere (batched).

    ``x = V beta / (mu - e)`` with ``mu > e_max`` solving ``||x|| = 1`` (bracketed
    bisection); the hard case (``h`` orthogonal to the top eigenvector) adds that
    eigenvector, with the sign of ``x_ref``.
    """
    e, V = np.linalg.eigh(H)
    beta = np.einsum("...ia,...i->...a", V, h)
    e_max = e[..., -1:]
    bnorm = np.linalg.norm(beta, axis=-1, keepdims=True)
    lo, hi = e_max.copy(), e_max + bnorm + 1e-300
    for _ in range(60):
        mu = 0.5 * (lo + hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            big = np.sum((beta / (mu - e)) ** 2, axis=-1, keepdims=True) > 1
        lo, hi = np.where(big, mu, lo), np.where(big, hi, mu)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(np.abs(hi - e) > 0, beta / (hi - e), 0.0)
    short = 1 - np.sum(z ** 2, axis=-1, keepdims=True)
    top = V[..., :, -1]
    sign = np.where(np.sum(top * x_ref, axis=-1, keepdims=True) >= 0, 1.0, -1.0)
    x = np.einsum("...ia,...a->...i", V, z) + np.sqrt(np.clip(short, 0, None)) * sign * top
    return x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)


def _model_ascent(stack, which, x, f, iterations=8, sphere=False):
    """Move each start towards the maximizer of its region's exact quadratic while that improves.

    The maximizer ``x*`` of the region's quadratic on the sphere is tried with the points
    ``x + t (x* - x)``, ``t = 1, 1/2, .., 1/16`` (on the sphere with ``sphere``), so that a
    start also moves when ``x*`` lies beyond its region, up to the region's boundary.
    """
    ts = 0.5 ** np.arange(5)
    for _ in range(iterations):
        out = stack.evaluate(x, patterns=True)
        H, h = stack.local_quadratic(which, out[2], out[3])
        x_star = _sphere_max(H, h, x)
        cand = x[:, :, None] + ts[:, None] * (x_star - x)[:, :, None]         # (K, P, T, n_a)
        if sphere:
            cand = cand / np.maximum(np.linalg.norm(cand, axis=-1, keepdims=True), 1e-300)
        K, P, T, n_a = cand.shape
        vals = stack.evaluate(cand.reshape(K, P * T, n_a))[which].reshape(K, P, T)
        j = np.argmax(vals, axis=2)
        f_new = np.take_along_axis(vals, j[..., None], axis=2)[..., 0]
        better = f_new > f
        if not better.any():
            break
        x = np.where(better[..., None], np.take_along_axis(cand, j[..., None, None], axis=2)[:, :, 0], x)
        f = np.where(better, f_new, f)
    return x, f


def _refine(stack, which, x0, f0, step, min_step=1e-10, max_iter=400, sphere=False):
    """Compass search from ``x0`` (K, P, n_a) maximizing metric ``which``, in the unit ball or,
    with ``sphere``, on the unit sphere (2 joints: along the circle)."""
    K, P, n_a = x0.shape
    E = np.vstack([np.eye(n_a), -np.eye(n_a)])
    if n_a == 2 and not sphere:
        E = np.vstack([E, np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) / np.sqrt(2)])
    x, f = x0.copy(), f0.copy()
    h = np.full((K, P), step)
    for _ in range(max_iter):
        live = h > min_step
        if not live.any():
            break
        if sphere and n_a == 2:     # the two tangent directions
            t = np.stack([-x[..., 1], x[..., 0]], axis=-1)
            moves = np.stack([t, -t], axis=2)
        else:
            moves = np.broadcast_to(E, (K, P) + E.shape)
        cand = x[:, :, None, :] + h[:, :, None, None] * moves
        if sphere:
            cand = cand / np.maximum(np.linalg.norm(cand, axis=-1, keepdims=True), 1e-300)
        else:
            cand = _project_ball(cand)
        vals = stack.evaluate(cand.reshape(K, -1, n_a))[which].reshape(K, P, cand.shape[2])
        j = np.argmax(vals, axis=2)
        fbest = np.take_along_axis(vals, j[..., None], axis=2)[..., 0]
        better = live & (fbest > f)
        x = np.where(better[..., None], np.take_along_axis(cand, j[..., None, None], axis=2)[:, :, 0], x)
        f = np.where(better, fbest, f)
        h = np.where(better | ~live, h, h / 2)
    return x, f


def sampled_maxima(systems, *, n_directions=None, n_radii=8, refine=3, polish=None, min_step=1e-10,
                   polish_iterations=400, ascent_iterations=8, solver="exact"):
    """Maxima by sampling and refinement, for several systems of one task and scenario.

    Parameters
    ----------
    systems : list of ContactSystem, or SystemBatch
        A list gives a list of :class:`Maxima`, a batch a :class:`MaximaBatch`.
    n_directions : int, optional
        Directions in the ball (default 180 for 2 joints, ``200 * n_a`` otherwise).
    n_radii : int
        Rings of radii ``1/n_radii, ..., 1`` (the interior is sampled too).
    refine : int
        Best samples refined per metric and system (by the region-quadratic ascent).
    polish : int, optional
        How many of the refined starts, the best ones, the compass search polishes
        (default all ``refine``).
    min_step : float
        Final step of the compass search, in the unit ball of ``x = L^T tau`` (``W = L L^T``).
    polish_iterations : int
        Largest number of compass-search iterations.
    ascent_iterations : int
        Largest number of region-quadratic ascent steps.
    """
    if not isinstance(systems, SystemBatch):
        systems = list(systems)
        if not systems:
            return []
    batch, _ = _as_batch(systems)
    K, n_a = batch.W.shape[:2]
    if n_directions is None:
        n_directions = 180 if n_a == 2 else 200 * n_a
    stack = _Stack(batch, solver)
    samples = _ball_samples(n_a, n_directions, n_radii)
    on_sphere = np.isclose(np.linalg.norm(samples, axis=1), 1.0)
    x = np.broadcast_to(samples, (K,) + samples.shape)
    psi, omega = stack.evaluate(np.ascontiguousarray(x))
    step = 1.0 / n_radii if n_a == 1 else 2 * np.pi / n_directions if n_a == 2 else n_directions ** (-1 / (n_a - 1))
    # without an external wrench, lambda(x) = D-projection of the linear lambda_u(x) = -D^-1 C T x
    # onto the box, which contains 0, so ||lambda||_D grows along every ray: Psi_max is on the sphere
    radial = not np.any(stack.f_obj)
    best = {}
    for which, vals in ((0, psi), (1, omega)):
        sphere = which == 0 and radial
        if sphere:
            vals = np.where(on_sphere, vals, -np.inf)
        idx = np.argsort(-vals, axis=1)[:, :refine]
        x0 = np.take_along_axis(x, idx[..., None], axis=1)
        xm, fm = _model_ascent(stack, which, x0, np.take_along_axis(vals, idx, axis=1), ascent_iterations,
                               sphere=sphere)
        if polish is not None and polish < refine:
            keep = np.argsort(-fm, axis=1)[:, :polish]
            xm, fm = np.take_along_axis(xm, keep[..., None], axis=1), np.take_along_axis(fm, keep, axis=1)
        xr, fr = _refine(stack, which, xm, fm, step, min_step=min_step, max_iter=polish_iterations, sphere=sphere)
        j = np.argmax(fr, axis=1)
        best[which] = (fr[np.arange(K), j], np.einsum("kab,kb->ka", stack.T, xr[np.arange(K), j]))
    out = MaximaBatch(best[0][0], best[1][0], best[0][1], best[1][1], "sampled", stack.evaluations // K)
    return out if isinstance(systems, SystemBatch) else [out[k] for k in range(K)]


def maxima(system: ContactSystem, **options):
    """``Psi_max``, ``Omega_max`` of one system: exact where possible, else sampled (see module doc)."""
    exact_ok = (system.scenario in (1, 3) or system.mu == 0) and not np.any(np.asarray(system.task.external_wrench))
    if exact_ok:
        if options:
            raise InputError(f"options {sorted(options)} apply to sampled maxima only (scenario 2)")
        return exact_maxima(system)
    return sampled_maxima([system], **options)[0]
