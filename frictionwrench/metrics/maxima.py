"""Maxima of the invariant lengths over the torque region (eqs. 32-34, docs/model.md section 4).

``Psi_max = max ||lambda||^2`` and ``Omega_max = max ||a_obj||^2`` over
``tau_bar = {tau : tau^T W tau <= 1}``, ``W = B^T M_s^-1 B`` (W/s), for one
:class:`~frictionwrench.contact.ContactSystem` or a batch, by one entry point
:func:`maxima` with a ``method`` (like ``scipy.optimize.minimize``):

* ``"eigen"``: where ``lambda(tau)`` is positively homogeneous in ``tau`` (no external
  wrench, every bound 0 or infinite: scenarios 1 and 3, scenario 2 with ``mu = 0``,
  point contacts) and there is at most one unilateral row, ``lambda(tau)`` is linear on
  each half of ``tau_bar`` (contact active or separated), so each maximum is the largest
  generalized eigenvalue of a quadratic form against ``W``, per contact pattern. Exact.
* ``"piecewise"``: any system with box rows (scenario 2, an external wrench). Where no
  finite bound is reached anywhere on the ellipsoid (``mu_s >= mu_crit``) the box LCP's
  solution is the unbounded one and the maxima are exactly those of the opened system
  (``"eigen"``); elsewhere ``Omega_max`` is exact where the object's wrench has rank one
  (one frictionless object contact: the largest of finitely many candidates per contact
  pattern, :mod:`frictionwrench.metrics.linear_max`), and the other maxima come from branch
  and bound on the piecewise quadratics (:mod:`frictionwrench.metrics.piecewise`: exact
  local maxima by region and kink steps, cells of the sphere or ball with certified
  Lipschitz and Lagrangian bounds). Reports
  ``psi_max_upper``, ``omega_max_upper``, certified upper bounds of the true maxima.
  Accuracy and cost: ``benchmarks/maxima_scaling.py``.
* ``"sampled"``: any system, including friction cones, without a certificate. The box
  LCP is solved at torque samples over the whole ellipsoid (rings of radii ``1/n_radii ..
  1`` in the metric of ``W``, interior included); the best samples climb by the exact
  quadratic of their region (with a backtracking line search), and the best of those are
  polished by a compass search that halves its step down to ``min_step``. Without an
  external wrench and cones, ``lambda(tau)`` is the D-metric projection of the linear
  ``-D^-1 C tau`` onto the box of bounds, a convex set containing 0, so ``||lambda||^2``
  does not decrease along any ray from 0 (tested): Psi is then searched on the boundary of
  the ellipsoid only. ``Omega`` has no such property (interior maxima occur with 4 joints)
  and is searched in the whole ellipsoid.

With several contacts or friction at a contact (cone rows, docs/model.md section 9),
``"eigen"`` applies under the same homogeneity condition (no external wrench, bounds 0 or
infinite) and enumerates every contact pattern (frictionless contacts active or separated,
cones separated, stick, slide+, slide-), each linear in ``tau`` on a polyhedral cone of
torques, maximized exactly on that cone (:func:`_eigen_patterns`); ``"sampled"`` evaluates
through the mixed box-and-cone solve.

``method=None`` chooses ``"eigen"`` where it applies, else ``"piecewise"``, or ``"sampled"``
with cone rows, in :func:`choose_method`. Each method is a private function of the batched arrays
(:class:`_Arrays`), so a method is added by one entry of ``_METHODS``.
"""

import copy
import inspect
import itertools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..contact.system import ContactSystem
from ..errors import InputError, SolverError
from ..solvers import solve_box_lcp
from ..solvers.mixed import identify, solve_mixed, solve_patterns


@dataclass
class Maxima:
    """``psi_max``, ``omega_max`` (W/s) of one system, the torques (N m) that attain them and
    certified upper bounds ``psi_max_upper``, ``omega_max_upper`` of the true maxima (W/s; equal to
    the values where the method is exact, NaN where the method gives no bound)."""

    psi_max: float
    omega_max: float
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    method: str
    evaluations: int = 0
    psi_max_upper: float = np.nan
    omega_max_upper: float = np.nan

    def to_dict(self):
        number = lambda v: None if np.isnan(v) else float(v)  # noqa: E731 (strict JSON: no NaN)
        return {"psi_max": number(self.psi_max), "omega_max": number(self.omega_max),
                "psi_max_upper": number(self.psi_max_upper), "omega_max_upper": number(self.omega_max_upper),
                "tau_psi_max": [number(v) for v in np.asarray(self.tau_psi_max, dtype=float)],
                "tau_omega_max": [number(v) for v in np.asarray(self.tau_omega_max, dtype=float)],
                "method": self.method, "evaluations": int(self.evaluations)}


