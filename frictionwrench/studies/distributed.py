"""Large studies: a sweep split into chunks of configurations, in process or on a Dask cluster.

A study runs :func:`~frictionwrench.sweep` on chunks ``[i * chunk_size, (i + 1) *
chunk_size)`` of a configuration source (:mod:`~frictionwrench.studies.sampling`),
each chunk generated from its index range where it is computed. A configuration's
numbers do not depend on the chunk it is computed in (the maxima are per
configuration; tested for chunk sizes 1 .. all), so any scheduler and chunk size give
the same table.

* ``scheduler=None``: the chunks run one after the other in this process (no Dask).
* ``scheduler="local"``: a :class:`distributed.LocalCluster` of ``workers`` processes
  with one thread each (numba and BLAS limited to one thread too).
* ``scheduler="tcp://host:8786"``: an existing cluster (``dask scheduler`` /
  ``dask worker``); a :class:`distributed.Client` may be passed as ``client``.

On Dask, a chunk whose worker dies is recomputed on another (Dask reschedules the
tasks of a lost worker), so a dead worker costs its chunk only. With ``out``, every
finished chunk is saved at once (:class:`~frictionwrench.io.chunks.ChunkStore`, keyed
by the hash of the inputs) and the table is written when all are done (Parquet or
CSV, :mod:`~frictionwrench.io.tables`): a rerun after a kill recomputes only the
missing chunks.
"""

import contextlib
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..contact import ContactSystem
from ..errors import InputError
from ..metrics import choose_method
from ..io.chunks import ChunkStore, code_sha256, inputs_key
from ..io.output import output_lock, run_metadata, versions
from ..io.tables import csv_metadata_path, write_csv, write_parquet
from ..model.ground import ground_json
from ..model.task import check_scenario
from .pool import available_cores
from .sampling import GridSource
from .sweep import column_names, column_unit, sweep

#: default configurations per chunk: searched maxima (scenario 2, the costly ones) and exact
CHUNK_SIZE = {"searched": 256, "exact": 16384}

#: environment of local Dask workers: one thread for numba, BLAS and OpenMP
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}

#: seconds to wait for a Dask scheduler at an address
CONNECT_TIMEOUT = 10

#: chunks submitted to Dask at a time, per worker (memory flat in the number of chunks)
IN_FLIGHT = 4


@dataclass
class StudyResult:
    """What a study did: ``out`` (path or None), sizes, reuse, wall time (s) and the scheduler.

    ``columns`` holds the table (name -> (K,) array) when the study had no ``out``.
    """

    out: object
    configurations: int
    chunks: int
    chunks_reused: int
    seconds: float
    scheduler: str
    columns: dict = field(default=None, repr=False)
    metadata: dict = field(default=None, repr=False)

    def summary(self):
        """The JSON summary of ``frictionwrench sweep --json``."""
        return {"out": None if self.out is None else str(self.out), "configurations": self.configurations,
                "chunks": self.chunks, "chunks_reused": self.chunks_reused, "seconds": self.seconds,
                "scheduler": self.scheduler}


def compute_chunk(problem, scenario, mu, source, start, stop, code=None):
    """The sweep columns (name -> float array) of configurations ``start .. stop - 1`` of ``source``.

    ``code``: the :func:`~frictionwrench.io.chunks.code_sha256` the study was keyed with; a
    worker running other code (another machine's install) refuses the chunk.
    """
    if code is not None and code != code_sha256():
        raise InputError(f"this worker runs other frictionwrench code (source SHA-256 {code_sha256()[:16]}.., "
                         f"the study's {code[:16]}..): install the same version on every Dask worker")
    result = sweep(problem, scenario, mu=mu, configurations=source.configurations(start, stop))
    return {name: np.asarray(col, dtype=float) for name, col in result.columns().items()}


def is_exact(problem, scenario, mu=None):
    """Whether the scenario's maxima are exact eigenvalues (one batch), not searched (in chunks)."""
    task = problem.task if mu is None else problem.task.with_(mu=mu)
    system = ContactSystem.assemble(task, task.snake.configuration(np.zeros(task.snake.n_joints)),
                                    check_scenario(scenario))
    return choose_method(system) == "eigen"


