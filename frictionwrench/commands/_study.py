"""Options and guards of large studies (``sweep``, ``optimize``): Dask, chunks, samples, time estimates."""

import contextlib
import sys
import time

from ..errors import InputError
from ._common import wrote
from ..studies.pool import available_cores

#: default largest estimated run time (s) started without ``--yes``
MAX_TIME = 3600.0


def positive_int(text):
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def non_negative_int(text):
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r}")
    return value


def add_scheduler_options(p, workers="worker processes of --scheduler local (default: every core)"):
    """``--scheduler``, ``--workers`` (help text ``workers``), ``--yes``, ``--max-time``."""
    p.add_argument("--scheduler", help="run on Dask: 'local' (a local cluster of worker processes) or the "
                                       "address of a running scheduler (tcp://host:8786)")
    p.add_argument("--workers", type=positive_int, help=workers)
    p.add_argument("--yes", action="store_true", help="start even if the estimated time exceeds --max-time")
    p.add_argument("--max-time", type=float, default=MAX_TIME,
                   help=f"largest estimated run time (s) started without --yes (default {MAX_TIME:.0f})")


CHUNKED = "a chunked sweep (--chunk-size, --samples or a .parquet --out)"


def check_workers(args, what=CHUNKED):
    """Refuse ``--workers`` without ``--scheduler`` for a run (``what``) whose workers are Dask's."""
    if args.scheduler is None and args.workers is not None:
        raise InputError(f"--workers {args.workers} of {what} needs --scheduler local: its workers are Dask's "
                         f"(without --scheduler it runs in this process)")


@contextlib.contextmanager
def client_for(args, what=CHUNKED):
    """A Dask client for ``--scheduler`` (None without it) and its number of workers; ``what`` names
    the run in the error of a ``--workers`` without ``--scheduler`` (:func:`check_workers`)."""
    check_workers(args, what)
    if args.scheduler is None:
        yield None, 1
        return
    from ..studies.distributed import dask_client

    with dask_client(args.scheduler, args.workers) as client:
        yield client, max(1, len(client.scheduler_info()["workers"]))


def duration(seconds):
    """``seconds`` as ``12 s``, ``3.4 min`` or ``2.1 h``."""
    if seconds < 10:
        return f"{seconds:.2g} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def guard(args, what, estimate, stream=None):
    """Print ``what`` and the estimated time on stderr; refuse beyond ``--max-time`` without ``--yes``."""
    stream = stream or sys.stderr
    stream.write(f"{what}: estimated {duration(estimate)}\n")
    stream.flush()
    if not args.max_time > 0:
        raise InputError(f"--max-time must be > 0 s, got {args.max_time}")
    if estimate > args.max_time and not args.yes:
        raise InputError(f"{what} is estimated at {duration(estimate)}, beyond --max-time {args.max_time:.0f} s: "
                         "pass --yes to start it, or use fewer configurations or more workers")


class StudyProgress:
    """``progress(done, chunks, computed, left)`` -> ``label: chunks 3/40, 120 configurations/s, 5.2 min left``."""

    def __init__(self, label, stream=None, every=0.5):
        self.label, self.stream, self.every = label, stream or sys.stderr, every
        self.t0 = time.perf_counter()
        self.last = -1.0

    def __call__(self, done, chunks, computed, left):
        now = time.perf_counter() - self.t0
        if now - self.last < self.every and done < chunks:
            return
        self.last = now
        rate = computed / now if now > 0 else 0.0
        eta = duration(left / rate) if rate > 0 else "?"
        self.stream.write(f"\r{self.label}: chunks {done}/{chunks}, {rate:.0f} configurations/s, {eta} left ")
        if done >= chunks:
            self.stream.write("\n")
        self.stream.flush()


def add_study_options(p):
    """The options of a chunked ``sweep``: Dask, chunks, samples, guards."""
    add_scheduler_options(p, workers="worker processes of the sweep, or of --scheduler local (default: every core)")
    p.add_argument("--chunk-size", type=positive_int, help="configurations per chunk (default: 256 in "
                                                            "scenario 2, 16384 otherwise)")
    p.add_argument("--samples", type=positive_int, help="sample this many configurations in the joint range "
                                                         "instead of the grid")
    p.add_argument("--sampler", choices=("sobol", "halton", "random"), help="sampler of --samples (default sobol)")
    p.add_argument("--seed", type=non_negative_int, help="seed of --samples (default 0)")