@dataclass
class MaximaBatch:
    """Maxima of a batch of ``K`` systems: ``psi_max``, ``omega_max`` (K,) in W/s and the
    maximizing torques ``tau_psi_max``, ``tau_omega_max`` (K, n_a) in N m; ``evaluations``
    are box-LCP solves per configuration."""

    psi_max: np.ndarray
    omega_max: np.ndarray
    tau_psi_max: np.ndarray
    tau_omega_max: np.ndarray
    method: str
    evaluations: int = 0
    psi_max_upper: np.ndarray = None     #: (K,) certified upper bounds (W/s), as in :class:`Maxima`
    omega_max_upper: np.ndarray = None

    def __post_init__(self):
        for name in ("psi_max_upper", "omega_max_upper"):
            if getattr(self, name) is None:
                setattr(self, name, np.full(self.psi_max.shape, np.nan))

    def __len__(self):
        return self.psi_max.shape[0]

    def __getitem__(self, k):
        return Maxima(float(self.psi_max[k]), float(self.omega_max[k]), self.tau_psi_max[k],
                      self.tau_omega_max[k], self.method, self.evaluations, float(self.psi_max_upper[k]),
                      float(self.omega_max_upper[k]))


#: no cone rows (frictionless contacts): ``(normal, tangential, mu)`` of :attr:`ContactSystem.cones`
_NO_CONES = (np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0))


class _Arrays(NamedTuple):
    """What a method sees: the batched arrays of a system (leading axis K) and the object's data.

    ``D`` (K, n, n), ``C`` (K, n, n_a), ``c_ext``, ``lo``, ``hi`` (K, n), ``G`` (K, 3, n),
    ``I_obj`` (3, 3), ``W`` (K, n_a, n_a), ``f_obj`` (3,) the external wrench (N, N, N m).
    """

    D: np.ndarray
    C: np.ndarray
    c_ext: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    G: np.ndarray
    I_obj: np.ndarray
    W: np.ndarray
    f_obj: np.ndarray
    cones: tuple = _NO_CONES   #: (normal rows, tangential rows, mu) of the contacts with friction

    @classmethod
    def of(cls, system):
        batch = system.as_batch()
        return cls(batch.D, batch.C, batch.c_ext, batch.lo, batch.hi, batch.G, system.I_obj, batch.W,
                   np.asarray(system.task.external_wrench, dtype=float), system.cones)


    def take(self, keep):
        """The systems ``keep`` (a boolean or index array over K) of the batch."""
        return self._replace(**{name: getattr(self, name)[keep] for name in ("D", "C", "c_ext", "lo", "hi", "G",
                                                                             "W")})


class _Result(NamedTuple):
    """What a method returns: ``psi``, ``omega`` (K,), ``tau_psi``, ``tau_omega`` (K, n_a), solves per
    system, and certified upper bounds ``psi_upper``, ``omega_upper`` (K,) (None: the values are exact;
    NaN: no bound)."""

    psi: np.ndarray
    omega: np.ndarray
    tau_psi: np.ndarray
    tau_omega: np.ndarray
    evaluations: int
    psi_upper: np.ndarray = None
    omega_upper: np.ndarray = None


def torque_region(system: ContactSystem):
    """The metric ``W = B^T M_s^-1 B`` of the torque ellipsoid ``tau^T W tau <= 1`` (eq. 34)."""
    return system.W


# -- method "eigen" -------------------------------------------------------------------------
def _row_kinds(lo, hi):
    """Per row of a batch: free (-inf, inf), unilateral (0, inf), zero (0, 0), each (n,) bool over all K."""
    free = np.all(np.isneginf(lo) & np.isposinf(hi), axis=0)
    unilateral = np.all((lo == 0) & np.isposinf(hi), axis=0)
    zero = np.all((lo == 0) & (hi == 0), axis=0)
    return free, unilateral, zero


#: largest number of contact patterns (each frictionless contact active or separated, each cone
#: separated, stick, slide+ or slide-) enumerated exactly; beyond, the maxima are sampled
MAX_PATTERNS = 4 ** 6


def pattern_layout(arrays):
    """``(n_u, cones)``: the frictionless unilateral rows that are not a cone's normal row, and the
    number of cone pairs, of the batched arrays of a system (the factors of its pattern count)."""
    _, unilateral, _ = _row_kinds(arrays.lo, arrays.hi)
    normal = set(arrays.cones[0])
    return sum(1 for i in np.flatnonzero(unilateral) if i not in normal), len(normal)


def contact_patterns(arrays):
    """Every contact pattern ``(codes of the unilateral rows (0, 1) ..., codes of the cones (0..3) ...)``
    of ``arrays``, or :class:`InputError` naming their number where it exceeds :data:`MAX_PATTERNS`."""
    n_u, m = pattern_layout(arrays)
    count = 2 ** n_u * 4 ** m
    if count > MAX_PATTERNS:
        raise InputError(f"{m} contacts with friction and {n_u} without have {count:.3g} contact patterns "
                         f"(4 per contact with friction, 2 per one without), too many to enumerate exactly "
                         f"(at most {MAX_PATTERNS})")
    return itertools.product(*[(0, 1)] * n_u, *[range(4)] * m)


def _eigen_reason(arrays):
    """None where the method "eigen" applies to every system of ``arrays``, else why not."""
    if np.any(arrays.f_obj != 0):
        return "an external wrench on the object makes lambda affine, not homogeneous, in tau"
    free, unilateral, zero = _row_kinds(arrays.lo, arrays.hi)
    if not np.all(free | unilateral | zero):
        return "finite nonzero bounds (scenario 2 with mu > 0) make lambda not homogeneous in tau"
    n_u, m = pattern_layout(arrays)
    if (m or n_u > 1) and 2 ** n_u * 4 ** m > MAX_PATTERNS:
        return (f"{m} contacts with friction and {n_u} without have {2 ** n_u * 4 ** m:.3g} contact patterns, "
                f"more than the {MAX_PATTERNS} enumerated exactly")
    return None


