"""``exact``: frictionwrench's own cone-program solver, compiled (:mod:`._kernel`).

Supports: any symmetric PSD ``D`` (dependent rows included: ``lam`` of least Jacobi norm on each
pattern, ``w`` unique), box rows, balls of 2 and 3 rows, degenerate blocks; batches sharing ``D``
reuse the factors of their patterns and start from the previous problem's pattern. Runs compiled
(loaded from the disk cache after the first compilation), on threads for large batches. A problem
of a batch whose answer is not accepted is solved again alone (a cold start, none of the batch's
state), so that an answer never depends on its neighbours in the batch; one that still is not is
polished by Newton's method on the pattern its answer points to (:mod:`.polish`, ``path`` POLISHED:
cheap, and enough for the singular ``D`` of the ground studies, where more ground rows than degrees
of freedom hold the snake), and where that fails solved by proximal-point steps (regular problems
for the kernel, ``path`` PROXIMAL) and polished again; every answer is judged by the original
problem's check.
"""

from dataclasses import replace

import numpy as np

from ..kernels import call_range, compiled
from ..backend import BackendOutput, Capabilities
from ._kernel import STATUS_TEXT, _check_range
from ._solve import _solve_range
from .polish import NEAR, polish

#: ``extras["path"]`` of an answer found by the proximal-point steps and by :mod:`.polish` (after the
#: kernel's WARM, COLD, REGULARIZED, FALLBACK)
PROXIMAL, POLISHED = 4, 5
#: the proximal-point method's ``eps`` (relative to each row's ``D_ii``) and largest number of steps
PROX_EPS, PROX_STEPS = 1e-3, 60


#: relative residual of an accepted answer (``TOLERANCES["exact"].accept``), and the most problems
#: of one batch solved again alone
ACCEPT, MAX_RETRIES = 1e-10, 10000


class Exact:
    """The ``exact`` backend (see the module docstring)."""

    capabilities = Capabilities(self_checked=True, equilibrate=False, warm_start=True)
    options = {"tol": None, "max_iter": 12, "rescue": True}

    def __init__(self, name="exact"):
        self.name = name

    def solve(self, L, tol=1e-12, max_iter=12, rescue=True):
        """``rescue``: the problems the kernel leaves go to the proximal-point steps and the polish
        (False: they stay failed, for callers that only need the solved ones)."""
        tail = _kernel_run(L, tol, max_iter, alone=rescue)
        lam, w, active, nu, rel, rowq, ferr, status, iters, path = tail
        unsolved = lambda: np.flatnonzero((status != 0) | ~(rel <= ACCEPT))[:MAX_RETRIES if rescue else 0]  # noqa: E731
        for i in unsolved():          # Newton on the pattern the kernel's answer points to: cheap, mostly enough
            self._polish(L, i, tail)
        bad = unsolved()
        if bad.size:
            _proximal(L, bad, tail, tol, max_iter)
        # the proximal steps' answers, exact to their tolerance, polished (the others were, from the same start)
        for i in np.flatnonzero(path == PROXIMAL):
            self._polish(L, i, tail)
        info = {"iterations": iters, "path": path, "forward_error": ferr, "nu": nu, "row_residuals": rowq}
        return BackendOutput(lam, status, STATUS_TEXT, info, (w, active, rel))

    @staticmethod
    def _polish(L, i, tail):
        """Problem ``i`` polished from its answer so far (:mod:`.polish`); kept where it is accepted and
        better than that answer."""
        lam, w, active, nu, rel, rowq, ferr, status, iters, path = tail
        sub = L.subset(np.array([i]))
        ptr, rows = sub.ball_ptr[0], sub.ball_rows[0]
        which = [j for j in range(ptr.size - 1) if ptr[j + 1] > ptr[j]]
        balls = [rows[ptr[j]:ptr[j + 1]] for j in which]
        for near in NEAR:
            found = polish(sub.D[0], sub.c[0], sub.lo[0], sub.hi[0], sub.scale[0], balls, lam[i], near)
            if found is not None:
                w_i, rel_i, rowq_i = check(sub, found[0][None])
                if rel_i[0] <= ACCEPT:
                    break
        else:
            return
        if status[i] == 0 and not rel_i[0] < rel[i]:
            return
        lam[i], w[i], rel[i], rowq[i], ferr[i], status[i], path[i] = found[0], w_i[0], rel_i[0], rowq_i[0], np.nan, 0, \
            POLISHED
        nu[i] = 0.0
        nu[i, which] = found[1]
        box = sub.scale[0] == 0
        active[i] = np.where(box & (found[0] <= sub.lo[0]), -1, np.where(box & (found[0] >= sub.hi[0]), 1, 0))


