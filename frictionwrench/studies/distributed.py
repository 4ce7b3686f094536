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
from ..io.output import run_metadata, versions
from ..io.tables import write_csv, write_parquet
from ..model.task import check_scenario
from ._pool import available_cores
from .sampling import GridSource
from .sweep import column_unit, sweep

#: default configurations per chunk: scenario 2 (sampled maxima, ~60 configurations/s) and exact
CHUNK_SIZE = {"sampled": 256, "exact": 16384}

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


def default_chunk_size(problem, scenario, mu=None):
    """:data:`CHUNK_SIZE` for the maxima method the scenario uses."""
    task = problem.task if mu is None else problem.task.with_(mu=mu)
    system = ContactSystem.assemble(task, task.snake.configuration(np.zeros(task.snake.n_joints)),
                                    check_scenario(scenario))
    return CHUNK_SIZE["exact" if choose_method(system) == "eigen" else "sampled"]


def chunk_ranges(n, chunk_size):
    """``[(start, stop), ..]`` of the chunks of ``n`` configurations."""
    return [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]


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
    mu = float(problem.task.mu if mu is None else mu)
    key = inputs_key(study_inputs(problem, check_scenario(scenario), mu, source, chunk_size))
    n = len(source)
    return sum(min(chunk_size, n - i * chunk_size) for i in ChunkStore(out, key).finished() if i * chunk_size < n)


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
            yield client
        return
    if workers is not None:
        raise InputError(f"workers={workers} applies to scheduler='local' only; the cluster at {scheduler!r} "
                         "has the workers started with `dask worker`")
    if not isinstance(scheduler, str) or not scheduler:
        raise InputError(f"scheduler must be 'local' or an address such as 'tcp://host:8786', got {scheduler!r}")
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler!r} (give 'local' or the address "
                         f"printed by `dask scheduler`, e.g. tcp://host:8786): {exc}") from None
    with client:
        yield client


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
    scenario = check_scenario(scenario)
    mu = float(problem.task.mu if mu is None else mu)
    source = GridSource(problem.grid_deg, problem.task.snake.n_joints) if source is None else source
    if source.n_joints != problem.task.snake.n_joints:
        raise InputError(f"the source has {source.n_joints} joints, the problem {problem.task.snake.n_joints}")
    _check_count("chunk_size", chunk_size)
    chunk_size = int(chunk_size or default_chunk_size(problem, scenario, mu))
    if out is not None and Path(out).suffix.lower() not in (".parquet", ".csv"):
        raise InputError(f"out must end in .parquet or .csv, got {str(out)!r}")
    n = len(source)
    ranges = chunk_ranges(n, chunk_size)
    inputs = study_inputs(problem, scenario, mu, source, chunk_size)
    key = inputs_key(inputs)
    store = None if out is None else ChunkStore(out, key)
    reused = set() if store is None else store.finished() & set(range(len(ranges)))
    todo = [(i, r) for i, r in enumerate(ranges) if i not in reused]
    kept = {}
    label = "in-process" if client is None and scheduler is None else None

    def run(chunks):
        done, computed, left = len(reused), 0, sum(b - a for _, (a, b) in todo)
        for index, columns in chunks:
            if store is None:
                kept[index] = columns
            else:
                store.save(index, columns)
            done += 1
            a, b = ranges[index]
            computed, left = computed + b - a, left - (b - a)
            if progress is not None:
                progress(done, len(ranges), computed, left)

    if client is not None:
        label = scheduler_label(client, scheduler)
        run(_on_dask(client, key, problem, scenario, mu, source, todo, inputs["code_sha256"]))
    elif scheduler is not None:
        with dask_client(scheduler, workers) as c:
            label = scheduler_label(c, scheduler)
            run(_on_dask(c, key, problem, scenario, mu, source, todo, inputs["code_sha256"]))
    else:
        run(_serial(problem, scenario, mu, source, todo))
    options = {"scenario": scenario, "mu": mu, "configurations": n, "source": source.spec(),
               "chunk_size": chunk_size, "chunks": len(ranges), "inputs_sha256": key}
    meta = run_metadata(problem, options, time.perf_counter() - t0)
    meta["versions"].update({k: v for k, v in versions_of("dask", "distributed", "pyarrow").items() if v})
    columns = None
    if store is None:
        parts = [kept[i] for i in range(len(ranges))]
        columns = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    else:
        chunks = (store.load(i) for i in range(len(ranges)))
        first = store.load(0)
        meta["columns"] = {name: column_unit(name) for name in first}
        if Path(out).suffix.lower() == ".parquet":
            write_parquet(out, chunks, meta)
        else:
            write_csv(out, chunks, meta)
        store.remove()
        store.remove_others()
    return StudyResult(None if out is None else Path(out), n, len(ranges), len(reused),
                       time.perf_counter() - t0, label, columns, meta)


def scheduler_label(client, scheduler=None):
    """``local:N`` (N workers), the scheduler's address, or ``client:ADDRESS``."""
    if scheduler == "local":
        return f"local:{len(client.scheduler_info()['workers'])}"
    return scheduler or f"client:{client.scheduler.address}"


def versions_of(*names):
    """Installed versions of ``names`` (None if absent)."""
    from importlib import metadata

    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def pilot_rate(problem, scenario, *, mu=None, source=None, budget=0.5, largest=256):
    """Configurations per second of one process, timed on a short pilot chunk of ``source``.

    One configuration is computed first (compilation, caches), then ``4, 8, ..`` evenly
    spread configurations until a run lasts ``budget`` s or has ``largest`` of them.
    """
    source = GridSource(problem.grid_deg, problem.task.snake.n_joints) if source is None else source
    n = len(source)
    sweep(problem, scenario, mu=mu, configurations=source.at([0]))
    m = 4
    while True:
        idx = np.unique(np.linspace(0, n - 1, min(m, n)).astype(np.int64))
        configurations = source.at(idx)     # not timed: reaching spread indices is not a chunk's cost
        t = time.perf_counter()
        sweep(problem, scenario, mu=mu, configurations=configurations)
        t = time.perf_counter() - t
        if t >= budget or len(idx) >= min(largest, n):
            return len(idx) / max(t, 1e-9)
        m *= 2