def _top_eig(Q, W):
    """Largest generalized eigenpairs of ``Q v = e W v`` (batched), ``v^T W v = 1``."""
    L = np.linalg.cholesky(W)
    Li = np.linalg.inv(L)
    Qt = Li @ (0.5 * (Q + np.swapaxes(Q, -1, -2))) @ np.swapaxes(Li, -1, -2)
    vals, vecs = np.linalg.eigh(0.5 * (Qt + np.swapaxes(Qt, -1, -2)))
    v = np.einsum("...ba,...b->...a", Li, vecs[..., -1])            # L^-T y
    return np.maximum(vals[..., -1], 0.0), v


def _eigen(arrays):
    """Exact maxima by generalized eigenvalues per contact pattern (see the module doc)."""
    free, unilateral, _ = _row_kinds(arrays.lo, arrays.hi)
    if arrays.cones[0].size or unilateral.sum() > 1:   # cone rows, several contacts: docs/model.md section 9
        return _eigen_patterns(arrays)
    D, C, G, W = arrays.D, arrays.C, arrays.G, arrays.W
    (K, n, n_a) = C.shape
    rows = np.arange(n)
    # patterns: the unilateral row active (lambda_u >= 0) or separated (w_u >= 0), free rows always held
    patterns = [rows[free | unilateral]] + ([rows[free]] if unilateral.any() else [])
    u = int(np.flatnonzero(unilateral)[0]) if unilateral.any() else None
    best = {key: (np.zeros(K), np.zeros((K, n_a))) for key in ("psi", "omega")}
    Ioi = np.linalg.inv(arrays.I_obj)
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
    return _Result(best["psi"][0], best["omega"][0], best["psi"][1], best["omega"][1], 0)


# -- method "sampled" -----------------------------------------------------------------------
class _Stack:
    """The systems of a batch, evaluated together on torque samples."""

    def __init__(self, arrays, solver):
        self.solver = solver
        self.D, self.C, self.c_ext, self.lo, self.hi, self.G = (arrays.D, arrays.C, arrays.c_ext, arrays.lo,
                                                                arrays.hi, arrays.G)
        # tau = T x maps the unit ball onto the ellipsoid: T = L^-T with W = L L^T
        self.T = np.swapaxes(np.linalg.inv(np.linalg.cholesky(arrays.W)), 1, 2)
        self.CT_t = np.swapaxes(self.C @ self.T, 1, 2)          # (K, n_a, n): x @ CT_t = (C T x)^T
        self.G_t = np.swapaxes(self.G, 1, 2)
        self.I_obj = arrays.I_obj
        self.Ioi = np.linalg.inv(arrays.I_obj)
        self.f_obj = arrays.f_obj
        self.evaluations = 0

    #: the per-system arrays (leading axis K), those :meth:`take` slices
    _PER_SYSTEM = ("D", "C", "c_ext", "lo", "hi", "G", "T", "CT_t", "G_t")

    def take(self, rows):
        """The stack of the systems ``rows`` (an index array over K), counting its own evaluations."""
        sub = copy.copy(self)
        for name in self._PER_SYSTEM:
            setattr(sub, name, getattr(self, name)[rows])
        sub.evaluations = 0
        return sub

    def evaluate(self, x, patterns=False):
        """``(psi, omega)`` at ball points ``x`` (K, S, n_a), each (K, S); with ``patterns`` also
        the multipliers (K, S, n) and the active bounds (K, S, n) in {-1, 0, 1}."""
        K, S = x.shape[:2]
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

    def _quadratic(self, which, P, p):
        """``H`` (K, S, n_a, n_a), ``h`` (K, S, n_a) of metric ``which`` for ``lambda = P x + p``:
        ``Psi = lambda^T D lambda`` (0) or ``Omega = a^T I_obj a``, ``a = I_obj^-1 (G lambda + f_obj)`` (1)."""
        if which == 0:
            Y, y, Wm = P, p, self.D[:, None]
        else:
            Y = np.einsum("kri,ksia->ksra", self.G, P)
            y = np.einsum("kri,ksi->ksr", self.G, p) + self.f_obj
            Wm = self.Ioi
        H = np.swapaxes(Y, -1, -2) @ Wm @ Y
        h = np.einsum("ksia,ksi->ksa", Y, np.einsum("...ij,...j->...i", Wm, y))
        return 0.5 * (H + np.swapaxes(H, -1, -2)), h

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
        return self._quadratic(which, P, p)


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


def _tangents(u):
    """The two tangents ``+-t`` (K, P, 2, 2) of the circle at the unit vectors ``u`` (K, P, 2)."""
    t = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    return np.stack([t, -t], axis=2)


