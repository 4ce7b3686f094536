"""Registry of box-LCP backends and the one entry point ``solve_box_lcp``.

Every backend is an object satisfying :class:`.backend.Backend` (a ``solve`` on batch
arrays returning a :class:`.backend.BackendOutput`, its ``capabilities`` and ``options``),
built by ``make(**fixed)`` of its module; a module serving several names
(``cvxpy-<solver>``, ``qpsolvers-<solver>``) gets the solver as a fixed keyword and says
through ``available(...)`` whether it is installed. Modules are imported only when asked
for, so a missing optional package costs nothing until it is used. Tolerances live in
one table (:mod:`.tolerances`).

Whether an answer is solved is decided here, by frictionwrench's own check, never by the
backend: it must lie in the box, have a row-wise relative residual (each row against its
own terms, :func:`.result.row_residuals`) within the acceptance tolerance, and an
estimated forward error of ``lam`` within the forward tolerance (:mod:`.forward`; the
``exact`` kernel refines and estimates its own). Non-finite answers are never solved.
"""

import importlib
import time
from dataclasses import dataclass, field

import numpy as np

from .._checks import as_vector
from ..errors import InputError, SolverNotAvailable, install_hint
from . import scaling
from ._inputs import as_batch, check_options, positive_number
from .kernels import check_batch
from .backend import Backend, BackendOutput
from .forward import forward_error
from .result import BoxLCPResult
from .tolerances import TOLERANCES, Tolerance, tolerance


@dataclass(frozen=True)
class Entry:
    """Where a backend lives: its module, the package it needs, the pip extra that installs
    it and the fixed keyword arguments of its ``make``."""

    module: str
    package: object = None
    extra: object = None
    fixed: dict = field(default_factory=dict)


BACKENDS = {
    "exact": Entry("frictionwrench.solvers.exact", "numba"),
    "lemke": Entry("frictionwrench.solvers.lemke", "numba"),
    "enumerate": Entry("frictionwrench.solvers.enumerate_"),
    "clarabel": Entry("frictionwrench.solvers.clarabel_", "clarabel", "solvers"),
    "osqp": Entry("frictionwrench.solvers.osqp_", "osqp", "solvers"),
}
for _name in ("clarabel", "osqp", "scs", "piqp", "proxqp", "daqp"):
    BACKENDS[f"cvxpy-{_name}"] = Entry("frictionwrench.solvers.cvxpy_", "cvxpy", "solvers", {"method": _name.upper()})
for _name in ("daqp", "quadprog", "proxqp", "piqp", "highs", "clarabel", "osqp"):
    BACKENDS[f"qpsolvers-{_name}"] = Entry("frictionwrench.solvers.qpsolvers_", "qpsolvers", "solvers",
                                           {"method": _name})

_loaded = {}


def register(name, module, package=None, extra=None, tolerances=None, **fixed):
    """Add a backend ``name`` built by ``module.make(name=name, **fixed)`` (imported on first
    use), with its :class:`.tolerances.Tolerance` (default: the table's default)."""
    BACKENDS[name] = Entry(module, package, extra, fixed)
    if tolerances is not None:
        TOLERANCES[name] = tolerances
    _loaded.pop(name, None)


def _load(name):
    """The backend object of ``name``."""
    return load_backend(name, BACKENDS, _loaded)


def load_backend(name, table, loaded):
    """The backend of ``name`` from ``table`` (name -> :class:`Entry`), built once by its module's
    ``make`` (a :class:`.backend.Backend`), or the module itself where it has none (a module of
    functions: ``solve`` and ``OPTIONS``, the friction-contact backends), and kept in ``loaded``:
    InputError for an unknown name, SolverNotAvailable (with the extra that installs it) where its
    package does not import."""
    if not isinstance(name, str) or name not in table:
        raise InputError(f"solver={name!r} is unknown; known solvers: {sorted(table)}")
    if name in loaded:
        return loaded[name]
    entry = table[name]
    hint = install_hint(entry.extra) if entry.extra else f"pip install {entry.package}"
    try:
        mod = importlib.import_module(entry.module)
    except ImportError as exc:
        raise SolverNotAvailable(f"solver {name!r} needs the package {entry.package!r} ({exc}); "
                                 f"install it with: {hint}") from exc
    if hasattr(mod, "available") and not mod.available(**entry.fixed):
        raise SolverNotAvailable(f"solver {name!r}: {entry.package} is installed but cannot use "
                                 f"{entry.fixed.get('method')!r}; install it with: {hint}")
    if not hasattr(mod, "make"):
        loaded[name] = mod
        return mod
    backend = mod.make(name=name, **entry.fixed)
    assert isinstance(backend, Backend), f"{entry.module}.make does not build a Backend"
    loaded[name] = backend
    return backend


