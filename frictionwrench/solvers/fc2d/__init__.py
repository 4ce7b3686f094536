"""``solve_friction_contact``: the 2-D friction-contact problem in Siconos' form.

Find ``r`` with ``u = M r + q`` and, per contact ``i`` (rows ``2i`` normal, ``2i + 1``
tangential), Signorini's condition ``0 <= u_n _|_ r_n >= 0`` and Coulomb's law in 2-D:
``|r_t| <= mu_i r_n``, ``r_t = +mu_i r_n`` if ``u_t < 0``, ``r_t = -mu_i r_n`` if ``u_t > 0``
(the force opposes the sliding velocity), ``u_t = 0`` strictly inside the cone. Units are
the caller's (forces or impulses ``r``, velocities ``u``); the contact frame is the one of the
rows. Backends (one module each): ``lemke``, ``nsgs``, ``enumerate`` (exact Coulomb solvers)
and ``convex`` (the convex relaxation: a different model, see its module).
"""

import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from ...errors import InputError, MissingDependency
from .. import scaling
from .._inputs import friction_prepared
from ..registry import Entry, friction_backend, load_backend
from ._core import STATE_NAMES, check_problem, coulomb_residual, diagonal_blocks, feasible, natural_map_error, states

#: one module per backend (``solve(M, q, mu, tol, **options)`` and its ``OPTIONS``), imported when first used
BACKENDS = {
    "lemke": Entry("frictionwrench.solvers.fc2d.lemke", "numba"),
    "nsgs": Entry("frictionwrench.solvers.fc2d.nsgs", "numba"),
    "enumerate": Entry("frictionwrench.solvers.fc2d.enumerate_"),
    "convex": Entry("frictionwrench.solvers.fc2d.convex", "clarabel", "solvers"),
}
_loaded = {}
#: the default's order, by measurement (benchmarks/results/fc2d.md, median times on random chains):
#: enumeration up to DEFAULT_ENUMERATE contacts (0.2 ms, as fast as Lemke, and it decides
#: uniqueness and proves that no solution exists), Lemke first up to DEFAULT_LEMKE_FIRST contacts
#: (0.2-0.7 ms up to 20 contacts, where nsgs takes 0.9-2.7 ms), nsgs first above (2.9 ms at 40
#: contacts, Lemke 11 ms; 6 ms at 80, Lemke 0.5 s). The fallbacks: the other of the two (Lemke up
#: to DEFAULT_LEMKE_MAX contacts: its dense tableau of 4n rows grows as n^3 with the pivots; one
#: trial with 1000 contacts took 230 s), nsgs warm-started by the convex relaxation, enumeration
#: up to 8 contacts.
DEFAULT_ENUMERATE = 2
DEFAULT_LEMKE_FIRST = 25
DEFAULT_LEMKE_MAX = 200


@dataclass
class FrictionContactResult:
    """Answer of :func:`solve_friction_contact`.

    Attributes
    ----------
    r : ndarray, (2n,)
        Contact forces (normal, tangential per contact); NaN where no answer was found.
    u : ndarray, (2n,)
        ``M r + q``: the contact velocities.
    success : bool
        True exactly when ``residual <= tol`` and the backend solved the problem it solves.
        (Not ``error``: its normalisation by ``1 + ||q||`` accepts wrong answers of a problem
        with large ``q`` and rejects exact ones of a problem with small ``M``.)
    status : str
        ``"solved"`` (possibly ``"solved: one of K solutions"``) or the reason of failure.
    error : float
        Natural-map (De Saxce) error ``||r - P_C(r - (u + [mu |u_t|, 0]))|| / (1 + ||q||)``,
        computed by frictionwrench from ``M``, ``q``, ``r`` (``inf`` without an answer); the
        measure of Siconos' tests, reported for comparison.
    residual : float
        Largest violation of Signorini's and Coulomb's conditions, each contact relative to its
        own terms (``_core.coulomb_residual``; scale-invariant): the acceptance test.
    states : list of str
        Per contact ``"separated"`` (``r = 0``), ``"stick"`` (``u_t = 0``), ``"slide+"``
        (``r_t = +mu r_n``, ``u_t < 0``) or ``"slide-"`` (``r_t = -mu r_n``, ``u_t > 0``).
        Classified on the equilibrated problem (``_equilibrate``), so the same for any units.
    solver : str
        Backend that produced ``r``.
    unique : bool or None
        False where enumeration found several solutions (or a continuum), True where it found
        exactly one, None where uniqueness was not decided.
    seconds : float
        Wall time of the whole call.
    extras : dict
        Backend output (sweeps, pivots, all solutions, the backends tried by the default).
    """

    r: np.ndarray
    u: np.ndarray
    success: bool
    status: str
    error: float
    states: list
    solver: str
    unique: object
    seconds: float
    extras: dict = field(default_factory=dict)
    residual: float = np.inf