def _ball_candidates(x, E, h, live):
    """Candidates (K, P, C, n_a) of a compass search of step ``h`` (K, P) in the unit ball from
    ``x`` (K, P, n_a), projected onto the ball, and which of them are exempt from the short-move
    rule of :func:`_refine` (K, P, C).

    From a point farther than ``h`` from the sphere: ``x + h e`` for the directions ``E`` (M, n_a)
    and the inward radius. From one within ``h`` of it, instead of ``E``, their parts along the
    sphere (normalized; a radial one has none: 0), the inward radius, and the point moved onto the
    sphere along its radius (exempt, and taken at most once: it is then on the sphere): outward
    moves of ``E`` would be projected away, and near an axis of ``E`` none would reach a better
    point of the sphere nearby. The last candidate of the others is ``x`` itself (never taken).
    For 2 joints the parts along the circle are the two tangents ``+-t``, whatever ``E``: those two
    (``C = 4`` where every ``live`` start (K, P) is near the circle, else ``C = M + 2``, the rest
    ``x``: the same candidates to take either way)."""
    r = np.linalg.norm(x, axis=-1, keepdims=True)
    u = x / np.maximum(r, 1e-300)
    near = 1 - r[..., 0] < h
    if x.shape[-1] == 2:                            # the parts along the circle: +-t
        along = _tangents(u)
        if (near | ~live).all():                    # (a start that no longer moves takes nothing)
            moves = along
        else:                                       # (moves of 0: x itself, never taken)
            along = np.concatenate([along, np.zeros((*x.shape[:2], len(E) - 2, 2))], axis=2)
            moves = np.where(near[..., None, None], along, E)
    else:
        along = E - np.einsum("mi,kpi->kpm", E, u)[..., None] * u[:, :, None, :]
        size = np.linalg.norm(along, axis=-1, keepdims=True)
        along = np.where(size > 1e-6, along / np.maximum(size, 1e-300), 0.0)
        moves = np.where(near[..., None, None], along, E)
    dirs = np.concatenate([moves, -u[:, :, None, :]], axis=2)
    snap = near & (1 - r[..., 0] > 1e-12)          # within a step of the sphere, not on it (round-off)
    onto = np.where(snap[..., None], u, x)
    cand = np.concatenate([x[:, :, None, :] + h[:, :, None, None] * dirs, onto[:, :, None, :]], axis=2)
    exempt = np.zeros(cand.shape[:3], dtype=bool)
    exempt[:, :, -1] = snap
    return _project_ball(cand), exempt


def _refine(stack, which, x0, f0, step, min_step=1e-10, max_iter=400, sphere=False):
    """Compass search from ``x0`` (K, P, n_a) maximizing metric ``which``, in the unit ball or,
    with ``sphere``, on the unit sphere (2 joints: along the circle).

    In the ball, a move that leaves it is projected back onto it, and from a point within a step of
    the sphere the moves are those along the sphere, the inward one and the one onto the sphere
    (:func:`_ball_candidates`). A move that changes the point by less than half the step is not
    tried (but the one onto the sphere): a nearly radial move, projected back, would let a start on
    the sphere creep towards the point where it is radial, by ever smaller gains that never halve
    the step (400 rounds where 60 suffice)."""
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
        if not sphere:
            cand, exempt = _ball_candidates(x, E, h, live)
        else:
            if n_a == 2:            # the two tangent directions
                moves = _tangents(x)
            else:
                moves = np.broadcast_to(E, (K, P) + E.shape)
            cand = x[:, :, None, :] + h[:, :, None, None] * moves
            cand, exempt = cand / np.maximum(np.linalg.norm(cand, axis=-1, keepdims=True), 1e-300), False
        # only the systems with a live start are solved (the others' starts no longer move)
        rows = np.flatnonzero(live.any(axis=1))
        sub = stack if rows.size == K else stack.take(rows)
        vals = np.full(cand.shape[:3], -np.inf)
        vals[rows] = sub.evaluate(cand[rows].reshape(rows.size, -1, n_a))[which].reshape(rows.size, P, -1)
        if sub is not stack:
            stack.evaluations += sub.evaluations
        moved = np.linalg.norm(cand - x[:, :, None, :], axis=-1)
        vals = np.where((moved >= 0.5 * h[:, :, None]) | exempt, vals, -np.inf)
        j = np.argmax(vals, axis=2)
        fbest = np.take_along_axis(vals, j[..., None], axis=2)[..., 0]
        better = live & (fbest > f)
        x = np.where(better[..., None], np.take_along_axis(cand, j[..., None, None], axis=2)[:, :, 0], x)
        f = np.where(better, fbest, f)
        h = np.where(better | ~live, h, h / 2)
    return x, f