def default_chunk_size(problem, scenario, mu=None):
    """:data:`CHUNK_SIZE` for the maxima method the scenario uses."""
    return CHUNK_SIZE["exact" if is_exact(problem, scenario, mu) else "searched"]


class chunk_ranges:  # noqa: N801 (a sequence, used like the list it stands for)
    """The ``(start, stop)`` of each chunk of ``n`` configurations, as a sequence computed on demand
    (a billion configurations make millions of chunks)."""

    def __init__(self, n, chunk_size):
        self.n, self.size = int(n), int(chunk_size)

    def __len__(self):
        return -(-self.n // self.size)

    def __getitem__(self, i):
        if not 0 <= i < len(self):
            raise IndexError(i)
        return i * self.size, min((i + 1) * self.size, self.n)

    def __iter__(self):
        return (self[i] for i in range(len(self)))


def _check_count(name, value):
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
        raise InputError(f"{name} must be a positive integer, got {value!r}")


def study_inputs(problem, scenario, mu, source, chunk_size):
    """Everything the numbers of a study depend on (hashed into the chunk keys)."""
    source_path = Path(problem.source)
    vers = versions()
    return {"problem_file": source_path.read_text() if source_path.is_file() else None,
            "task": problem.task, "scenario": scenario, "mu": mu, "source": source.spec(),
            "chunk_size": chunk_size,
            "versions": {k: vers.get(k) for k in ("python", "frictionwrench", "numpy", "scipy", "numba")},
            "code_sha256": code_sha256()}


def reusable_configurations(problem, scenario, source, chunk_size, out, mu=None):
    """How many configurations of ``source`` a :func:`study` with these inputs would take from the
    finished chunks of ``out`` (0 without ``out``), for the time estimate of a resumed run."""
    if out is None:
        return 0
    plan = _plan(problem, scenario, mu, source, chunk_size)
    good, _ = ChunkStore(out, plan.key).valid(plan.ranges, plan.names)
    return sum(plan.ranges[i][1] - plan.ranges[i][0] for i in good)


@contextlib.contextmanager
def dask_client(scheduler, workers=None):
    """A :class:`distributed.Client` of a new local cluster (``"local"``) or of the scheduler at an address."""
    try:
        from distributed import Client, LocalCluster
    except ModuleNotFoundError:
        from ..errors import MissingDependency

        raise MissingDependency("--scheduler needs Dask: pip install 'frictionwrench[dask]'") from None
    _check_count("workers", workers)
    if scheduler == "local":
        n = workers or available_cores()
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                          env=WORKER_ENV) as cluster, Client(cluster) as client:
            try:
                yield client
            finally:
                _quiet_teardown(client)
        return
    if workers is not None:
        raise InputError(f"workers={workers} applies to scheduler='local' only; the cluster at {scheduler!r} "
                         "has the workers started with `dask worker`")
    if not isinstance(scheduler, str) or not scheduler:
        raise InputError(f"scheduler must be 'local' or an address such as 'tcp://host:8786', got {scheduler!r}")
    _reachable(scheduler)
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler!r} (give 'local' or the address "
                         f"printed by `dask scheduler`, e.g. tcp://host:8786): {exc}") from None
    with client:
        yield client


def _quiet_teardown(client):
    """Before the local cluster closes, its workers' logs are silenced: a worker whose heartbeat meets
    the closing scheduler logs it as an ERROR with a traceback (dask/distributed#7192), on the
    command line's stderr, after every result is in."""
    try:
        client.run(_silence_logs)
    except Exception:  # noqa: BLE001 -- a worker already gone: nothing left to silence
        pass


