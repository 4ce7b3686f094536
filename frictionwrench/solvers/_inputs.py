"""Checks of the arguments of ``solve_box_lcp`` / ``solve_lcp``: errors name the argument,
the value and what is allowed."""

import numbers

import numpy as np

from ..errors import InputError


def _brief(value):
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def real_array(name, value):
    """``value`` as a float array: numbers only (no strings, booleans, ragged lists or
    complex values with an imaginary part)."""
    if isinstance(value, (str, bytes)):
        raise InputError(f"{name} must be an array of real numbers, got the string {_brief(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nested lists
        raise InputError(f"{name} must be a rectangular array of real numbers, got {_brief(value)} ({exc})") from None
    if arr.dtype.kind == "c":
        if np.any(arr.imag != 0):
            raise InputError(f"{name} must be real, got complex values {_brief(value)}")
        arr = arr.real
    if arr.dtype.kind == "O":
        try:
            arr = arr.astype(float)
        except (ValueError, TypeError):
            raise InputError(f"{name} must be an array of real numbers, got {_brief(value)}") from None
    if arr.dtype.kind not in "iuf":
        raise InputError(f"{name} must be an array of real numbers, got {_brief(value)} (dtype {arr.dtype})")
    return arr.astype(float, copy=False)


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