def _sampled(arrays, *, n_directions=None, n_radii=8, refine=3, polish=None, min_step=1e-10,
             polish_iterations=400, ascent_iterations=8, solver="exact"):
    """Maxima by sampling and refinement (see the module doc), all systems of ``arrays`` together.

    Parameters
    ----------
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
    solver : str
        Box-LCP backend (:func:`frictionwrench.available_solvers`).

    Systems whose finite bounds are reached nowhere on the ellipsoid (:func:`_never_binding`:
    ``mu_s >= mu_crit``) get the exact maxima of the opened system instead (method "eigen").
    """
    easy = _never_binding(arrays)
    if not easy.any():
        return _search(arrays, n_directions, n_radii, refine, polish, min_step, polish_iterations, ascent_iterations,
                       solver)
    K = len(easy)
    out = [np.empty(K), np.empty(K), np.empty((K, arrays.W.shape[1])), np.empty((K, arrays.W.shape[1]))]
    exact = _eigen(_opened(arrays.take(easy)))
    for o, v in zip(out, exact[:4]):
        o[easy] = v
    evaluations = 0
    if not easy.all():
        found = _search(arrays.take(~easy), n_directions, n_radii, refine, polish, min_step, polish_iterations,
                        ascent_iterations, solver)
        for o, v in zip(out, found[:4]):
            o[~easy] = v
        evaluations = found.evaluations * int((~easy).sum()) // K
    bound = np.where(easy, out[0], np.nan), np.where(easy, out[1], np.nan)   # exact where easy, none elsewhere
    return _Result(*out, evaluations, *bound)


def _search(arrays, n_directions, n_radii, refine, polish, min_step, polish_iterations, ascent_iterations, solver):
    """The sampling and refinement of :func:`_sampled` on every system of ``arrays``."""
    K, n_a = arrays.W.shape[:2]
    if n_directions is None:
        n_directions = 180 if n_a == 2 else 200 * n_a
    stack = (_ConeStack if arrays.cones[0].size else _Stack)(arrays, solver)
    samples = _ball_samples(n_a, n_directions, n_radii)
    on_sphere = np.isclose(np.linalg.norm(samples, axis=1), 1.0)
    x = np.broadcast_to(samples, (K,) + samples.shape)
    psi, omega = stack.evaluate(np.ascontiguousarray(x))
    step = 1.0 / n_radii if n_a == 1 else 2 * np.pi / n_directions if n_a == 2 else n_directions ** (-1 / (n_a - 1))
    # without an external wrench, lambda(x) = D-projection of the linear lambda_u(x) = -D^-1 C T x
    # onto the box, which contains 0, so ||lambda||_D grows along every ray: Psi_max is on the sphere
    radial = not np.any(stack.f_obj) and not arrays.cones[0].size   # (the projection argument needs box rows)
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
    no_bound = np.full(K, np.nan)      # sampling certifies nothing
    return _Result(best[0][0], best[1][0], best[0][1], best[1][1], stack.evaluations // K, no_bound, no_bound)


#: names of the options of the method "sampled" (the keyword arguments of its function)
SAMPLED_OPTIONS = tuple(inspect.signature(_sampled).parameters)[1:]


def _check_options(method, options):
    allowed = _OPTIONS.get(method, ())
    unknown = set(options) - set(allowed)
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)} of maxima's method {method!r}; "
                         f"allowed: {sorted(allowed)}")
    if method == "piecewise":
        rtol, budget = options.get("rtol", 1e-6), options.get("max_evaluations", 600)
        if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating)) or not 0 < rtol < 1:
            raise InputError(f"option rtol of maxima's method 'piecewise' must be a number in (0, 1), got {rtol!r}")
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
            raise InputError(f"option max_evaluations of maxima's method 'piecewise' must be an integer >= 1, "
                             f"got {budget!r}")
        if "metrics" in options:
            from .piecewise import check_metrics

            options["metrics"] = check_metrics(options["metrics"], "option metrics of maxima's method 'piecewise'")
        return
    for name in ("n_directions", "n_radii", "refine", "polish", "polish_iterations", "ascent_iterations"):
        value = options.get(name)
        if value is None and name in ("n_directions", "polish"):
            continue
        if name in options and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
            raise InputError(f"option {name} of maxima's method 'sampled' must be an integer >= 1, got {value!r}")
    if "min_step" in options:
        value = options["min_step"]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not 0 < value < 1:
            raise InputError(f"option min_step of maxima's method 'sampled' must be a number in (0, 1), "
                             f"got {value!r}")


# -- method "piecewise" ---------------------------------------------------------------------
def _finite(b):
    """The finite nonzero bounds (the wheels' boxes of eq. 11), elementwise."""
    return np.isfinite(b) & (b != 0)


def _opened(arrays):
    """``arrays`` with every finite nonzero bound removed (the wheels' boxes of eq. 11: scenario 3)."""
    return arrays._replace(lo=np.where(_finite(arrays.lo), -np.inf, arrays.lo),
                           hi=np.where(_finite(arrays.hi), np.inf, arrays.hi))


