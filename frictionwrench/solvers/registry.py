"""Registry of box-LCP backends and the one entry point ``solve_box_lcp``.

Every backend is a module with ``solve(D, c, lo, hi, **options) -> (lam, status,
extras)`` on batch arrays (``D`` (M, n, n), ``c`` (N, n), bounds (M', n), M and M'
dividing N) and an ``OPTIONS`` dict of its defaults; ``status`` is a string per
problem, or codes into the module's ``STATUS_TEXT``. A module serving several names
(``cvxpy-<solver>``, ``qpsolvers-<solver>``) gets the solver as a fixed keyword and
says through ``available(...)`` whether it is installed. Modules are imported only when
asked for, so a missing optional package costs nothing until it is used. The
residual of every answer is computed here (``check_batch``), except for ``exact``
(``SELF_CHECKED``), whose kernel computes the same quantities while solving.
"""

import importlib
import time

import numpy as np

from ..errors import InputError, SolverNotAvailable, install_hint
from ._kernel import check_batch
from .result import BoxLCPResult

# name -> (module, the package it needs, pip extra that installs it, fixed keyword arguments)
BACKENDS = {
    "exact": ("frictionwrench.solvers.exact", "numba", None, {}),
    "lemke": ("frictionwrench.solvers.lemke", "numba", None, {}),
    "enumerate": ("frictionwrench.solvers.enumerate_", None, None, {}),
    "clarabel": ("frictionwrench.solvers.clarabel_", "clarabel", "solvers", {}),
    "osqp": ("frictionwrench.solvers.osqp_", "osqp", "solvers", {}),
}
for _name in ("clarabel", "osqp", "scs", "piqp", "proxqp", "daqp"):
    BACKENDS[f"cvxpy-{_name}"] = ("frictionwrench.solvers.cvxpy_", "cvxpy", "solvers", {"method": _name.upper()})
for _name in ("daqp", "quadprog", "proxqp", "piqp", "highs", "clarabel", "osqp"):
    BACKENDS[f"qpsolvers-{_name}"] = ("frictionwrench.solvers.qpsolvers_", "qpsolvers", "solvers", {"method": _name})

#: relative natural-map residual above which a "solved" answer is reported as failed: round-off
#: level for the pivoting methods; 1e-6 for the iterative and interior-point backends, whose
#: default ``tol`` keeps them near 1e-7 or below on the benchmark problems (benchmarks/solvers.py)
DEFAULT_ACCEPT_TOL = 1e-6
ACCEPT_TOL = {name: DEFAULT_ACCEPT_TOL for name in BACKENDS} | {"exact": 1e-10, "lemke": 1e-10,
                                                                "enumerate": 1e-8}


def register(name, module, package=None, extra=None, accept_tol=DEFAULT_ACCEPT_TOL, **fixed):
    """Add a backend ``name`` implemented by ``module`` (imported on first use); ``fixed``
    keyword arguments are passed to its ``solve`` on every call."""
    BACKENDS[name] = (module, package, extra, fixed)
    ACCEPT_TOL[name] = accept_tol


def _load(name):
    """The backend module of ``name`` and its fixed keyword arguments."""
    if name not in BACKENDS:
        raise InputError(f"solver={name!r} is unknown; known solvers: {sorted(BACKENDS)}")
    module, package, extra, fixed = BACKENDS[name]
    hint = install_hint(extra) if extra else f"pip install {package}"
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise SolverNotAvailable(f"solver {name!r} needs the package {package!r} ({exc}); "
                                 f"install it with: {hint}") from exc
    if hasattr(mod, "available") and not mod.available(**fixed):
        raise SolverNotAvailable(f"solver {name!r}: {package} is installed but cannot use "
                                 f"{fixed.get('method')!r}; install it with: {hint}")
    return mod, fixed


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


def _as_batch(D, c, lo, hi):
    """Check shapes and return float arrays (N|1, n, n), (N, n), (N|1, n), (N|1, n), single?"""
    D = np.asarray(D, dtype=float)
    c = np.asarray(c, dtype=float)
    single = c.ndim == 1
    if c.ndim not in (1, 2):
        raise InputError(f"c must have shape (n,) or (N, n), got {c.shape}")
    c2 = c[None] if single else c
    N, n = c2.shape
    if D.ndim == 2:
        D = D[None]
    if D.ndim != 3 or D.shape[1:] != (n, n) or N % D.shape[0]:
        raise InputError(f"D must have shape ({n}, {n}), ({N}, {n}, {n}) or (M, {n}, {n}) with M dividing {N} "
                         f"to match c {c.shape}, got {D.shape}")
    bounds = []
    for name, b in (("lo", lo), ("hi", hi)):
        b = np.asarray(b, dtype=float)
        b = np.broadcast_to(b, (n,)) if b.ndim == 0 else b
        b = b[None] if b.ndim == 1 else b
        if b.ndim != 2 or b.shape[1] != n or N % b.shape[0]:
            raise InputError(f"{name} must have shape ({n},), ({N}, {n}) or (M, {n}) with M dividing {N}, "
                             f"got {np.shape(b)}")
        if np.any(np.isnan(b)):
            raise InputError(f"{name} must not contain NaN")
        bounds.append(np.ascontiguousarray(b))
    lo, hi = bounds
    if np.any(lo > hi):
        raise InputError(f"lo must be <= hi in every row, got lo={lo.tolist()} hi={hi.tolist()}")
    if np.any(lo == np.inf) or np.any(hi == -np.inf):
        raise InputError("lo must be below inf and hi above -inf (no finite lam would lie in the box), "
                         f"got lo={lo.tolist()} hi={hi.tolist()}")
    if not (np.all(np.isfinite(D)) and np.all(np.isfinite(c))):
        raise InputError("D and c must be finite")
    return np.ascontiguousarray(D), np.ascontiguousarray(c2), lo, hi, single


