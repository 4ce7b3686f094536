"""Chunks of a study on the cores of this machine: a pool of worker processes.

The scenario 2 maxima search is numpy work on small matrices, which holds the GIL most
of the time: threads do not share it out, processes do. Workers are started by
``spawn`` (no fork of a process whose numba or BLAS threads are running); each imports
frictionwrench and loads the compiled kernels from the disk cache. They ignore Ctrl-C:
the parent stops them (``terminate``) and the interrupt reaches the caller as usual.
"""

import multiprocessing
import os
import signal

from ..errors import InputError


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
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be None (every core) or an integer >= 1, got {workers!r}")
    return workers


def _quiet():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def map_chunks(fn, items, workers, done=None):
    """``[fn(item) for item in items]`` in order, on ``workers`` processes when there is more
    than one item and one worker (else here); ``done(i)`` is called as item ``i`` finishes
    (in completion order). ``fn`` and the items must be picklable (module-level functions)."""
    items = list(items)
    if workers <= 1 or len(items) <= 1:
        out = []
        for i, item in enumerate(items):
            out.append(fn(item))
            if done is not None:
                done(i)
        return out
    out = [None] * len(items)
    pool = multiprocessing.get_context("spawn").Pool(min(workers, len(items)), initializer=_quiet)
    try:
        for i, result in pool.imap_unordered(_indexed, [(fn, i, item) for i, item in enumerate(items)]):
            out[i] = result
            if done is not None:
                done(i)
        pool.close()
    finally:
        pool.terminate()
        pool.join()
    return out


def _indexed(job):
    fn, i, item = job
    return i, fn(item)