def is_study(args):
    """Whether a ``sweep`` runs chunked (Dask, samples, chunks or Parquet output) rather than in one piece."""
    return (args.scheduler is not None or args.chunk_size is not None or str(args.out).lower().endswith(".parquet")
            or any(v is not None for v in (args.samples, args.sampler, args.seed)))


def _source(args, problem, grid):
    from ..studies.sampling import problem_source

    if args.samples is None and (args.sampler is not None or args.seed is not None):
        raise InputError("--sampler and --seed need --samples")
    return problem_source(problem, grid_deg=grid, samples=args.samples, sampler=args.sampler or "sobol",
                          seed=0 if args.seed is None else args.seed)


def _estimate(args, problem, source, workers, chunk_size, reused=0):
    """The guard of a chunked sweep whose finished chunks hold ``reused`` configurations already."""
    from ..studies.estimate import pilot
    from ..studies.pool import WORKER_START

    cost = pilot(problem, args.scenario, source=source)
    chunks = -(-len(source) // chunk_size)
    left = len(source) - reused
    what = f"sweep of {len(source)} configurations in {chunks} chunk(s) on {workers} worker(s)"
    if reused:
        what += f", {left} of them left to compute"
    guard(args, what, cost.seconds(left, chunk_size, workers, WORKER_START if args.scheduler == "local" else 0.0))


def guard_plain(args, problem, grid):
    """The guard of an in-process sweep, chunked as :func:`~frictionwrench.sweep` chunks it (its scenario 2
    chunks on ``--workers`` processes where the work repays their start, as ``map_chunks`` decides)."""
    from ..studies.distributed import is_exact
    from ..studies.estimate import pilot
    from ..studies.sampling import GridSource
    from ..studies.sweep import chunk_step
    from ..studies.pool import POOL_SECONDS, WORKER_START, check_workers

    source = GridSource(problem.grid_deg if grid is None else grid, problem.task.snake.n_joints)
    n = len(source)
    workers = check_workers(args.workers)
    step = chunk_step(n, is_exact(problem, args.scenario), workers)
    cost = pilot(problem, args.scenario, source=source)
    serial = cost.seconds(n, step)
    chunks = -(-n // step)
    processes = min(workers, max(1, chunks - 1)) if serial * (chunks - 1) / chunks >= POOL_SECONDS else 1
    guard(args, f"sweep of {n} configurations in {chunks} chunk(s) on {processes} process(es)",
          cost.seconds(n, step, processes, WORKER_START))


def run_study(args, problem, grid, progress=None):
    """``frictionwrench sweep`` in chunks (:func:`~frictionwrench.studies.distributed.study`)."""
    from ..studies.distributed import default_chunk_size, reusable_configurations, study

    source = _source(args, problem, grid)
    chunk_size = args.chunk_size or default_chunk_size(problem, args.scenario)
    reused = reusable_configurations(problem, args.scenario, source, chunk_size, args.out)
    if args.scheduler is None or args.scheduler == "local":   # the workers are known before starting
        _estimate(args, problem, source, args.workers or available_cores() if args.scheduler else 1, chunk_size, reused)
    with client_for(args) as (client, workers):
        if args.scheduler not in (None, "local"):
            _estimate(args, problem, source, workers, chunk_size, reused)
        if progress is None and not args.no_progress:
            progress = StudyProgress(f"sweep {problem.name} scenario {args.scenario}")
        result = study(problem, args.scenario, source=source, out=args.out, scheduler=args.scheduler,
                       client=client, chunk_size=chunk_size, progress=progress)
    wrote(*written(result.out))
    if args.json:
        return result.summary()
    return (f"{problem.name}, scenario {args.scenario}: {result.configurations} configurations in "
            f"{result.chunks} chunks ({result.chunks_reused} reused) in {result.seconds:.1f} s on "
            f"{result.scheduler}")


def written(out):
    """The files a study with output ``out`` wrote: the table, and beside a CSV its JSON."""
    from ..io.tables import csv_metadata_path

    return (out,) if out.suffix.lower() == ".parquet" else (out, csv_metadata_path(out))