def _row_scale(M):
    """Positive ``r`` such that ``M / r`` (row ``i`` divided by ``r_i``) is symmetric where ``M`` is a
    symmetric matrix with scaled rows (:func:`..scaling.row_symmetrizer`), else has a unit diagonal:
    a positive scaling of a row of ``(M, q)`` leaves the solutions of the Coulomb problem as they are
    (each condition involves the sign of a velocity only)."""
    symmetric = not (scaling.sparse_asymmetric(M) if sp.issparse(M) else scaling.asymmetric(M[None])[0])
    if symmetric:
        return np.ones(M.shape[0])
    r = scaling.row_symmetrizer(M)
    if r is not None:
        return r
    diag = np.abs(M.diagonal())
    rows = np.asarray(abs(M).max(axis=1).todense()).ravel() if sp.issparse(M) else np.abs(M).max(axis=1)
    return np.where(diag > 0, diag, np.where(rows > 0, rows, 1.0))


def _equilibrate(M, q, n):
    """The same problem scaled: ``(Ms, qs, scale)`` with ``Ms = D R^-1 M D``, ``qs = D R^-1 q / sigma``,
    ``r = scale * rs`` (``scale = sigma D``, per row). ``R`` scales rows independently
    (:func:`_row_scale`: back to symmetric, or to a unit diagonal); ``D`` is constant per contact
    (``1 / sqrt(max |W_ii|)`` of its diagonal block, else of the contact's rows), which keeps the cone,
    the symmetry and the definiteness of ``M``; ``sigma = max |D R^-1 q|``. Every backend then sees
    a problem of unit scale: their absolute thresholds (pivots, conditions) act the same for any
    units of ``M`` and ``q`` and any scaling of its rows."""
    r = _row_scale(M)
    M = sp.csr_matrix(sp.diags(1.0 / r) @ M) if sp.issparse(M) else M / r[:, None]
    q = q / r
    W = np.abs(diagonal_blocks(M, n)).max(axis=(1, 2))
    rows = np.asarray(abs(M).max(axis=1).todense()).ravel() if sp.issparse(M) else np.abs(M).max(axis=1)
    rows = np.maximum(rows[0::2], rows[1::2])
    size = np.where(W > 0, W, np.where(rows > 0, rows, 1.0))
    d = np.repeat(1.0 / np.sqrt(size), 2)
    Ms = sp.csr_matrix(sp.diags(d) @ M @ sp.diags(d)) if sp.issparse(M) else d[:, None] * M * d[None, :]
    sigma = np.abs(d * q).max()
    sigma = sigma if 0 < sigma < np.inf else 1.0
    return Ms, d * q / sigma, sigma * d


class _Attempt(NamedTuple):
    """One backend's answer in the caller's units, judged: ``ok`` where the backend solved its problem
    and the Coulomb residual is within ``tol``."""

    solver: str
    r: np.ndarray
    status: str
    extras: dict
    unique: object
    error: float
    residual: float
    ok: bool


def _run(name, P, mu, tol, options):
    """Backend ``name`` on the equilibrated problem ``P`` (``M, q, Ms, qs, scale``): an :class:`_Attempt`
    whose ``r`` is put into the cones (:func:`._core.feasible`) before it is judged."""
    backend, options = friction_backend(name, BACKENDS, _loaded, P, options)
    out = backend.solve(P.Ms, P.qs, mu, tol=tol, **options)
    r, status, extras = out[:3]
    r = feasible(r * P.scale, mu) if np.all(np.isfinite(r)) else r * P.scale
    if "solutions" in extras:
        extras = {**extras, "solutions": [s * P.scale for s in extras["solutions"]]}
    residual = coulomb_residual(P.M, P.q, mu, r)
    return _Attempt(name, r, status, extras, out[3] if len(out) > 3 else None, natural_map_error(P.M, P.q, mu, r),
                    residual, status.startswith("solved") and residual <= tol)