def friction_backend(name, table, loaded, P, options):
    """The friction-contact backend ``name`` of ``table`` (:func:`load_backend`) and its ``options``
    checked against its ``OPTIONS``, a start ``r0`` scaled to the equilibrated problem ``P``."""
    backend = load_backend(name, table, loaded)
    unknown = set(options) - set(backend.OPTIONS)
    if unknown:
        raise InputError(f"solver {name!r} has no option(s) {sorted(unknown)}; allowed: {sorted(backend.OPTIONS)}")
    if options.get("r0") is not None:
        options = {**options, "r0": as_vector("r0", options["r0"], P.q.size) / P.scale}
    return backend, options


def available_solvers():
    """Names of the backends whose packages import on this machine."""
    names = []
    for name in BACKENDS:
        try:
            _load(name)
        except SolverNotAvailable:
            continue
        names.append(name)
    return names


def options_for(name, backend, options):
    """The checked options, ``tol`` defaulting to the tolerance table's."""
    opts = check_options(name, backend.options, options)
    if opts.get("tol") is None and "tol" in backend.options:
        opts["tol"] = tolerance(name).tol
    return {k: v for k, v in opts.items() if v is not None or k != "tol"}


def _empty(n, solver, single):
    z = np.zeros((0, n))
    return BoxLCPResult(z, z.copy(), np.zeros((0, n), np.int8), np.zeros(0), np.zeros(0), np.zeros(0, np.int8),
                        ("solved",), solver, {"solve_time": 0.0, "forward_error": np.zeros(0)})


def _symmetric_form(D, c, solver, required):
    """``(D, c, r)`` with rows of ``D`` and ``c`` divided by ``r`` (``w = r w_sym``; None: no
    change): the row scaling that makes ``D`` symmetric where one does. Otherwise InputError
    if the backend needs a symmetric ``D``, else rows scaled to a unit diagonal."""
    bad = scaling.asymmetric(D)
    if not bad.any():
        return D, c, None
    r = np.ones(D.shape[:2])
    for k in np.flatnonzero(bad):
        rk = scaling.row_symmetrizer(D[k])
        if rk is None and required:
            raise InputError(f"solver {solver!r} needs a symmetric D (a box QP), but D[{k}] is not symmetric "
                             f"nor a symmetric matrix with scaled rows; use solver='lemke' or 'enumerate'")
        if rk is None:
            diag = np.abs(np.diag(D[k]))
            rk = scaling.pow2(np.where(diag > 0, diag, np.abs(D[k]).max(axis=1)))
        r[k] = rk
    g = c.shape[0] // D.shape[0]
    return D / r[:, :, None], c / np.repeat(r, g, axis=0), np.repeat(r, g, axis=0)


def _require_psd(D, solver):
    evals = np.linalg.eigvalsh(scaling.Equilibrated(D, np.zeros((D.shape[0], D.shape[1])), np.zeros((1, D.shape[1])),
                                                    np.zeros((1, D.shape[1]))).D)
    bad = evals[:, 0] < -1e-10 * np.maximum(evals[:, -1], 0.0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"solver {solver!r} needs a positive semidefinite D (a convex box QP); D[{k}] has the "
                         f"eigenvalue {evals[k, 0]:.3g} (diagonally scaled); use solver='exact', 'lemke' or 'enumerate'")