def _never_binding(arrays, margin=1e-9):
    """(K,) True where no finite nonzero bound is reached anywhere on the torque ellipsoid.

    Where the bounds are removed, ``lambda = -K_S tau`` on each contact pattern ``S`` (contact
    active or separated) and ``max |lambda_k|`` over ``tau^T W tau <= 1`` is ``sqrt(g^T W^-1 g)``
    for the row ``g`` of ``K_S`` (as :func:`~frictionwrench.critical_friction`, which this is for
    the bounds of the system). Where that stays below every bound (by the relative ``margin``,
    for round-off), the box LCP's solution is the unbounded one for every torque of the
    ellipsoid, so the maxima are those of the opened system, exact by the method "eigen".
    """
    opened = _opened(arrays)
    K, n = arrays.lo.shape
    free, unilateral, _ = _row_kinds(opened.lo, opened.hi)
    room = np.minimum(np.where(_finite(arrays.hi), arrays.hi, np.inf), np.where(_finite(arrays.lo), -arrays.lo, np.inf))
    if _eigen_reason(opened) is not None:
        return np.zeros(K, dtype=bool)
    if opened.cones[0].size or unilateral.sum() > 1:          # contact patterns: their exact reach
        bounded = np.flatnonzero(np.any(np.isfinite(room), axis=0))
        return np.all(row_reach(opened, bounded).value <= (1 - margin) * room[:, bounded], axis=1)
    rows = np.arange(n)
    reach = np.zeros((K, n))
    Winv = np.linalg.inv(arrays.W)
    for S in [rows[free | unilateral]] + ([rows[free]] if unilateral.any() else []):
        if S.size == 0:
            continue
        g = np.linalg.pinv(arrays.D[:, S[:, None], S]) @ arrays.C[:, S]          # lambda_S = -g tau
        reach[:, S] = np.maximum(reach[:, S], np.sqrt(np.maximum(np.einsum("kia,kab,kib->ki", g, Winv, g), 0)))
    return np.all(reach <= (1 - margin) * room, axis=1)


def _piecewise(arrays, *, rtol=1e-6, max_evaluations=600, solver="exact", metrics=("psi", "omega")):
    """Branch and bound on the piecewise quadratics (:func:`~frictionwrench.metrics.piecewise.piecewise_maxima`),
    after the exact shortcut: configurations whose bounds never bind on the ellipsoid
    (:func:`_never_binding`: ``mu_s >= mu_crit``) get the exact maxima of the opened system.
    The maxima not in ``metrics`` are NaN (values, torques, bounds) for every configuration."""
    from .piecewise import METRICS, piecewise_maxima

    if arrays.cones[0].size:
        raise InputError("maxima method 'piecewise' needs box rows only; tasks with friction cones at their "
                         "contacts use method 'sampled' (or None)")
    K, n_a = arrays.W.shape[:2]
    psi, omega, up_psi, up_omega = np.empty(K), np.empty(K), np.empty(K), np.empty(K)
    tau_psi, tau_omega = np.empty((K, n_a)), np.empty((K, n_a))
    evaluations = 0
    easy = _never_binding(arrays)
    if easy.any():
        r = _eigen(_opened(arrays.take(easy)))
        psi[easy], omega[easy], tau_psi[easy], tau_omega[easy] = r.psi, r.omega, r.tau_psi, r.tau_omega
        up_psi[easy], up_omega[easy] = r.psi, r.omega
    hard = ~easy
    if hard.any():
        a = arrays.take(hard)
        r = piecewise_maxima(a.D, a.C, a.c_ext, a.lo, a.hi, a.G, a.I_obj, a.W, a.f_obj, rtol=rtol,
                             max_evaluations=max_evaluations, solver=solver, metrics=metrics)
        psi[hard], omega[hard], tau_psi[hard], tau_omega[hard] = r.psi_max, r.omega_max, r.tau_psi_max, r.tau_omega_max
        up_psi[hard], up_omega[hard] = r.psi_max_upper, r.omega_max_upper
        evaluations = int(np.sum(r.evaluations)) // K
    for name, values in zip(METRICS, ((psi, tau_psi, up_psi), (omega, tau_omega, up_omega))):
        if name not in metrics:
            for v in values:
                v[:] = np.nan
    return _Result(psi, omega, tau_psi, tau_omega, evaluations, up_psi, up_omega)


#: options of the methods that have some (the keyword arguments of their functions)
_OPTIONS = {"sampled": tuple(inspect.signature(_sampled).parameters)[1:],
            "piecewise": tuple(inspect.signature(_piecewise).parameters)[1:]}


# -- the entry point ------------------------------------------------------------------------
#: method name -> function of the batched arrays (and the method's options) returning a _Result
_METHODS = {"eigen": _eigen, "piecewise": _piecewise, "sampled": _sampled}


def _choose(arrays, why_not):
    return "eigen" if why_not is None else "sampled" if arrays.cones[0].size else "piecewise"


def choose_method(system):
    """The method :func:`maxima` uses with ``method=None``: ``"eigen"`` where ``lambda`` is
    positively homogeneous in ``tau`` and the patterns allow it (for every system of a batch),
    else ``"piecewise"`` (box rows), or ``"sampled"`` where contacts have friction cones."""
    arrays = _Arrays.of(system)
    return _choose(arrays, _eigen_reason(arrays))


