"""The figure worker of :func:`~.reproduce.reproduce`: one spawned process that draws the figures
and writes the tables beside the steps, and the compiled kernels of a first (cold) run, shared out
between it and the main process so that each is compiled once (:func:`kernels_ahead`)."""

import atexit
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ..solvers import jit
from .pool import ctrl_c_for_the_caller, worker_start


def _load_plotting():
    """Import what the figures need (the worker's third task, after the kernels', during the sweeps)."""
    from ..plotting import continuation, figures, object_friction  # noqa: F401
    from ..plotting.canvas import require_matplotlib

    require_matplotlib()


#: the kernels the figure worker compiles in a first (cold) run (declared with ``njit(example=...)``,
#: :func:`~frictionwrench.solvers.jit.ahead`): the exact ``Omega_max``'s (:mod:`~frictionwrench.metrics.
#: linear_max`) and the branch and bound's trust-region kernels, about as long to compile as the
#: kernels this process compiles meanwhile (:func:`_compile_here`)
WORKER_KERNELS = ("max_linear", "sphere_multiplier", "dual_bound")
#: Lemke's kernel, which the figure worker's sweep of step "object friction" runs
LEMKE_KERNEL = "_solve_lcp_range"


def _declare_kernels():
    """Import the modules that declare :data:`WORKER_KERNELS` and :data:`LEMKE_KERNEL`."""
    from ..metrics import linear_max, quadratic  # noqa: F401
    from ..solvers import mixed  # noqa: F401


def _mixed_solve():
    """One mixed box-and-cone solve, compiled (rows: normal 0, tangent 1, wheel 2): compiles or loads
    Lemke's kernel (step "object friction")."""
    from ..solvers import compiled
    from ..solvers.mixed import solve_mixed

    D = np.array([[[2.0, 0.5, 0.1], [0.5, 1.5, 0.2], [0.1, 0.2, 1.0]]])
    compiled(solve_mixed, D, np.array([[-1.0, 0.3, 0.2]]), np.array([[0.0, -np.inf, -0.5]]),
             np.array([[np.inf, np.inf, 0.5]]), np.array([0]), np.array([1]), np.array([0.2]))


def _kernels_there():
    """The figure worker's first task: compile each kernel of :data:`WORKER_KERNELS` that the disk
    cache lacks. What it holds is not loaded (the worker never calls these kernels itself), and
    nothing is done without a disk cache (a compiled kernel would stay in the worker)."""
    _declare_kernels()
    jit.compile_ahead(WORKER_KERNELS)


def _lemke_there():
    """The figure worker's second task: load Lemke's kernel for the worker's own sweep of step
    "object friction" where the disk cache holds it (a process's first kernel load takes about 0.4 s
    more: better now, while the main process runs the sweeps, than then), or compile it where there
    is no disk cache. In a first (cold) run the main process compiles it (:func:`_compile_here`)."""
    _declare_kernels()
    if not jit.missing(LEMKE_KERNEL):
        _mixed_solve()


def _compile_here():
    """The kernels this process compiles (or loads) while the worker compiles its own
    (:func:`_kernels_there`): the box-LCP kernel and Lemke's (:func:`_mixed_solve`), both used here
    later in any case."""
    from ..solvers import compiled, solve_box_lcp

    compiled(solve_box_lcp, np.eye(3) * 2.0, np.array([-1.0, 0.5, 0.2]), np.zeros(3), np.ones(3))
    _mixed_solve()


def kernels_ahead(ctx):
    """Once per run with a figure worker, before the first step that needs the kernels: compile (or
    load) this process's kernels (:func:`_compile_here`), then, where the worker compiles its own (a
    first, cold run: they are not in the disk cache yet), wait for them, so that this process loads
    them rather than compile them a second time. A failed, lost or stuck worker only means this
    process compiles them itself. Without a worker: nothing (each kernel is compiled where needed)."""
    task, ctx.kernels = ctx.kernels, None
    if task is None:
        return
    _compile_here()
    _declare_kernels()
    if any(jit.missing(name) for name in WORKER_KERNELS):
        try:
            task.result(timeout=AHEAD_TIMEOUT)
        except Exception:  # noqa: BLE001 -- only a head start: compile them here
            pass


#: longest wait (s) for the kernels the figure worker compiles (each takes seconds); then this
#: process compiles them itself
AHEAD_TIMEOUT = 300.0


def _initializer():
    """Initializer of the figure worker: a study's worker (:func:`worker_start`) whose exit skips the
    interpreter's teardown of matplotlib and numba (tenths of a second that ``reproduce`` would wait
    for): it exits when ``reproduce`` is done with it, every result sent and every file renamed. Its
    exit code is then 0; a task's error reaches ``reproduce`` through the task's Future."""
    worker_start()
    atexit.register(_exit_now)


def _exit_now():
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def start_figure_worker():
    """One spawned worker process (figures, tables, a sweep of the object-friction step: everything
    :meth:`.reproduce.Context.submit` sends) and the Future of its first task, or (None, None) where processes
    cannot be made here; that task compiles the kernels of a cold run that this
    process does not (:func:`_kernels_there`), the next ones load Lemke's kernel (:func:`_lemke_there`)
    and the plotting modules."""
    try:
        pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_initializer)
        with ctrl_c_for_the_caller():       # the process starts with the first task
            kernels = pool.submit(_kernels_there)
            pool.submit(_lemke_there)
            pool.submit(_load_plotting)
    except (OSError, NotImplementedError):   # no semaphores or processes in this environment
        return None, None
    return pool, kernels