def _kernel_run(L, tol, max_iter, alone=True):
    """The compiled kernel on the layout ``L``, then (``alone``) alone on each problem it did not solve: its
    output arrays ``(lam, w, active, nu, rel, rowq, ferr, status, iters, path)``."""
    N, n = L.c.shape
    tail = (np.empty((N, n)), np.empty((N, n)), np.empty((N, n), dtype=np.int8), np.empty((N, len(L.blocks))),
            np.empty(N), np.empty((N, n)), np.empty(N), np.empty(N, dtype=np.int8), np.empty(N, dtype=np.int32),
            np.empty(N, dtype=np.int8))
    head = (L.D, L.c, L.lo, L.hi, L.scale, L.ball_ptr, L.ball_rows, float(tol), int(max_iter))
    compiled(call_range, _solve_range, N * (n + 2) ** 3, N, head, tail)
    status, rel = tail[7], tail[4]
    if N > 1 and alone:
        for i in np.flatnonzero((status != 0) | ~(rel <= ACCEPT))[:MAX_RETRIES]:
            one = [a[i // (N // a.shape[0])][None] for a in (L.D, L.c, L.lo, L.hi, L.scale, L.ball_ptr, L.ball_rows)]
            out = [np.empty((1,) + a.shape[1:], a.dtype) for a in tail]
            compiled(call_range, _solve_range, (n + 2) ** 3, 1, (*one, float(tol), int(max_iter)), tuple(out))
            if out[7][0] == 0 and out[4][0] <= ACCEPT:
                for a, b in zip(tail, out):
                    a[i] = b[0]
    return tail


def _proximal(L, rows, tail, tol, max_iter):
    """The problems ``rows`` not solved by the kernel, by the proximal-point method: ``lam_{k+1}``
    minimizes the objective plus ``eps / 2 ||lam - lam_k||^2`` in the Jacobi metric (``eps`` =
    PROX_EPS of each row's ``D_ii``), a regular problem for the kernel, until the answer is accepted
    by the original problem's check (at most PROX_STEPS steps). A singular ``D`` (dependent rows) is
    then no harder than a regular one: the steps converge linearly at the rate ``eps / (eps +
    sigma)``, ``sigma`` the smallest nonzero curvature, and do not move along the null space."""
    sub = L.subset(rows)
    d = np.maximum(np.diagonal(sub.D, axis1=1, axis2=2), np.finfo(float).tiny)
    eps = PROX_EPS * d
    D_reg = sub.D + eps[:, :, None] * np.eye(sub.n)
    lam = np.nan_to_num(tail[0][rows])
    live = np.arange(rows.size)
    for _ in range(PROX_STEPS):
        part = sub.subset(live)
        out = _kernel_run(replace(part, D=D_reg[live], c=part.c - eps[live] * lam[live]), tol, max_iter)
        if not np.all(np.isfinite(out[0])):
            keep = np.flatnonzero(np.all(np.isfinite(out[0]), axis=1))
            live, part, out = live[keep], part.subset(keep), tuple(a[keep] for a in out)
        if live.size == 0:
            return
        lam[live] = out[0]
        w, rel, rowq = check(part, lam[live])
        done = rel <= ACCEPT
        for k in np.flatnonzero(done):
            j = live[k]
            for a, v in zip(tail, (lam[j], w[k], out[2][k], out[3][k], rel[k], rowq[k], np.nan, 0, out[8][k],
                                   PROXIMAL)):
                a[rows[j]] = v
        live = live[~done]
        if live.size == 0:
            return


def make(name="exact"):
    return Exact(name)


def check(L, lam):
    """``w``, the largest relative residual per problem and each row's (:func:`._kernel.check_one`) of
    answers ``lam`` (N, n) of the layout ``L``: frictionwrench's check of any backend."""
    N, n = L.c.shape
    w, rowq, rel = np.empty((N, n)), np.empty((N, n)), np.empty(N)
    lam = np.ascontiguousarray(lam, dtype=float)
    compiled(call_range, _check_range, N * (n + 2) ** 2, N, (L.D, L.c, L.lo, L.hi, L.scale, L.ball_ptr, L.ball_rows),
             (lam, w, rel, rowq))
    return w, rel, rowq