def maxima(system, method=None, **options):
    """``Psi_max`` and ``Omega_max`` over the torque ellipsoid (eqs. 32-34) of one system or a batch.

    Parameters
    ----------
    system : ContactSystem
        One configuration (gives :class:`Maxima`) or a batch (gives :class:`MaximaBatch`,
        all configurations computed together).
    method : {None, "eigen", "piecewise", "sampled"}
        ``None`` chooses in one place (:func:`choose_method`): ``"eigen"`` where it applies
        (exact), else ``"piecewise"`` (branch and bound with certified upper bounds), or
        ``"sampled"`` for tasks with friction cones (no bound); see the module doc.
        ``"eigen"`` where it does not apply raises :class:`InputError` saying why.
    **options
        Options of the method that runs: ``"piecewise"``: ``rtol`` (relative gap at which the
        search stops, default 1e-6), ``max_evaluations`` (box LCPs per configuration and metric
        after the start, default 600), ``solver``, ``metrics`` (``("psi", "omega")``, or one of
        them: the other is then NaN); ``"sampled"``: :data:`SAMPLED_OPTIONS`.
        ``"eigen"`` has none; with ``method=None`` options are ignored where ``"eigen"`` is
        chosen (``method`` of the result says which ran).

    Returns
    -------
    Maxima or MaximaBatch
        With ``psi_max_upper``, ``omega_max_upper``: certified upper bounds of the true maxima
        (equal to the values where exact, NaN for ``"sampled"``).
    """
    if not isinstance(system, ContactSystem):
        raise InputError(f"system must be a ContactSystem (one configuration or a batch; ContactSystem.stack "
                         f"joins several), got {type(system).__name__}")
    if method is not None and method not in _METHODS:
        raise InputError(f"method must be None or one of {sorted(_METHODS)}, got {method!r}")
    arrays = _Arrays.of(system)
    why_not = _eigen_reason(arrays)
    if method == "eigen" and why_not is not None:
        raise InputError(f"maxima method 'eigen' does not apply: {why_not}; use method='piecewise' or None")
    if method == "eigen" and options:
        raise InputError(f"maxima method 'eigen' has no options, got {sorted(options)}")
    chosen = method or _choose(arrays, why_not)
    if chosen != "eigen":
        _check_options(chosen, options)
    elif set(options) - set(_OPTIONS["piecewise"]) - set(_OPTIONS["sampled"]):
        raise InputError(f"unknown option(s) {sorted(options)} of maxima; allowed: "
                         f"{sorted(set(_OPTIONS['piecewise']) | set(_OPTIONS['sampled']))}")
    out = _METHODS[chosen](arrays, **({} if chosen == "eigen" else options))
    exact = out.psi_upper is None
    batch = MaximaBatch(out.psi, out.omega, out.tau_psi, out.tau_omega, chosen, out.evaluations,
                        out.psi if exact else out.psi_upper, out.omega if exact else out.omega_upper)
    return batch if system.is_batch else batch[0]


# -- friction at contacts, several contacts (docs/model.md section 9) ------------------------
def _pattern_maps(arrays, codes_u, codes_c):
    """``lambda = P tau`` (K, n, n_a) and ``w = Wp tau`` on the region of one pattern without
    affine terms (no external wrench, bounds 0 or infinite), and its constraints ``g tau >= 0``
    (K, m, n_a): unilateral rows active (``lambda >= 0``) or separated (``w >= 0``); cones
    separated (``w_n >= 0``), stick (``mu lambda_n -+ lambda_t >= 0``), slide+ (``lambda_n >= 0``,
    ``-w_t >= 0``), slide- (``lambda_n >= 0``, ``w_t >= 0``). None where the pattern is singular."""
    D, C = arrays.D, arrays.C
    K, n, n_a = C.shape
    _, unilateral, zero = _row_kinds(arrays.lo, arrays.hi)
    normal, tangent, mu = arrays.cones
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


def _cone_max(H, h):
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


def row_reach(arrays, rows):
    """:class:`RowReach` of ``rows`` where ``lambda(tau)`` is positively homogeneous (bounds 0 or
    infinite, no external wrench: scenario 3, or the wheels' boxes removed): on each contact pattern
    of :func:`contact_patterns` ``lambda = P tau`` on a polyhedral cone of torques, and the largest
    ``|(P tau)_i|`` there is the largest eigenvalue of ``P_i^T P_i`` on that cone (:func:`_cone_max`),
    so ``value`` is exact. ``pattern`` indexes the patterns in the order ``contact_patterns`` gives them."""
    rows = np.asarray(rows, dtype=int)
    K, n, n_a = arrays.C.shape
    Li = np.linalg.inv(np.linalg.cholesky(arrays.W))        # x = L^T tau on the unit sphere: tau = L^-T x
    n_u, _ = pattern_layout(arrays)
    value, pattern, tau = np.zeros((K, rows.size)), np.full((K, rows.size), -1), np.zeros((K, rows.size, n_a))
    for index, codes in enumerate(contact_patterns(arrays) if rows.size else ()):
        maps = _pattern_maps(arrays, codes[:n_u], codes[n_u:])
        if maps is None:
            continue
        P, g = maps
        h = g @ np.swapaxes(Li, 1, 2)
        for r, i in enumerate(rows):
            grad = Li @ P[:, i, :, None]                                   # (K, n_a, 1): x-space gradient
            val, x = _cone_max(grad @ np.swapaxes(grad, 1, 2), h)
            better = np.sqrt(val) > value[:, r]
            value[:, r] = np.where(better, np.sqrt(val), value[:, r])
            pattern[:, r] = np.where(better, index, pattern[:, r])
            tau[:, r] = np.where(better[:, None], np.einsum("kba,kb->ka", Li, x), tau[:, r])
    return RowReach(value, pattern, tau)


