"""Helpers shared by the per-instance backends: walking a grouped batch, sparse patterns."""

import contextlib
import ctypes
import os
import sys

import numpy as np
import scipy.sparse as sp


def problems(D, c, lo, hi):
    """Yield ``(k, D_k, c_k, lo_k, hi_k, new_D, new_bounds)`` over a batch whose ``D``
    (M, n, n) and bounds (M', n) are shared by consecutive blocks of N / M problems;
    ``new_D`` / ``new_bounds`` say whether they differ from the previous problem's."""
    N = c.shape[0]
    gd, gb = N // D.shape[0], N // lo.shape[0]
    for k in range(N):
        yield k, D[k // gd], c[k], lo[k // gb], hi[k // gb], k % gd == 0, k % gb == 0


def triu_pattern(n):
    """Row and column indices of the full upper triangle of an (n, n) matrix in CSC order."""
    cols = np.repeat(np.arange(n), np.arange(1, n + 1))
    rows = np.concatenate([np.arange(j + 1) for j in range(n)])
    return rows, cols


def triu_csc(Dk):
    """The upper triangle of ``Dk`` as CSC with every entry stored (zeros included), so
    that later matrices can replace its values in place."""
    n = Dk.shape[0]
    rows, cols = triu_pattern(n)
    indptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])
    return sp.csc_matrix((Dk[rows, cols], rows, indptr), shape=(n, n))


def triu_values(Dk):
    """Values of :func:`triu_csc` for a new matrix of the same size."""
    rows, cols = triu_pattern(Dk.shape[0])
    return Dk[rows, cols]


def bound_rows(lo_k, hi_k):
    """Finite bounds as ``A x <= b``: rows ``x_i <= hi_i`` then ``-x_i <= -lo_i``.

    Returns ``(key, A (csc), b)``; ``key`` identifies which bounds are finite.
    """
    up, low = np.flatnonzero(np.isfinite(hi_k)), np.flatnonzero(np.isfinite(lo_k))
    n = lo_k.size
    eye = sp.eye(n, format="csr")
    A = sp.vstack([eye[up], -eye[low]], format="csc") if up.size + low.size else sp.csc_matrix((0, n))
    return (tuple(up), tuple(low)), A, np.concatenate([hi_k[up], -lo_k[low]])

_libc = ctypes.CDLL(None)


@contextlib.contextmanager
def quiet_stdout():
    """Silence ``sys.stdout`` and file descriptor 1 (libraries that print although asked
    not to: OSQP 1.1 prints "Polishing not needed" with ``verbose=False``)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):  # OSQP prints via Python
            yield
    finally:
        _libc.fflush(None)  # what C buffered goes to /dev/null, not to the restored stdout
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