def _default_chain(n):
    if n <= DEFAULT_ENUMERATE:
        return ["enumerate"]
    chain = ["lemke", "nsgs"] if n <= DEFAULT_LEMKE_FIRST else ["nsgs"] + (["lemke"] if n <= DEFAULT_LEMKE_MAX else [])
    chain.append("convex+nsgs")
    if n <= load_backend("enumerate", BACKENDS, _loaded).OPTIONS["max_contacts"]:
        chain.append("enumerate")
    return chain


def _chain(P, mu, tol):
    """The default: the backends of :func:`_default_chain` in turn until one solves the problem; the
    best answer of all (smallest residual) where none does, never a worse later one."""
    tried, unique, best = [], None, None
    for name in _default_chain(mu.size):
        try:
            if name == "convex+nsgs":
                r0 = _run("convex", P, mu, tol, {}).r
                attempt = _run("nsgs", P, mu, tol, {"r0": r0} if np.all(np.isfinite(r0)) else {})._replace(solver=name)
            else:
                attempt = _run(name, P, mu, tol, {})
        except (InputError, MissingDependency) as exc:  # convex: nonsymmetric M, or no clarabel
            tried.append({"solver": name, "status": str(exc), "error": np.inf, "residual": np.inf})
            continue
        unique = attempt.unique if attempt.unique is not None else unique
        tried.append({"solver": name, "status": attempt.status, "error": attempt.error, "residual": attempt.residual})
        if best is None or attempt.ok or (not best.ok and attempt.residual < best.residual):
            best = attempt
        if attempt.ok or name == "enumerate":
            break
    return best._replace(extras={**best.extras, "tried": tried}, unique=unique)


def solve_friction_contact(M, q=None, mu=None, solver=None, *, dimension=2, tol=1e-10, **options):
    """Solve the 2-D friction-contact problem ``u = M r + q`` with Coulomb's law per contact
    (``dimension=3``: the 3-D problem, :func:`frictionwrench.solvers.fc3d.solve_friction_contact_3d`).

    Parameters
    ----------
    M : array_like, scipy.sparse matrix, or a problem read by ``read_siconos_friction_contact``
        The problem file's ``M``, ``q``, ``mu`` and ``dimension`` where ``q`` and ``mu`` are None;
        else the Delassus matrix in the contact frames, (2n, 2n): rows/columns ``2i`` normal,
        ``2i+1`` tangential.
        Delassus matrix in the contact frames (rows/columns ``2i`` normal, ``2i+1`` tangential).
    q : array_like, (2n,)
        Free velocities.
    mu : float or array_like, (n,)
        Friction coefficients, ``>= 0``.
    dimension : {2, 3}
    solver : {None, "lemke", "nsgs", "enumerate", "convex"}
        None: the fastest exact backend for the problem's size, then the next ones while the
        answer's residual is above ``tol`` (``extras["tried"]``), returning the best answer found; a
        failed answer is never a success.
    tol : float
        Coulomb residual (``FrictionContactResult.residual``) at or below which an answer counts
        as a solution (default 1e-10).
    **options
        Options of the named backend (see each module's ``OPTIONS``); not with ``solver=None``.

    Returns
    -------
    FrictionContactResult
    """
    if q is None and mu is None and hasattr(M, "dimension"):   # a FrictionContactFile
        M, q, mu, dimension = M.M, M.q, M.mu, M.dimension
    if dimension == 3:
        from ..fc3d import solve_friction_contact_3d
        return solve_friction_contact_3d(M, q, mu, solver, tol=tol, **options)
    if dimension != 2:
        raise InputError(f"dimension must be 2 or 3, got {dimension!r}")
    t0 = time.perf_counter()
    P, mu, tol = friction_prepared(M, q, mu, tol, solver, options, check_problem, _equilibrate)
    M, q, Ms, qs, scale = P.M, P.q, P.Ms, P.qs, P.scale
    if solver is None:
        out = _chain(P, mu, tol)
    elif solver in BACKENDS:
        out = _run(solver, P, mu, tol, options)
    else:
        raise InputError(f"solver must be None or one of {sorted(BACKENDS)}, got {solver!r}")
    status = out.status if out.ok or not out.status.startswith("solved") else \
        f"inaccurate: Coulomb residual {out.residual:.3g} above tol {tol:.3g}"
    return FrictionContactResult(out.r, M @ out.r + q, out.ok, status, out.error, states(Ms, qs, mu, out.r / scale),
                                 out.solver, out.unique, time.perf_counter() - t0, out.extras, out.residual)


__all__ = ["solve_friction_contact", "FrictionContactResult", "BACKENDS", "STATE_NAMES"]