def _eigen_patterns(arrays):
    """Exact maxima where ``lambda(tau)`` is positively homogeneous, for several unilateral rows
    and cone rows: every pattern (unilateral rows active or separated, cones separated, stick,
    slide+ or slide-) is linear in ``tau`` on a polyhedral cone of torques, where each metric is
    maximized exactly by :func:`_cone_max`; the best pattern wins. Where a torque has several
    solutions, this is the maximum over all of them."""
    n_u, _ = pattern_layout(arrays)
    K, n, n_a = arrays.C.shape
    L = np.linalg.cholesky(arrays.W)
    Li = np.linalg.inv(L)                      # x = L^T tau on the unit sphere: tau = L^-T x
    Ioi = np.linalg.inv(arrays.I_obj)
    best = {key: (np.zeros(K), np.zeros((K, n_a))) for key in ("psi", "omega")}
    for codes in contact_patterns(arrays):
        maps = _pattern_maps(arrays, codes[:n_u], codes[n_u:])
        if maps is None:
            continue
        P, g = maps
        GP = arrays.G @ P
        forms = {"psi": np.swapaxes(P, 1, 2) @ arrays.D @ P, "omega": np.swapaxes(GP, 1, 2) @ Ioi @ GP}
        h = g @ np.swapaxes(Li, 1, 2)          # g tau = g L^-T x
        for key, Q in forms.items():
            val, x = _cone_max(Li @ Q @ np.swapaxes(Li, 1, 2), h)
            better = val > best[key][0]
            tau = np.einsum("kba,kb->ka", Li, x)  # L^-T x
            best[key] = (np.where(better, val, best[key][0]), np.where(better[:, None], tau, best[key][1]))
    return _Result(best["psi"][0], best["omega"][0], best["psi"][1], best["omega"][1], 0)


class _ConeStack(_Stack):
    """:class:`_Stack` for systems with cone rows: each evaluation one mixed box-and-cone solve
    (:func:`frictionwrench.solvers.mixed.solve_mixed`), region quadratics from its patterns."""

    def __init__(self, arrays, solver):
        super().__init__(arrays, solver)
        self.cones = arrays.cones
        self.mixed_solver = {"exact": "lemke", "lemke": "lemke", "enumerate": "enumerate"}.get(solver)
        if self.mixed_solver is None:
            raise InputError(f"solver {solver!r} solves box LCPs only; with friction at a contact (cone rows) "
                             "use 'exact', 'lemke' or 'enumerate'")

    #: mixed problems solved in one call at most (the solve's work arrays grow with them)
    BLOCK = 65536

    def evaluate(self, x, patterns=False):
        K, S, n_a = x.shape
        c = x @ self.CT_t + self.c_ext[:, None]
        n = c.shape[-1]
        lam = np.empty((K, S, n))
        step = max(1, self.BLOCK // S)              # whole systems per block: memory flat in K
        for k in range(0, K, step):
            part = slice(k, k + step)
            out, res, status = solve_mixed(self.D[part], c[part].reshape(-1, n), self.lo[part], self.hi[part],
                                           *self.cones, solver=self.mixed_solver, polish=False)
            failed = [j for j in np.flatnonzero(status != "solved") if not status[j].startswith("solved")]
            if failed:
                bad = failed[0]
                raise SolverError(f"box-and-cone solve failed during the maxima search: {status[bad]}",
                                  status=status[bad], residual=res[bad])
            lam[part] = out.reshape(-1, S, n)
        self.evaluations += K * S
        psi = np.sum((lam @ self.D) * lam, axis=-1)
        a = (lam @ self.G_t + self.f_obj) @ self.Ioi.T
        omega = np.sum((a @ self.I_obj) * a, axis=-1)
        if patterns:
            return psi, omega, lam, c
        return psi, omega

    def local_quadratic(self, which, lam, c):
        """Exact quadratic ``x^T H x + 2 h^T x + k`` of a metric on the region of each sample's
        pattern (``lambda = P x + p`` from the pattern's linear system), as :meth:`_Stack.local_quadratic`."""
        K, S, n = lam.shape
        g = K * S
        D = np.repeat(self.D, S, axis=0)
        lo, hi = np.repeat(self.lo, S, axis=0), np.repeat(self.hi, S, axis=0)
        cb, cc = identify(self.D, c.reshape(g, n), self.lo, self.hi, *self.cones, lam.reshape(g, n))
        # lambda is affine in c: its pattern system at c = 0 gives p (bounds), the columns of C T give P
        n_a = self.T.shape[-1]
        CT = np.repeat(np.swapaxes(self.CT_t, 1, 2), S, axis=0)                  # (g, n, n_a)
        base = solve_patterns(D, np.repeat(self.c_ext, S, axis=0), lo, hi, *self.cones, cb, cc)
        zero_b = np.zeros_like(lo)
        cols = [solve_patterns(D, CT[:, :, a], np.where(np.isfinite(lo), zero_b, lo),
                               np.where(np.isfinite(hi), zero_b, hi), *self.cones, cb, cc) for a in range(n_a)]
        P = np.nan_to_num(np.stack(cols, axis=-1)).reshape(K, S, n, n_a)
        p = np.nan_to_num(base).reshape(K, S, n)
        return self._quadratic(which, P, p)