def solve_box_lcp(D, c, lo, hi, solver="exact", accept_tol=None, **options):
    """Solve the box-constrained LCP of docs/model.md section 3 (one problem or a batch).

    Find ``lam`` with ``w = D lam + c``, ``lo <= lam <= hi``, ``lam_i = lo_i => w_i >= 0``,
    ``lam_i = hi_i => w_i <= 0`` and otherwise ``w_i = 0``: the optimality conditions of
    ``min 0.5 lam^T D lam + c^T lam`` over the box, for symmetric PSD ``D``.

    Parameters
    ----------
    D : array_like, (n, n), (N, n, n) or (M, n, n) with M dividing N: consecutive
        blocks of N / M problems share one matrix (likewise the bounds). Backends with
        ``symmetric_only`` need ``D`` symmetric, or symmetric once its rows are scaled.
    c : array_like, (n,) or (N, n)
    lo, hi : array_like, scalar, (n,) or (N, n); may hold -inf / inf
    solver : str
        A name from :func:`available_solvers`.
    accept_tol : float, optional
        Largest row-wise relative residual of a solved answer; default per backend
        (:mod:`frictionwrench.solvers.tolerances`).
    **options
        Backend options (``tol``, ...), see the backend's ``options``.

    Returns
    -------
    BoxLCPResult
        ``status`` is ``"solved"`` only when the answer lies in the box, its row-wise
        relative residual (each row against its own terms) is within ``accept_tol`` and its
        estimated forward error (``extras["forward_error"]``) within the forward tolerance.
    """
    D, c2, lo, hi, single = as_batch(D, c, lo, hi)
    backend = _load(solver)
    opts = options_for(solver, backend, options)
    tols = tolerance(solver)
    accept = tols.accept if accept_tol is None else positive_number("accept_tol", accept_tol)
    N, n = c2.shape
    caps = backend.capabilities
    if caps.max_n is not None and n > caps.max_n:
        raise InputError(f"solver {solver!r} handles n <= {caps.max_n} rows, got n = {n}; use solver='exact'")
    if N == 0:
        return _empty(n, solver, single)
    t0 = time.perf_counter()
    rows = None
    D, c2, rows = _symmetric_form(D, c2, solver, caps.symmetric_only)
    if caps.symmetric_only and not caps.self_checked:
        _require_psd(D, solver)
    if caps.self_checked:
        lam, w, active, residual, rel, ferr, code, messages, out = _solve_self_checked(
            backend, D, c2, lo, hi, opts, tols, accept)
    else:
        lam, w, active, residual, rel, ferr, code, messages, out = _solve_checked(
            backend, D, c2, lo, hi, opts, tols, accept, scaled=caps.equilibrate, full=True)
    code = accepted(code.astype(np.int16), rel, accept)
    if caps.pivoting:  # no answer from a failed pivoting method
        lam[code != 0] = np.nan
    if rows is not None:
        w = w * rows
    out.info["solve_time"] = time.perf_counter() - t0
    out.info["forward_error"] = ferr
    return wrap_result(lam, w, active, residual, rel, code, messages, solver, out.info, single)


