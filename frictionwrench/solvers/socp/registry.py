"""Registry of cone-program backends and the one entry point :func:`solve_socp`.

The shape of the box-LCP registry (:mod:`frictionwrench.solvers.registry`): each backend satisfies
:class:`frictionwrench.solvers.backend.Backend` (its ``solve`` takes a :class:`._layout.Layout` and
returns a :class:`~frictionwrench.solvers.backend.BackendOutput`), is built by its module's ``make``
and imported only when asked for. qpsolvers is not among them: its problems have linear constraints
only, none of its backends is given a second-order cone through its API.

Whether an answer is solved is decided here, never by the backend: the answer is moved onto its sets
(box rows clipped, balls scaled into themselves) and is solved where its largest row-wise relative
residual (:mod:`.residual`) is within the acceptance tolerance, whatever the backend's own status
(kept in ``extras["backend_status"]``); non-finite answers are never solved.
"""

import time
from dataclasses import replace

import numpy as np

from ..backend import BackendOutput
from .._inputs import check_options, positive_number
from ..registry import Entry, load_backend
from ..tolerances import Tolerance
from ._layout import layout
from .exact import check
from .friction import MAX_STEPS, cone_check, solve_with_cones
from .residual import block_states
from .result import SOCPResult

BACKENDS = {
    "exact": Entry("frictionwrench.solvers.socp.exact", "numba"),
    "clarabel": Entry("frictionwrench.solvers.socp.clarabel_", "clarabel", "solvers"),
    "cvxpy-clarabel": Entry("frictionwrench.solvers.socp.cvxpy_", "cvxpy", "solvers", {"method": "CLARABEL"}),
    "cvxpy-scs": Entry("frictionwrench.solvers.socp.cvxpy_", "cvxpy", "solvers", {"method": "SCS"}),
}

#: ``tol``: the default of the backend's own ``tol``; ``accept``: the largest relative residual of a
#: solved answer (round-off level for ``exact``, 1e-6 for the interior-point and first-order ones).
#: Clarabel at 1e-10 leaves a relative residual near 1e-6 in most of the tests' programs, at 1e-12
#: below 1e-6 in 9 of 10; SCS at 1e-9 below 2e-8 in all (tests/test_socp_backends.py)
TOLERANCES = {
    "exact": Tolerance(tol=1e-12, accept=1e-10),
    "clarabel": Tolerance(tol=1e-12, accept=1e-6),
    "cvxpy-clarabel": Tolerance(tol=1e-12, accept=1e-6),
    "cvxpy-scs": Tolerance(tol=1e-9, accept=1e-6),
}
DEFAULT = Tolerance(accept=1e-6)

_loaded = {}

INACCURATE = "inaccurate: relative residual above tolerance"
NOT_FINITE = "non-finite result"


def available_socp_solvers():
    """Names of the cone-program backends whose packages import on this machine."""
    names = []
    for name in BACKENDS:
        try:
            load_backend(name, BACKENDS, _loaded)
        except ImportError:
            continue
        names.append(name)
    return names


def solve_socp(D, c, lo, hi, blocks=(), semi_axes=None, solver="exact", *, cones=None, cone_steps=MAX_STEPS,
               accept_tol=None, **options):
    """Solve the cone program of docs/socp.md (one problem or a batch).

    ``minimize 0.5 lam^T D lam + c^T lam`` over box rows ``lo_i <= lam_i <= hi_i`` and ellipsoid
    blocks ``|| S_k^-1 lam_k || <= 1`` (``S_k = diag(s_k)``): maximal dissipation with the limit sets of
    MODEL.md "Ground friction", ``-w_k`` in the normal cone of the ellipsoid at ``lam_k``, ``w = D lam + c``.

    Parameters
    ----------
    D : array_like, (n, n), (N, n, n) or (M, n, n) with M dividing N (consecutive blocks of N / M
        problems share a matrix); symmetric positive semidefinite, singular allowed.
    c : array_like, (n,) or (N, n)
    lo, hi : array_like, scalar, (n,) or (G, n) with G dividing N
        Bounds of the box rows (0, finite or infinite); ignored at the rows of blocks.
    blocks : sequence of sequences of int
        The rows of each ellipsoid block: 2 or 3 consecutive rows (``coulomb``: ``f_t, f_n``;
        ``limit-surface``: ``f_t, f_n, m``).
    semi_axes : array_like, (m,) or (G', m) with G' dividing N
        The semi-axes of the blocks' rows in block order (N, N m): 0 fixes a row at 0 (no friction
        along it: ``mu_long = 0`` is the paper's wheel), inf frees it.
    solver : str
        A name from :func:`available_socp_solvers`.
    cones : (normal, tangent, mu), optional
        Coulomb friction at some box-row pairs as well (the object's contacts, the conventions of
        :mod:`frictionwrench.solvers.mixed`): a fixed point on their normal forces, one cone program
        of ``solver`` per step (:mod:`.friction`), at most ``cone_steps``; the pairs are judged by the
        2-D Coulomb residual, their states in ``extras["cone_states"]``.
    accept_tol : float, optional
        Largest relative residual of a solved answer; default per backend (``TOLERANCES``).
    **options
        Backend options (``tol``, ``max_iter``...), see the backend's ``options``.

    Returns
    -------
    SOCPResult
        ``status`` is ``"solved"`` only where the answer's relative residual (each box row and each
        ball against its own terms) is within ``accept_tol``.
    """
    L = layout(D, c, lo, hi, blocks, semi_axes)
    if cones is None:
        return solve_layout(L, solver, accept_tol, **options)
    batch = replace(L, single=False)
    accept = TOLERANCES.get(solver, DEFAULT).accept if accept_tol is None else positive_number("accept_tol",
                                                                                             accept_tol)
    res, steps, done = solve_with_cones(batch, cones, lambda sub: solve_layout(sub, solver, accept_tol, **options),
                                        cone_steps)
    res = cone_check(batch, res, cones, steps, done, accept)
    return _single(res) if L.single else res


