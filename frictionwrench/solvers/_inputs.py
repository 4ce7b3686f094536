"""Checks of the arguments of the solvers (``solve_box_lcp``, ``solve_lcp``, the cone programs and
the friction-contact problems): errors name the argument, the value and what is allowed."""

import numbers
from types import SimpleNamespace

import numpy as np

from .._checks import as_vector, real_array
from ..errors import InputError


def _brief(value):
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def positive_number(name, value, *, allow_none=False):
    """A finite positive float (or None when allowed)."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value) or value <= 0:
        allowed = "a finite number > 0" + (" or None" if allow_none else "")
        raise InputError(f"{name} must be {allowed}, got {_brief(value)}")
    return float(value)


def count(name, value, *, allow_none=False):
    """A nonnegative integer (or None when allowed)."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        allowed = "an integer >= 0" + (" or None" if allow_none else "")
        raise InputError(f"{name} must be {allowed}, got {_brief(value)}")
    return int(value)


def check_options(solver, defaults, options):
    """Options of backend ``solver`` (``defaults``: name -> default), checked by the kind of
    their default: ``tol`` a positive number, ``max_iter`` a nonnegative integer, flags booleans."""
    unknown = set(options) - set(defaults)
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)} for solver {solver!r}; allowed: {sorted(defaults)}")
    out = {}
    for key, value in options.items():
        where = f"option {key} of solver {solver!r}"
        default = defaults[key]
        if key == "tol":
            out[key] = positive_number(where, value, allow_none=True)
        elif key == "max_iter" or isinstance(default, numbers.Integral) and not isinstance(default, bool):
            out[key] = count(where, value, allow_none=True)
        elif isinstance(default, bool):
            if not isinstance(value, (bool, np.bool_)):
                raise InputError(f"{where} must be True or False, got {_brief(value)}")
            out[key] = bool(value)
        else:
            out[key] = value
    return out


def as_batch(D, c, lo, hi, names=("D", "c", "lo", "hi")):
    """Check shapes and values; return float arrays (M, n, n), (N, n), (M', n), (M', n), single?"""
    nD, nc, nlo, nhi = names
    D = real_array(nD, D)
    c = real_array(nc, c)
    single = c.ndim == 1
    if c.ndim not in (1, 2):
        raise InputError(f"{nc} must have shape (n,) or (N, n), got {c.shape}")
    c2 = c[None] if single else c
    N, n = c2.shape
    if D.ndim == 2:
        D = D[None]
    if D.ndim != 3 or D.shape[1:] != (n, n) or D.shape[0] == 0 or N % D.shape[0]:
        raise InputError(f"{nD} must have shape ({n}, {n}), ({N}, {n}, {n}) or (M, {n}, {n}) with M dividing {N} "
                         f"to match {nc} {c.shape}, got {D.shape}")
    bounds = []
    for name, b in ((nlo, lo), (nhi, hi)):
        b = real_array(name, b)
        b = np.broadcast_to(b, (n,)) if b.ndim == 0 else b
        b = b[None] if b.ndim == 1 else b
        if b.ndim != 2 or b.shape[1] != n or b.shape[0] == 0 or N % b.shape[0]:
            raise InputError(f"{name} must have shape ({n},), ({N}, {n}) or (M, {n}) with M dividing {N}, "
                             f"got {np.shape(b)}")
        if np.any(np.isnan(b)):
            raise InputError(f"{name} must not contain NaN, got {b.tolist()}")
        bounds.append(np.ascontiguousarray(b))
    lo, hi = bounds
    if np.any(lo > hi):
        raise InputError(f"{nlo} must be <= {nhi} in every row, got {nlo}={lo.tolist()} {nhi}={hi.tolist()}")
    if np.any(lo == np.inf) or np.any(hi == -np.inf):
        raise InputError(f"{nlo} must be below inf and {nhi} above -inf (no finite lam would lie in the box), "
                         f"got {nlo}={lo.tolist()} {nhi}={hi.tolist()}")
    for name, arr in ((nD, D), (nc, c2)):
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{name} must be finite, got non-finite values")
    return np.ascontiguousarray(D), np.ascontiguousarray(c2), lo, hi, single


def friction_problem(M, q, mu, dim, rows):
    """``(M, q, mu)`` of a friction-contact problem checked: ``M`` a float ndarray or scipy CSR matrix
    of shape ``(dim n, dim n)``, ``q`` a finite vector of ``dim n`` values (``rows``: the names of a
    contact's rows, for the error), ``mu`` one value or ``n`` values ``>= 0``."""
    import scipy.sparse as sp  # (here: the other solvers, and the command line's start, do without it)

    q = as_vector("q", q)
    if q.size == 0 or q.size % dim:
        raise InputError(f"q must have {dim} n values ({rows} per contact), got {q.size}")
    n = q.size // dim
    if sp.issparse(M):
        if M.dtype.kind in "bc":
            raise InputError(f"M must be real numbers, got a sparse matrix of {M.dtype}")
        M = sp.csr_matrix(M, dtype=float)
        data = M.data
    else:
        M = real_array("M", M)
        data = M
    if M.shape != (dim * n, dim * n):
        raise InputError(f"M must be {dim * n}x{dim * n} (q has {dim * n} values), got shape {M.shape}")
    if not np.all(np.isfinite(data)):
        raise InputError("M must be finite")
    mu = as_vector("mu", mu, nonnegative=True)
    if mu.size == 1:
        mu = np.full(n, mu[0])
    elif mu.size != n:
        raise InputError(f"mu must have 1 or {n} values (one per contact), got {mu.size}")
    return M, q, mu


def friction_prepared(M, q, mu, tol, solver, options, check, equilibrate):
    """A friction-contact problem ready for its backends: ``(P, mu, tol)`` with ``P`` holding ``M``,
    ``q`` (checked by ``check``) and their equilibrated ``Ms``, ``qs``, ``scale`` (``equilibrate``);
    ``tol`` checked, and options refused without a named ``solver``."""
    M, q, mu = check(M, q, mu)
    tol = float(tol)
    if not tol > 0:
        raise InputError(f"tol must be > 0, got {tol}")
    if solver is None and options:
        raise InputError(f"options {sorted(options)} need a named solver (solver=None picks one)")
    Ms, qs, scale = equilibrate(M, q, mu.size)
    return SimpleNamespace(M=M, q=q, Ms=Ms, qs=qs, scale=scale), mu, tol
