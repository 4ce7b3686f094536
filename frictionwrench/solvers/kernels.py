"""How a batch reaches the compiled kernels (:mod:`._kernel`, :mod:`.lemke`, and those of other
packages through :meth:`Dispatch.call_range`): interpreted, compiled, or compiled on threads.

The budgets below are a :class:`Budgets`, and what a process has done so far (interpreted work,
kernel versions run compiled) a :class:`Dispatch`; every call goes through the current one
(:func:`current`: the process's :data:`DEFAULT`, or one given to :func:`using`, as tests do).

* The first work of a process runs the kernel's own source in the interpreter
  (:mod:`._interpreted`): no compilation, about 0.05 ms per problem at ``n = 3``
  (``benchmarks/results/kernel_paths.md``). A batch is
  interpreted while the process's interpreted work, counted as ``N (n + 2)^2`` per batch, stays
  within ``Budgets.interpreted`` (about 0.1 s of interpretation, the time a warm start takes to
  load one compiled version from the disk cache; a cold one compiles for seconds) and the
  compiled version is neither loaded nor in the disk cache (:func:`.jit.cached`: a warm start
  loads it at once): a single ``solve`` never compiles, a loop of small batches compiles once
  its interpretation would cost more than loading. Lemke's batches
  (:meth:`Dispatch.call_range`, :meth:`Dispatch.call`) share the budget, ``N (p + 2)^2`` for ``p`` rows, about the same time per unit;
  a kernel outside the solvers (the exact ``Omega_max``'s) has one of its own.
* Otherwise the compiled kernel, in one of two versions (:mod:`._kernel`): the generic one,
  compiled once for every ``n``, or the one compiled for that ``n <= UNROLL_N`` (1.1x to 1.5x
  faster per problem, but each ``n`` compiles for about 5 s). Rent or buy: a batch takes the version
  for its ``n`` when that is compiled in this process or in the disk cache, or once the process's
  generic work at that ``n`` (counted like the interpreted work, ``N (n + 2)^2`` per batch,
  about proportional to the extra time the generic version takes) would exceed
  ``Budgets.unroll_after``, the work whose extra time equals the compile time; else the generic one.
  A whole ``reproduce`` stays generic (its 4-joint sweep: 10^4 configurations times the box LCPs
  per configuration of ``benchmarks/results/one_metric.md``, under 1e7 at ``n = 5``, where
  ``Budgets.unroll_after`` means 8e7 problems); a sustained workload at one
  ``n`` pays at most about twice the best choice in hindsight.
* Compiled, a batch runs the kernel without refinement and singular steps, and the problems that
  need them (a singular or ill-conditioned free block: none in ``reproduce``) again in the
  complete kernel, compiled at the first such problem (:meth:`Dispatch.solve_batch`).
* Either runs serially below ``Budgets.parallel_min`` problems, above it in chunks of
  ``Budgets.chunk`` problems shared by :meth:`Dispatch.threads` threads (the calling one included, each taking the
  next chunk when done, so a thread the machine does not schedule costs nothing): the kernel
  releases the GIL. One compiled version serves both (numba's ``prange`` needs a second one).
  Lemke's LCP kernel and the exact ``Omega_max``'s run likewise (:meth:`Dispatch.call_range`), the latter in
  chunks of its own size, threaded from two chunks on.

Every path gives the same bits: the chunks are independent (each refactors what it needs,
the same factors), the interpreter runs the same operations in the same order, and the two
compiled versions differ only in how ``n`` is known (tests/test_kernel_paths.py).
"""

import itertools
import threading
from contextlib import contextmanager
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np

from . import _interpreted, _kernel
from .jit import cached

#: problems per chunk of a threaded batch (also the exact SOCP kernel's, :mod:`.socp`)
CHUNK = 1024


@dataclass
class Budgets:
    """When a batch runs interpreted, compiled for its ``n``, or on threads (see the module)."""

    interpreted: float = 40_000  #: interpreted work per process, in units of N (n + 2)^2 (n = 3: 1600 problems)
    #: generic compiled work at one n per process, in units of N (n + 2)^2 (n = 5: 8e7 problems), beyond
    #: which the version for that n is compiled: the generic one's extra 1.0-1.8 ns per unit then adds up
    #: to the 5 s of compiling it (break-even 2.6e9-5.2e9 units, ``benchmarks/results/kernel_paths.md``)
    unroll_after: float = 4e9
    chunk: int = CHUNK            #: problems per chunk of a threaded batch
    parallel_min: int = 8192      #: smallest batch solved on threads
    threads: object = None        #: threads of a large batch; None: ``NUMBA_NUM_THREADS``