INACCURATE = "inaccurate: residual above tolerance"


def _encode(status, texts):
    """Status per problem as int8 codes into a tuple of messages (0 solved, 1 inaccurate)."""
    messages = ("solved", INACCURATE)
    status = np.asarray(status)
    if texts is not None and status.dtype.kind in "iu":
        extra = tuple(texts[1:])
        code = np.where(status == 0, 0, status + 1).astype(np.int8)
        return code, messages + extra
    uniq, inverse = np.unique(status.astype(str), return_inverse=True)
    others = [u for u in uniq if u not in messages]
    lookup = np.array([messages.index(u) if u in messages else 2 + others.index(u) for u in uniq], np.int8)
    return lookup[inverse.reshape(-1)], messages + tuple(others)


def solve_box_lcp(D, c, lo, hi, solver="exact", accept_tol=None, **options):
    """Solve the box-constrained LCP of MODEL.md section 3 (one problem or a batch).

    Find ``lam`` with ``w = D lam + c``, ``lo <= lam <= hi``, ``lam_i = lo_i => w_i >= 0``,
    ``lam_i = hi_i => w_i <= 0`` and otherwise ``w_i = 0``: the optimality conditions of
    ``min 0.5 lam^T D lam + c^T lam`` over the box, for symmetric PSD ``D``.

    Parameters
    ----------
    D : array_like, (n, n), (N, n, n) or (M, n, n) with M dividing N: consecutive
        blocks of N / M problems share one matrix (likewise the bounds)
    c : array_like, (n,) or (N, n)
    lo, hi : array_like, scalar, (n,) or (N, n); may hold -inf / inf
    solver : str
        A name from :func:`available_solvers`.
    accept_tol : float, optional
        Relative natural-map residual above which an answer is reported as failed;
        default per backend (``ACCEPT_TOL``).
    **options
        Backend options (``tol``, ...), see the backend's ``OPTIONS``.

    Returns
    -------
    BoxLCPResult
        ``status`` is ``"solved"`` only when the natural-map residual computed here is
        within the acceptance tolerance (relative to the data).
    """
    D, c2, lo, hi, single = _as_batch(D, c, lo, hi)
    backend, fixed = _load(solver)
    check_options(solver, backend, options)
    t0 = time.perf_counter()
    lam, status, extras = backend.solve(D, c2, lo, hi, **fixed, **options)
    extras["solve_time"] = time.perf_counter() - t0
    checked = extras.pop("check") if getattr(backend, "SELF_CHECKED", False) else None
    return make_result(D, c2, lo, hi, lam, status, extras, solver, getattr(backend, "STATUS_TEXT", None),
                       accept_tol, single, checked)


def check_options(solver, backend, options):
    """Raise InputError for an option the backend does not have."""
    unknown = set(options) - set(backend.OPTIONS)
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)} for solver {solver!r}; "
                         f"allowed: {sorted(backend.OPTIONS)}")


def make_result(D, c2, lo, hi, lam, status, extras, solver, texts=None, accept_tol=None, single=False,
                checked=None):
    """Check a backend's answer (unless the exact kernel already did: ``checked``) and wrap it."""
    accept = ACCEPT_TOL.get(solver, DEFAULT_ACCEPT_TOL) if accept_tol is None else float(accept_tol)
    if checked is None:
        lam = np.ascontiguousarray(lam, dtype=float)
        checked = check_batch(D, c2, lo, hi, lam)
    w, active, residual, rel = checked
    code, messages = _encode(status, texts)
    code[(code == 0) & ~(rel <= accept)] = 1
    if single:
        return BoxLCPResult(lam[0], w[0], active[0], float(residual[0]), float(rel[0]), int(code[0]),
                            messages, solver, extras)
    return BoxLCPResult(lam, w, active, residual, rel, code, messages, solver, extras)
