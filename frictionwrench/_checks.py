"""Argument validation shared by the public constructors (errors name the argument)."""

import numpy as np

from .errors import InputError


def real_array(name, value):
    """``value`` as a float ndarray; booleans, strings, complex numbers (which numpy would turn into
    0/1, parse, or cut to their real part) and ragged nested lists raise an error naming ``name``."""
    def brief():  # (only on error: the repr of a large array is slow)
        text = repr(value)
        return text if len(text) <= 60 else text[:57] + "..."

    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise InputError(f"{name} must be a rectangular array of real numbers, got {brief()} ({exc})") from None
    if raw.dtype.kind in "bUSc":
        what = {"b": "booleans", "U": "strings", "S": "strings", "c": "complex numbers"}[raw.dtype.kind]
        raise InputError(f"{name} must be real numbers, got {what}: {brief()}")
    try:
        return raw.astype(float, copy=False)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be real numbers, got {brief()}") from None


def as_vector(name, value, length=None, *, positive=False, nonnegative=False):
    """Return ``value`` as a finite float vector, or raise an error naming ``name``."""
    arr = np.atleast_1d(real_array(name, value))
    if arr.ndim != 1:
        raise InputError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if length is not None and arr.size != length:
        raise InputError(f"{name} must have {length} values, got {arr.size}: {arr.tolist()}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {arr.tolist()}")
    if positive and np.any(arr <= 0):
        raise InputError(f"{name} must be > 0, got {arr.tolist()}")
    if nonnegative and np.any(arr < 0):
        raise InputError(f"{name} must be >= 0, got {arr.tolist()}")
    return arr


def as_scalar(name, value, *, positive=False, nonnegative=False):
    """Return ``value`` as a finite float, or raise an error naming ``name``."""
    arr = as_vector(name, value, 1, positive=positive, nonnegative=nonnegative)
    return float(arr[0])


def per_link(name, value, n_links, **kw):
    """Broadcast one value to all links, or check a list of ``n_links`` values."""
    arr = as_vector(name, value, **kw)
    if arr.size == 1:
        return np.full(n_links, arr[0])
    if arr.size != n_links:
        raise InputError(f"{name} must have 1 or {n_links} values (one per link), got {arr.size}")
    return arr


def link_index(name, value, n_links):
    """Check a 0-based link index."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer link index, got {value!r}")
    if not 0 <= value < n_links:
        raise InputError(f"{name}={value} is not a link: allowed 0..{n_links - 1} (0-based)")
    return int(value)