#: per thread: whether the kernels run compiled only (set within :func:`compiled`)
_compiling = threading.local()


class Dispatch:
    """The budgets of a process and what it has done so far: its interpreted work (shared by the
    solvers' kernels, or a kernel's own), the kernel versions it has run compiled, which of them
    the disk cache held, and the generic box-LCP kernel's work per ``n``.

    ``cached(kernel, args)`` says whether the disk cache holds a kernel version (default
    :func:`.jit.cached`; a test passes ``lambda *a: False`` for a cold start). With ``record``, each
    compiled run is appended to ``runs`` as ``(version, start, stop)`` and each interpreted one's
    kernel name to ``interpreted_runs``.
    """

    def __init__(self, budgets=None, cached=cached, record=False):
        self.budgets = Budgets() if budgets is None else budgets
        self.cached = cached
        self.record = record
        self.interpreted_work = 0
        self.own_work = {}      # kernel version -> interpreted work, for kernels with a budget of their own
        self.compiled = set()   # the kernel versions called compiled
        self.on_disk = {}       # whether a kernel version was in the disk cache when first called
        self.generic_work = {}  # n -> work of the generic box-LCP kernel compiled at that n
        self.runs, self.interpreted_runs = [], []

    def threads(self):
        """Threads of a large batch: the budget's, else ``NUMBA_NUM_THREADS`` (default: the cores)."""
        return self.budgets.threads or max(1, int(numba.config.NUMBA_NUM_THREADS))

    def _interpret(self, key, work, kernel, args, own=False):
        """Whether the call ``kernel(*args)`` of ``work`` units runs interpreted (and counts it, in the
        solvers' shared budget or, with ``own``, in the kernel's own)."""
        spent = self.own_work.get(key, 0) if own else self.interpreted_work
        if key in self.compiled or spent + work > self.budgets.interpreted or getattr(_compiling, "on", False):
            return False
        if self._in_cache(key, kernel, args):  # loading it costs less than interpreting the budget
            return False
        if own:
            self.own_work[key] = spent + work
        else:
            self.interpreted_work += work
        return True

    def _run_interpreted(self, kernel, *args):
        if self.record:
            self.interpreted_runs.append(kernel.py_func.__name__)
        return _interpreted.run(kernel, *args)

    def _unrolled(self, key, work, kernel, args):
        """Whether the call ``kernel(*args)`` of ``work`` units, ``key = ("_solve_range", n)``, takes
        the version compiled for ``n`` rather than the generic one (rent or buy: the generic one
        until its work at ``n`` would exceed ``unroll_after``, unless the other is at hand)."""
        n = key[1]
        return (key in self.compiled or self.generic_work.get(n, 0) + work > self.budgets.unroll_after
                or self._in_cache(key, kernel, args))

    def _in_cache(self, key, kernel, args):
        """Whether kernel version ``key`` was in the disk cache when first asked (asked once)."""
        if key not in self.on_disk:
            self.on_disk[key] = self.cached(kernel, args)
        return self.on_disk[key]

    def _range(self, kernel, key, head, start, stop, tail):
        if self.record:
            self.runs.append((key, start, stop))
        kernel(*head, start, stop, *tail)

    def _run(self, kernel, key, N, head, tail, chunk=None, parallel_min=None):
        """``kernel(*head, start, stop, *tail)`` over ``0:N``: serially below ``parallel_min`` problems,
        else in chunks of ``chunk`` on threads (None: the budgets')."""
        chunk = self.budgets.chunk if chunk is None else chunk
        parallel_min = self.budgets.parallel_min if parallel_min is None else parallel_min
        count = (N + chunk - 1) // chunk
        workers = min(self.threads(), count) if N >= parallel_min else 1
        if workers <= 1:
            self._range(kernel, key, head, 0, N, tail)
            self.compiled.add(key)
            return
        self._blocks(key, count, lambda b: self._range(kernel, key, head, b * chunk, min(N, (b + 1) * chunk), tail),
                     workers)

    def _blocks(self, key, count, block, workers):
        """``block(0) .. block(count - 1)`` on ``workers`` threads, the calling one included, each taking
        the next block when done (so a thread the machine does not schedule costs nothing); the first
        block runs alone where kernel version ``key`` has not run yet, so that it compiles (or loads) once."""
        blocks = itertools.count()

        def work():  # the next block until none is left (next() of a count is atomic under the GIL)
            while (b := next(blocks)) < count:
                block(b)

        if key not in self.compiled:
            block(next(blocks))
            self.compiled.add(key)
        with ThreadPoolExecutor(workers - 1) as pool:
            others = [pool.submit(work) for _ in range(workers - 1)]
            work()
            for f in others:
                f.result()

    def call(self, kernel, work, *args):
        """``kernel(*args)`` for a compiled function: interpreted (:mod:`._interpreted`) while the
        interpreted work plus ``work`` stays within the budget and the compiled ``kernel`` has not
        run yet, else compiled."""
        key = (kernel.py_func.__name__, 0)
        if self._interpret(key, work, kernel, args):
            return self._run_interpreted(kernel, *args)
        out = kernel(*args)
        self.compiled.add(key)
        return out

    def call_range(self, kernel, work, N, head, tail, chunk=None, parallel_min=None, own_budget=False):
        """``kernel(*head, start, stop, *tail)`` over the ``N`` problems of a batch (a kernel that
        releases the GIL and writes them into its outputs ``tail``): interpreted as :meth:`call`, or
        compiled, serially or, from ``parallel_min`` problems on, in chunks of ``chunk`` on threads.
        The solvers' kernels share one interpreted budget; ``own_budget``: a kernel of its own (its
        compile time is its own, whatever the solvers spent: the exact ``Omega_max``'s,
        :mod:`frictionwrench.metrics.linear_max`)."""
        key = (kernel.py_func.__name__, 0)
        if self._interpret(key, work, kernel, (*head, 0, N, *tail), own_budget):
            self._run_interpreted(kernel, *head, 0, N, *tail)
        else:
            self._run(kernel, key, N, head, tail, chunk, parallel_min)

    def solve_batch(self, D, c, lo, hi, tol, ftol, max_iter):
        """Solve N box LCPs and check them (:func:`._kernel._solve_range`). ``c`` is (N, n); ``D``
        is (M, n, n) and ``lo``, ``hi`` (M', n), where M and M' divide N: consecutive blocks of
        N / M problems share one ``D`` (likewise bounds). Compiled, the problems that need the
        complete kernel (``COMPLETE``) are solved again in it (:meth:`_complete`).

        Returns ``(x, w, active, residual, relative residual, forward error, status (int8),
        iterations (int32))``.
        """
        N, n = c.shape
        x, w, residual, rel, ferr = _float_outputs(N, n, 2, 3)
        active = np.empty((N, n), dtype=np.int8)
        status, iters = np.empty(N, dtype=np.int8), np.empty(N, dtype=np.int32)
        out = (x, w, active, residual, rel, ferr, status, iters)
        dscale = np.zeros(D.shape[0])  # (for the types of the call)
        head = (D, c, lo, hi, dscale, tol, ftol, max_iter)
        work = N * (n + 2) ** 2
        kernel = _kernel._solve_range
        key, unroll = ("_solve_range", n), (0,) * n
        if n > _kernel.UNROLL_N or not self._unrolled(key, work, kernel, (*head, 0, N, *out, unroll, None)):
            key, unroll = ("_solve_range", 0), ()
        if self._interpret(key, work, kernel, (*head, 0, N, *out, unroll, None)):
            dscale[:] = self._run_interpreted(_kernel._matrix_scales, D)
            self._run_interpreted(kernel, *head, 0, N, *out, (), True)
        else:
            dscale[:] = _kernel._matrix_scales(D)
            if not unroll:
                self.generic_work[n] = self.generic_work.get(n, 0) + work
            self._run(kernel, key, N, head, (*out, unroll, None))
            again = np.flatnonzero(status == _kernel.COMPLETE)
            if again.size:
                self._complete(again, head, out)
        return out

    def _complete(self, rows, head, out):
        """Solve the problems ``rows`` of a batch again with the kernel compiled complete (refinement and
        singular steps), compiled at the first problem that needs it, and write their results into
        ``out``: each problem with its own ``D`` and bounds, which gives the same bits (the factors a
        problem uses are those of its own matrix, however the batch is grouped)."""
        D, c, lo, hi, dscale, tol, ftol, max_iter = head
        gd, gb = c.shape[0] // D.shape[0], c.shape[0] // lo.shape[0]
        part = (np.ascontiguousarray(D[rows // gd]), np.ascontiguousarray(c[rows]), np.ascontiguousarray(lo[rows // gb]),
                np.ascontiguousarray(hi[rows // gb]), np.ascontiguousarray(dscale[rows // gd]), tol, ftol, max_iter)
        sub = tuple(np.ascontiguousarray(a[rows]) for a in out)
        self._run(_kernel._solve_range, ("_solve_range_complete", 0), rows.size, part, (*sub, (), True))
        for a, b in zip(out, sub):
            a[rows] = b

    def check_batch(self, D, c, lo, hi, x):
        """``w``, active bounds, natural-map residual and row-wise relative residual of given
        solutions ``x`` (N, n) (:func:`._kernel._check_range`), with the grouping of
        :meth:`solve_batch`: frictionwrench's own check of any backend."""
        N, n = c.shape
        w, residual, rel = _float_outputs(N, n, 1, 2)
        out = (w, np.empty((N, n), dtype=np.int8), residual, rel)
        self.call_range(_kernel._check_range, N * (n + 2) ** 2, N, (D, c, lo, hi), (x, *out))
        return out


#: the process's dispatch
DEFAULT = Dispatch()
_current = DEFAULT


def current():
    """The dispatch every kernel call goes through: :data:`DEFAULT`, or the one of :func:`using`."""
    return _current


@contextmanager
def using(dispatch):
    """Run the kernel calls of the block (every thread's) through ``dispatch``, e.g. one with budgets
    of a test's own; the previous one afterwards."""
    global _current
    previous, _current = _current, dispatch
    try:
        yield dispatch
    finally:
        _current = previous


def set_threads(count):
    """Use ``count`` threads per large batch (None: ``NUMBA_NUM_THREADS`` again); returns the
    previous setting. For processes that share the cores already (the studies' workers)."""
    budgets = current().budgets
    previous, budgets.threads = budgets.threads, count
    return previous


def compiled(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` with every kernel it reaches compiled (or loaded from the disk cache),
    none interpreted: for a process that prepares the kernels of later work, which every process
    then loads from the cache (``reproduce`` does so for the kernels of its later steps).
    Only the calling thread's calls are affected."""
    before = getattr(_compiling, "on", False)
    _compiling.on = True
    try:
        return fn(*args, **kwargs)
    finally:
        _compiling.on = before


def call(kernel, work, *args):
    """:meth:`Dispatch.call` of the current dispatch."""
    return current().call(kernel, work, *args)


def call_range(kernel, work, N, head, tail, chunk=None, parallel_min=None, own_budget=False):
    """:meth:`Dispatch.call_range` of the current dispatch."""
    current().call_range(kernel, work, N, head, tail, chunk, parallel_min, own_budget)


def solve_batch(D, c, lo, hi, tol, ftol, max_iter):
    """:meth:`Dispatch.solve_batch` of the current dispatch."""
    return current().solve_batch(D, c, lo, hi, tol, ftol, max_iter)


def check_batch(D, c, lo, hi, x):
    """:meth:`Dispatch.check_batch` of the current dispatch."""
    return current().check_batch(D, c, lo, hi, x)


def _float_outputs(N, n, k, v):
    """``k`` arrays (N, n) and ``v`` (N,), contiguous views of one allocation: above 4 MB numpy
    asks the kernel for huge pages, so a large batch costs a few page faults instead of
    thousands (about 25 ns per problem at n = 3)."""
    buf = np.empty(N * (k * n + v))
    rest = buf[k * N * n:]
    return ([buf[i * N * n: (i + 1) * N * n].reshape(N, n) for i in range(k)]
            + [rest[i * N: (i + 1) * N] for i in range(v)])
