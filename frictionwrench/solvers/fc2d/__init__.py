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

import numpy as np

from ...errors import InputError, MissingDependency
from . import convex, enumerate_, lemke, nsgs
from ._core import STATE_NAMES, check_problem, natural_map_error, states

BACKENDS = {"lemke": lemke, "nsgs": nsgs, "enumerate": enumerate_, "convex": convex}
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
        True exactly when ``error <= tol`` and the backend solved the problem it solves.
    status : str
        ``"solved"`` (possibly ``"solved: one of K solutions"``) or the reason of failure.
    error : float
        Natural-map (De Saxce) error ``||r - P_C(r - (u + [mu |u_t|, 0]))|| / (1 + ||q||)``,
        computed by frictionwrench from ``M``, ``q``, ``r`` (``inf`` without an answer).
    states : list of str
        Per contact ``"separated"`` (``r = 0``), ``"stick"`` (``u_t = 0``), ``"slide+"``
        (``r_t = +mu r_n``, ``u_t < 0``) or ``"slide-"`` (``r_t = -mu r_n``, ``u_t > 0``).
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


def _run(name, M, q, mu, tol, options):
    backend = BACKENDS[name]
    unknown = set(options) - set(backend.OPTIONS)
    if unknown:
        raise InputError(f"solver {name!r} has no option(s) {sorted(unknown)}; allowed: {sorted(backend.OPTIONS)}")
    out = backend.solve(M, q, mu, tol=tol, **options)
    r, status, extras = out[:3]
    unique = out[3] if len(out) > 3 else None
    error = natural_map_error(M, q, mu, r)
    return r, status, extras, unique, error, status.startswith("solved") and error <= tol


def _default_chain(n):
    if n <= DEFAULT_ENUMERATE:
        return ["enumerate"]
    chain = ["lemke", "nsgs"] if n <= DEFAULT_LEMKE_FIRST else ["nsgs"] + (["lemke"] if n <= DEFAULT_LEMKE_MAX else [])
    chain.append("convex+nsgs")
    if n <= enumerate_.OPTIONS["max_contacts"]:
        chain.append("enumerate")
    return chain


def solve_friction_contact(M, q, mu, solver=None, *, tol=1e-10, **options):
    """Solve the 2-D friction-contact problem ``u = M r + q`` with Coulomb's law per contact.

    Parameters
    ----------
    M : array_like or scipy.sparse matrix, (2n, 2n)
        Delassus matrix in the contact frames (rows/columns ``2i`` normal, ``2i+1`` tangential).
    q : array_like, (2n,)
        Free velocities.
    mu : float or array_like, (n,)
        Friction coefficients, ``>= 0``.
    solver : {None, "lemke", "nsgs", "enumerate", "convex"}
        None: the fastest exact backend for the problem's size, then the next ones while the
        answer's error is above ``tol`` (``extras["tried"]``); a failed answer is never a success.
    tol : float
        Natural-map error at or below which an answer counts as a solution (default 1e-10).
    **options
        Options of the named backend (see each module's ``OPTIONS``); not with ``solver=None``.

    Returns
    -------
    FrictionContactResult
    """
    t0 = time.perf_counter()
    M, q, mu = check_problem(M, q, mu)
    tol = float(tol)
    if not tol > 0:
        raise InputError(f"tol must be > 0, got {tol}")
    n = mu.size
    if solver is not None:
        if solver not in BACKENDS:
            raise InputError(f"solver must be None or one of {sorted(BACKENDS)}, got {solver!r}")
        r, status, extras, unique, error, ok = _run(solver, M, q, mu, tol, options)
    else:
        if options:
            raise InputError(f"options {sorted(options)} need a named solver (solver=None picks one)")
        tried, unique = [], None
        for name in _default_chain(n):
            try:
                if name == "convex+nsgs":
                    r0 = _run("convex", M, q, mu, tol, {})[0]
                    r, status, extras, unique_k, error, ok = _run("nsgs", M, q, mu, tol,
                                                                  {"r0": r0} if np.all(np.isfinite(r0)) else {})
                else:
                    r, status, extras, unique_k, error, ok = _run(name, M, q, mu, tol, {})
            except (InputError, MissingDependency) as exc:  # convex: nonsymmetric M, or no clarabel
                tried.append({"solver": name, "status": str(exc), "error": np.inf})
                continue
            unique = unique_k if unique_k is not None else unique
            tried.append({"solver": name, "status": status, "error": error})
            solver = name
            if ok or name == "enumerate":
                break
        extras = {**extras, "tried": tried}
    u = M @ r + q
    ok = status.startswith("solved") and error <= tol
    return FrictionContactResult(r, u, bool(ok), status if ok or not status.startswith("solved") else
                                 f"inaccurate: error {error:.3g} above tol {tol:.3g}", error,
                                 states(M, q, mu, r), solver, unique, time.perf_counter() - t0, extras)


__all__ = ["solve_friction_contact", "FrictionContactResult", "BACKENDS", "STATE_NAMES"]
