"""Chunks of a study on the cores of this machine: the calling process and worker processes.

The scenario 2 maxima search is numpy work on small matrices, which holds the GIL most
of the time: threads do not share it out, processes do. Workers are started by
``spawn`` (no fork of a process whose numba or BLAS threads are running); each imports
frictionwrench and loads the compiled kernels from the disk cache, which takes a second
or two; they ignore Ctrl-C (:func:`ctrl_c_for_the_caller`). The calling process does not
wait for them: it computes chunks itself from the front of the list while the workers take
chunks from the back (two per worker at a time, so a worker never waits for this process to
hand out the next); when it has run out, it computes the chunks still queued for the
workers (a chunk's result does not depend on who computes it) and waits for the ones they
run, so a run is never much slower than a serial one. On Ctrl-C (or any error) the caller
stops them (``terminate``) and the interrupt reaches it as usual. While they run, every
process solves its box LCPs on one thread (the cores are taken).
"""

import contextlib
import multiprocessing
import numbers
import os
import signal
import threading
import time

from ..errors import InputError, WorkerLost
from ..solvers.kernels import set_threads


def available_cores():
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not on Linux
        return os.cpu_count() or 1


def check_workers(workers):
    """``workers``: None (every core, :func:`available_cores`) or an integer >= 1."""
    if workers is None:
        return available_cores()
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1:
        raise InputError(f"workers must be None (every core) or an integer >= 1, got {workers!r}")
    return int(workers)


#: serial time of the chunks left after the first, below which no worker is started (s): a worker
#: takes a second or two to start
POOL_SECONDS = 5.0

#: seconds a worker process takes to start (spawn, imports, the kernels from the disk cache): the
#: time estimates of the command line add it once where workers start
WORKER_START = 2.0


class Results(list):
    """The results of :func:`map_chunks`, with the number of ``processes`` that computed them."""

    processes = 1


def worker_start():
    """Initializer of a study's worker process: one kernel thread (the processes share the cores)."""
    set_threads(1)


@contextlib.contextmanager
def ctrl_c_for_the_caller():
    """Start worker processes inside: they ignore Ctrl-C from their first instruction, so a
    terminal's Ctrl-C (sent to every process of the group) reaches only the caller, which stops
    them. An ignored signal stays ignored across ``exec`` and Python keeps it so; the caller
    ignores it for the moment of the start only (in the main thread, the only one that can)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _wait(result, pids):
    """The value of a worker's ``result``; :class:`~frictionwrench.errors.WorkerLost` where a worker
    process has ended meanwhile (``multiprocessing.Pool`` would wait for its task forever)."""
    while not result.ready():
        result.wait(0.5)
        if not result.ready() and not pids <= {p.pid for p in multiprocessing.active_children()}:
            raise WorkerLost("a worker process of the sweep ended before returning its chunk (killed, or out of "
                             "memory?); run again, with fewer --workers")
    return result.get()


class _Collected:
    """The results of :func:`map_chunks` as they arrive, each recorded once."""

    def __init__(self, n, done):
        self.out, self.have, self.done = Results([None] * n), [False] * n, done

    def __call__(self, i, result):
        if not self.have[i]:
            self.out[i], self.have[i] = result, True
            if self.done is not None:
                self.done(i)

    def complete(self):
        return all(self.have)


def map_chunks(fn, items, workers, done=None):
    """``[fn(item) for item in items]`` on this process and ``workers - 1`` worker processes
    (see the module docstring). The workers are started only where the items after the first
    (computed here, timed) would take :data:`POOL_SECONDS` or more serially;
    ``done(i)`` is called once per item as its result arrives.
    ``fn`` and the items must be picklable (a module-level function, plain data)."""
    items = list(items)
    record = _Collected(len(items), done)
    if not items:
        return record.out
    helpers = max(0, min(workers - 1, len(items) - 2))   # this process keeps one item at least
    t0 = time.perf_counter()
    first = fn(items[0])
    if not helpers or (len(items) - 1) * (time.perf_counter() - t0) < POOL_SECONDS:
        record(0, first)
        for i in range(1, len(items)):
            record(i, fn(items[i]))
        return record.out
    others = {p.pid for p in multiprocessing.active_children()}
    pool, previous = None, set_threads(1)
    try:
        with ctrl_c_for_the_caller():       # before the first report: a Ctrl-C seen after it is not lost
            pool = multiprocessing.get_context("spawn").Pool(helpers, initializer=worker_start)
        workers_pids = {p.pid for p in multiprocessing.active_children()} - others
        record(0, first)
        _share(pool, fn, items, helpers, record, workers_pids)
        pool.close()
    finally:
        set_threads(previous)
        if pool is not None:
            pool.terminate()
            pool.join()
    record.out.processes = helpers + 1
    return record.out


def _share(pool, fn, items, helpers, record, workers_pids):
    """Items 1 and on: this process from the front, the ``helpers`` workers of ``pool`` from the back."""
    front, back = 1, len(items)             # this process takes items[front], the workers items[back - 1]
    held = {}                               # item -> AsyncResult of a worker
    while not record.complete():
        while len(held) < 2 * helpers and back > front + 1:     # one queued behind each running
            back -= 1
            held[back] = pool.apply_async(fn, (items[back],))
        for i in [i for i, r in held.items() if r.ready()]:
            record(i, held.pop(i).get())
        if front < back:
            record(front, fn(items[front]))
            front += 1
        else:   # the rest is held by workers: wait for the ones they run, compute the queued ones here
            order = sorted(held)[::-1]              # submission order (from the back)
            for i in order[helpers:]:
                if not held[i].ready():
                    record(i, fn(items[i]))
            for i in order:
                if not record.have[i]:
                    record(i, _wait(held[i], workers_pids))
            held.clear()