def _silence_logs():
    import logging

    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def _reachable(address):
    """Refuse at once a ``tcp://host:port`` where nothing listens (Dask's client would retry for
    :data:`CONNECT_TIMEOUT` s before it says so); other addresses are left to Dask."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    if parts.scheme != "tcp":
        return
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        raise InputError(f"scheduler {address!r}: the port must be a number, as in tcp://host:8786") from None
    if not host or port is None:
        raise InputError(f"scheduler {address!r} needs a host and a port, as in tcp://host:8786")
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address!r} (nothing answers on {host}:{port}: "
                         f"{exc.strerror or exc}); start one with `dask scheduler`, or give --scheduler local") from None


def _serial(problem, scenario, mu, source, todo):
    for index, (a, b) in todo:
        yield index, compute_chunk(problem, scenario, mu, source, a, b)


def _on_dask(client, key, problem, scenario, mu, source, todo, code):
    """The chunks of ``todo`` as Dask tasks, at most :data:`IN_FLIGHT` per worker submitted at a
    time (the scheduler and the finished results then hold a bounded number of chunks)."""
    from distributed import as_completed

    [problem_f] = client.scatter([problem], broadcast=True, hash=False)
    pending = iter(todo)
    futures = {}
    done = as_completed()

    def submit():
        for index, (a, b) in pending:
            future = client.submit(compute_chunk, problem_f, scenario, mu, source, a, b, code, retries=2,
                                   key=f"frictionwrench-chunk-{key[:16]}-{index}")
            futures[future] = index
            done.add(future)
            return

    for _ in range(IN_FLIGHT * max(1, len(client.scheduler_info()["workers"]))):
        submit()
    for future in done:
        index = futures.pop(future)
        yield index, future.result()
        future.release()
        submit()


def study(problem, scenario, *, mu=None, source=None, out=None, scheduler=None, workers=None, chunk_size=None,
          client=None, progress=None):
    """``Psi_max``, ``Omega_max`` of every configuration of ``source``, chunk by chunk (see module doc).

    Parameters
    ----------
    problem : Problem
    scenario : {1, 2, 3}
    mu : float, optional
        Overrides the problem's friction coefficient.
    source : GridSource or SampleSource, optional
        The configurations (default the problem's grid).
    out : path, optional
        ``.parquet`` or ``.csv`` file; without it the table is returned in ``columns``.
    scheduler : {None, "local"} or str
        None: in process; ``"local"``: a local cluster of ``workers`` processes; else a
        Dask scheduler address.
    workers : int, optional
        Worker processes of the local cluster (default the CPU count).
    chunk_size : int, optional
        Configurations per chunk (default :func:`default_chunk_size`).
    client : distributed.Client, optional
        Use this client (``scheduler`` then only names it in the summary).
    progress : callable, optional
        ``progress(chunks_done, chunks, configurations_computed, configurations_left)``
        after each chunk; an exception it raises stops the study (finished chunks stay).

    Returns
    -------
    StudyResult
    """
    t0 = time.perf_counter()
    plan = _plan(problem, scenario, mu, source, chunk_size)
    if out is not None and Path(out).suffix.lower() not in (".parquet", ".csv"):
        raise InputError(f"out must end in .parquet or .csv, got {str(out)!r}")
    if out is None:
        kept = {}
        label = _run_chunks(plan, set(), kept.__setitem__, scheduler, workers, client, progress)
        parts = [kept[i] for i in range(len(plan.ranges))]
        columns = {name: np.concatenate([p[name] for p in parts]) for name in plan.names}
        return StudyResult(None, len(plan.source), len(plan.ranges), 0, time.perf_counter() - t0, label, columns,
                           _metadata(plan, t0))
    companion = () if Path(out).suffix.lower() == ".parquet" else (csv_metadata_path(out),)
    with output_lock(out, *companion):
        store = ChunkStore(out, plan.key)
        reused = store.finished(plan.ranges, plan.names)
        label = _run_chunks(plan, reused, lambda i, cols: store.save(i, *plan.ranges[i], cols), scheduler, workers,
                            client, progress)
        meta = _metadata(plan, t0)
        meta["columns"] = {name: column_unit(name) for name in plan.names}
        chunks = (_stored(store, plan, i) for i in range(len(plan.ranges)))
        (write_parquet if Path(out).suffix.lower() == ".parquet" else write_csv)(out, chunks, meta)
        store.remove()
        store.remove_others()
    return StudyResult(Path(out), len(plan.source), len(plan.ranges), len(reused), time.perf_counter() - t0, label,
                       None, meta)


@dataclass
class _Plan:
    """The inputs of a study as it runs them: its configurations, chunks, expected columns and key."""

    problem: object
    scenario: int
    mu: float
    source: object
    chunk_size: int
    ranges: list
    names: list
    inputs: dict
    key: str

    def todo(self, reused):
        """``(index, (start, stop))`` of the chunks to compute, generated as they are taken."""
        return ((i, self.ranges[i]) for i in range(len(self.ranges)) if i not in reused)


def _plan(problem, scenario, mu, source, chunk_size):
    scenario = check_scenario(scenario)
    mu = float(problem.task.mu if mu is None else mu)
    n_a = problem.task.snake.n_joints
    source = GridSource(problem.grid_deg, n_a) if source is None else source
    if source.n_joints != n_a:
        raise InputError(f"the source has {source.n_joints} joints, the problem {n_a}")
    _check_count("chunk_size", chunk_size)
    chunk_size = int(chunk_size or default_chunk_size(problem, scenario, mu))
    inputs = study_inputs(problem, scenario, mu, source, chunk_size)
    return _Plan(problem, scenario, mu, source, chunk_size, chunk_ranges(len(source), chunk_size),
                 column_names(n_a), inputs, inputs_key(inputs))


def _run_chunks(plan, reused, keep, scheduler, workers, client, progress):
    """Compute the chunks not in ``reused`` in process or on Dask, ``keep(index, columns)`` each as it
    comes (and report ``progress``); returns the scheduler's label."""
    todo = plan.todo(reused)
    done, computed = len(reused), 0
    left = len(plan.source) - sum(plan.ranges[i][1] - plan.ranges[i][0] for i in reused)

    def run(chunks):
        nonlocal done, computed, left
        for index, columns in chunks:
            keep(index, columns)
            a, b = plan.ranges[index]
            done, computed, left = done + 1, computed + b - a, left - (b - a)
            if progress is not None:
                progress(done, len(plan.ranges), computed, left)

    args = (plan.problem, plan.scenario, plan.mu, plan.source, todo)
    if client is not None:
        run(_on_dask(client, plan.key, *args, plan.inputs["code_sha256"]))
        return scheduler_label(client, scheduler)
    if scheduler is not None:
        with dask_client(scheduler, workers) as c:
            run(_on_dask(c, plan.key, *args, plan.inputs["code_sha256"]))
            return scheduler_label(c, scheduler)
    run(_serial(*args))
    return "in-process"


def _stored(store, plan, index):
    """Chunk ``index`` from the store, computed again here if its file no longer reads back whole."""
    columns = store.load(index, *plan.ranges[index], plan.names)
    if columns is None:
        columns = compute_chunk(plan.problem, plan.scenario, plan.mu, plan.source, *plan.ranges[index])
        store.save(index, *plan.ranges[index], columns)
    return columns


def _metadata(plan, t0):
    options = {"scenario": plan.scenario, "mu": plan.mu, "configurations": len(plan.source),
               "source": plan.source.spec(), "chunk_size": plan.chunk_size, "chunks": len(plan.ranges),
               "inputs_sha256": plan.key, "ground": ground_json(plan.problem.task if plan.mu is None else plan.problem.task.with_(mu=plan.mu))}
    meta = run_metadata(plan.problem, options, time.perf_counter() - t0)
    meta["versions"].update({k: v for k, v in versions("dask", "distributed", "pyarrow").items() if v})
    return meta


def scheduler_label(client, scheduler=None):
    """``local:N`` (N workers), the scheduler's address, or ``client:ADDRESS``."""
    if scheduler == "local":
        return f"local:{len(client.scheduler_info()['workers'])}"
    return scheduler or f"client:{client.scheduler.address}"
