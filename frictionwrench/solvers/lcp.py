"""``solve_lcp``: the standard LCP ``w = M z + q, z >= 0, w >= 0, z^T w = 0``.

* ``lemke`` (default): any square ``M`` (Lemke's method, :mod:`.lemke`; Lemke-Howson
  for the LCP of a bimatrix game, ``extras["lemke_howson"]`` says where); failure
  (secondary ray, iteration limit) is reported, never a bad ``z``.
* ``enumerate``: any ``M``, small ``n`` (every complementary pattern).
* ``exact`` and the QP backends with symmetric positive semidefinite ``M``: the
  LCP is then exactly the optimality condition of ``min 0.5 z^T M z + q^T z, z >= 0``,
  the box LCP with ``lo = 0, hi = inf``.
* The QP backends with nonsymmetric monotone ``M`` (``M + M^T`` PSD): the convex QP
  ``min z^T (M z + q)  s.t.  z >= 0, M z + q >= 0`` (Cottle, Pang and Stone 2009,
  section 3.1), whose minimum is 0 exactly at the LCP's solutions when it has one.
  Replacing ``M`` by its symmetric part would not do: that is a different LCP.
"""

import time

import numpy as np

from ..errors import InputError
from ._inputs import as_batch, check_options, positive_number
from .kernels import check_batch
from .backend import BackendOutput
from .forward import forward_error
from .registry import _load, accepted, options_for, wrap_result
from .tolerances import tolerance


def _symmetric(M):
    return np.allclose(M, np.swapaxes(M, 1, 2), rtol=0.0, atol=1e-12 * max(np.abs(M).max(), 1e-300))


def _psd(S):
    return np.linalg.eigvalsh(S).min() >= -1e-12 * max(np.abs(S).max(), 1e-300)


def _monotone(solver, backend, M, q, options, tols):
    """The monotone LCPs ``(M, q)`` through the convex QP of the module docstring, one problem at a
    time: ``(z, code, messages)``."""
    opts = options_for(solver, backend, options)
    if options.get("tol") is None and tols.lcp is not None and "tol" in backend.options:
        opts["tol"] = tols.lcp
    N = q.shape[0]
    g = N // M.shape[0]
    z = np.empty((N, q.shape[1]))
    status = np.empty(N, dtype=object)
    for k in range(N):
        Mk = M[k // g]
        z[k], status[k] = backend.solve_qp(Mk + Mk.T, q[k], -Mk, q[k], **opts)
    out = BackendOutput.from_strings(z, status)
    return out.lam, out.code, out.messages


def solve_lcp(M, q, solver="lemke", accept_tol=None, **options):
    """Solve ``w = M z + q, z >= 0, w >= 0, z^T w = 0`` (one problem or a batch).

    Parameters
    ----------
    M : array_like, (p, p), (N, p, p) or (G, p, p) with G dividing N (shared by
        consecutive blocks of N / G problems)
    q : array_like, (p,) or (N, p)
    solver : str
        ``"lemke"`` (any M), ``"enumerate"``, ``"exact"`` (symmetric PSD M) or a QP
        backend of :func:`frictionwrench.available_solvers` (monotone M).
    accept_tol : float, optional
        Largest row-wise relative residual of a solved answer (default per backend).
    **options
        Backend options (``tol``, ``max_iter``, ...).

    Returns
    -------
    BoxLCPResult
        ``lam`` is ``z``, ``w = M z + q``; ``residual`` is ``max |z - max(0, z - w)|``;
        solved as in :func:`frictionwrench.solve_box_lcp` (row-wise residual and forward error).
    """
    M, q2, lo, hi, single = as_batch(M, q, 0.0, np.inf, names=("M", "q", "lo", "hi"))
    backend = _load(solver)
    caps = backend.capabilities
    tols = tolerance(solver)
    accept = tols.accept if accept_tol is None else positive_number("accept_tol", accept_tol)
    N, p = q2.shape
    if caps.max_n is not None and p > caps.max_n:
        raise InputError(f"solver {solver!r} handles n <= {caps.max_n} rows, got n = {p}; use solver='lemke'")
    t0 = time.perf_counter()
    messages, info, ferr = ("solved",), {}, None
    if caps.pivoting:
        opts = {k: v for k, v in check_options(solver, backend.options, options).items() if v is not None}
        z, code, messages, info = backend.solve_lcp(M, q2, **opts)
    elif not caps.symmetric_only or (_symmetric(M) and _psd(M)):
        opts = options_for(solver, backend, options)
        out = backend.solve(M, q2, lo, hi, **({"ftol": tols.forward} if caps.self_checked else {}), **opts)
        z, code, messages, info = out.lam, out.code, out.messages, out.info
        if out.check is not None:
            ferr = out.check[4]
    elif not caps.monotone_lcp:
        raise InputError(f"solver {solver!r} solves LCPs with symmetric positive semidefinite M only "
                         f"(a box QP); use solver='lemke' for this M")
    elif not _psd(M + np.swapaxes(M, 1, 2)):
        raise InputError(f"solver {solver!r} solves monotone LCPs only (M + M^T positive semidefinite); "
                         f"use solver='lemke' for this M")
    else:
        z, code, messages = _monotone(solver, backend, M, q2, options, tols)
    z = np.clip(np.asarray(z, dtype=float), 0.0, np.inf)
    w, active, residual, rel = check_batch(M, q2, lo, hi, np.ascontiguousarray(z))
    own = ferr is None  # (a self-checked backend's kernel judged its forward error itself)
    if own:
        ferr = forward_error(M, q2, z, w, lo, hi, rel, N // M.shape[0], N)
    code = accepted(np.asarray(code).astype(np.int16), rel, accept, ferr if own else None, tols.forward, z)
    if caps.pivoting:  # no answer from a failed pivoting method
        z[code != 0] = np.nan
    info["solve_time"] = time.perf_counter() - t0
    info["forward_error"] = ferr
    return wrap_result(z, w, active, residual, rel, code, messages, solver, info, single)