def _solve_self_checked(backend, D, c, lo, hi, opts, tols, accept):
    """Solve with a backend that checks its own answers (``exact``); the problems whose data lie
    beyond its kernel's range (``RESCALE``) again, equilibrated (:func:`_solve_checked`)."""
    N = c.shape[0]
    out = backend.solve(D, c, lo, hi, ftol=tols.forward, **opts)
    w, active, residual, rel, ferr = out.check
    lam, code = out.lam, out.code
    again = np.flatnonzero(code == backend.RESCALE)
    if again.size:
        g, gb = N // D.shape[0], N // lo.shape[0]
        sub = _solve_checked(backend, D[again // g], c[again], lo[again // gb], hi[again // gb], opts, tols,
                             accept, scaled=True)
        for arr, new in zip((lam, w, active, residual, rel, ferr, code), sub):
            arr[again] = new
    return lam, w, active, residual, rel, ferr, code, out.messages, out


def _solve_checked(backend, D, c, lo, hi, opts, tols, accept, scaled, full=False):
    """Solve with a backend on (optionally) equilibrated data and check the answer there."""
    N = c.shape[0]
    eq = scaling.Equilibrated(D, c, lo, hi, lcp=not backend.capabilities.symmetric_only) if scaled else None
    Ds, cs, los, his = (eq.D, eq.c, eq.lo, eq.hi) if scaled else (D, c, lo, hi)
    if backend.capabilities.self_checked:
        out = backend.solve(Ds, cs, los, his, ftol=tols.forward, **opts)
        lam_s, (w_s, active, _, rel, ferr) = out.lam, out.check
        code = out.code
    else:
        out = backend.solve(Ds, cs, los, his, **opts)
        gb = N // los.shape[0]
        lam_s = np.clip(np.asarray(out.lam, dtype=float), np.repeat(los, gb, axis=0), np.repeat(his, gb, axis=0))
        w_s, active, _, rel = check_batch(Ds, cs, los, his, np.ascontiguousarray(lam_s))
        ferr = forward_error(Ds, cs, lam_s, w_s, los, his, rel, N // Ds.shape[0], gb)
        code = accepted(out.code.copy(), rel, accept, ferr, tols.forward, lam_s)
    lam = eq.lam(lam_s) if scaled else lam_s
    w = eq.w(w_s) if scaled else w_s
    gb = N // lo.shape[0]
    lo_k, hi_k = np.repeat(lo, gb, axis=0), np.repeat(hi, gb, axis=0)
    with np.errstate(invalid="ignore", over="ignore"):
        residual = np.max(np.abs(lam - np.clip(lam - w, lo_k, hi_k)), axis=1, initial=0.0)
    if scaled:
        active = np.where(lam <= lo_k, -1, np.where(lam >= hi_k, 1, 0)).astype(np.int8)
    if full:
        return lam, w, active, residual, rel, ferr, code, out.messages, out
    return lam, w, active, residual, rel, ferr, code


def accepted(code, rel, accept, ferr=None, forward=None, lam=None):
    """frictionwrench's acceptance, the one place it is decided: of the answers a backend calls solved
    (``code`` 0), marks in place -1 where the row-wise relative residual ``rel`` exceeds ``accept``,
    -2 where the estimated forward error ``ferr`` exceeds ``forward``, -3 where ``lam`` is not finite
    (the checks whose arguments are None are skipped; :func:`wrap_result` names the marks). Returns ``code``."""
    code[(code == 0) & ~(rel <= accept)] = -1
    if ferr is not None:
        code[(code == 0) & ~(ferr <= forward)] = -2
    if lam is not None:
        code[(code == 0) & ~np.all(np.isfinite(lam), axis=1)] = -3
    return code


INACCURATE = "inaccurate: residual above tolerance"
FORWARD = "inaccurate: estimated forward error of lam above tolerance (ill-conditioned free block)"
NOT_FINITE = "non-finite result"


def wrap_result(lam, w, active, residual, rel, code, messages, solver, extras, single):
    """The :class:`BoxLCPResult`, with the placeholder codes (-1 inaccurate, -2 forward error,
    -3 non-finite) given messages of their own."""
    messages = tuple(messages)
    code = np.asarray(code).astype(np.int16)
    for mark, text in ((-1, INACCURATE), (-2, FORWARD), (-3, NOT_FINITE)):
        if np.any(code == mark):
            if text not in messages:
                messages = messages + (text,)
            code[code == mark] = messages.index(text)
    code = code.astype(np.int8)
    if single:
        return BoxLCPResult(lam[0], w[0], active[0], float(residual[0]), float(rel[0]), int(code[0]),
                            messages, solver, extras)
    return BoxLCPResult(lam, w, active, residual, rel, code, messages, solver, extras)


def judge(D, c, lo, hi, lam, status, name="external", tolerances=Tolerance()):
    """frictionwrench's check of answers ``lam`` (N, n) found elsewhere (``status``: one string
    per problem), on batch arrays as a backend gets them: a :class:`BoxLCPResult`."""
    out = BackendOutput.from_strings(lam, status)
    N = c.shape[0]
    gb = N // lo.shape[0]
    lam = np.clip(out.lam, np.repeat(lo, gb, axis=0), np.repeat(hi, gb, axis=0))
    w, active, residual, rel = check_batch(D, c, lo, hi, np.ascontiguousarray(lam))
    ferr = forward_error(D, c, lam, w, lo, hi, rel, N // D.shape[0], gb)
    code = accepted(out.code.astype(np.int16), rel, tolerances.accept, ferr, tolerances.forward)
    return wrap_result(lam, w, active, residual, rel, code, out.messages, name, {"forward_error": ferr}, False)