def solve_layout(L, solver="exact", accept_tol=None, **options):
    """:func:`solve_socp` on a checked :class:`._layout.Layout`."""
    backend = load_backend(solver, BACKENDS, _loaded)
    tols = TOLERANCES.get(solver, DEFAULT)
    opts = check_options(solver, backend.options, options)
    if opts.get("tol") is None and "tol" in backend.options:
        opts["tol"] = tols.tol
    accept = tols.accept if accept_tol is None else positive_number("accept_tol", accept_tol)
    N, n = L.c.shape
    t0 = time.perf_counter()
    out = backend.solve(L, **opts)
    if backend.capabilities.self_checked:
        lam, (w, active, rel), rowq = out.lam, out.check, out.info.pop("row_residuals")
        nu = out.info.pop("nu")
    else:
        lam = L.onto_sets(out.lam)
        w, rel, rowq = check(L, lam)
        active = np.zeros((N, n), dtype=np.int8)
        lo, hi = L.per_problem(L.lo), L.per_problem(L.hi)
        box = L.per_problem(L.scale) == 0
        active[box & (lam <= lo)], active[box & (lam >= hi)] = -1, 1
        nu = np.full((N, len(L.blocks)), np.nan)
    code, messages = _judged(out, lam, rel, accept, backend.capabilities.self_checked)
    state = block_states(L, lam, w)
    info = dict(out.info, solve_time=time.perf_counter() - t0)
    if not backend.capabilities.self_checked:
        info["backend_status"] = np.asarray(out.messages)[out.code]
    result = SOCPResult(lam, w, active, state, nu, rel, rowq, code.astype(np.int8), messages, solver, info)
    return _single(result) if L.single else result


def _judged(out, lam, rel, accept, own):
    """Codes and messages of answers judged by their residual ``rel``: solved where finite and within
    ``accept``, whatever the backend said (``own``: the exact kernel's statuses stand, its failures
    have no answer); else the backend's reason where it gave one, or INACCURATE / NOT_FINITE."""
    code = np.asarray(out.code).astype(np.int16)
    messages = tuple(out.messages)
    finite = np.all(np.isfinite(lam), axis=1)
    good = finite & (rel <= accept)
    if not own:
        code[good] = 0
    for bad, text in ((~finite, NOT_FINITE), (~good, INACCURATE)):
        hit = (code == 0) & bad
        if hit.any():
            messages += (text,) if text not in messages else ()
            code[hit] = messages.index(text)
    return code, messages


def _single(r):
    """The result of a batch of one as the result of one problem."""
    extras = {k: (v[0] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == 1 else v) for k, v in r.extras.items()}
    return SOCPResult(r.lam[0], r.w[0], r.active[0], r.state[0], r.nu[0], float(r.residual[0]), r.row_residuals[0],
                      int(r.code[0]), r.messages, r.solver, extras)


def judge(L, lam, status, name="external"):
    """frictionwrench's check of answers ``lam`` (N, n) found elsewhere (``status`` one string per
    problem) to the layout ``L``: an :class:`SOCPResult` (accepted with the default tolerance)."""
    out = BackendOutput.from_strings(lam, status)
    lam = L.onto_sets(out.lam)
    w, rel, rowq = check(L, lam)
    code, messages = _judged(out, lam, rel, DEFAULT.accept, False)
    N = lam.shape[0]
    return SOCPResult(lam, w, np.zeros(lam.shape, np.int8), block_states(L, lam, w), np.full((N, len(L.blocks)), np.nan),
                      rel, rowq, code.astype(np.int8), messages, name, {})
