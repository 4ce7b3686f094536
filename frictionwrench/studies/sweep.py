"""Configuration sweeps: ``Psi_max`` and ``Omega_max`` over a problem's joint grid (Fig. 2).

For each configuration of the grid (joint angles in deg, base pose zero: the metrics do
not depend on it, docs/model.md section 6) the sweep computes the maxima of
``||lambda||^2`` and ``||a_obj||^2`` over the torque ellipsoid (eqs. 32-34) and the
polar coordinates of the snake's COM (Fig. 2). The contact systems are assembled as
batches (:class:`~frictionwrench.ContactSystem` of many configurations) in chunks of
configurations, and :func:`~frictionwrench.maxima` chooses the method: exact
eigenvalues where ``lambda`` is homogeneous in the torques, else branch and bound with
certified upper bounds (``psi_max_upper``, ``omega_max_upper``; accuracy and cost for 2 to
5 joints: ``benchmarks/maxima_scaling.py``), with no setting per number of joints.
"""

import csv
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..contact import ContactSystem
from ..errors import InputError
from ..io.output import run_metadata
from ..io.grid import grid_configurations
from ..io.tables import check_csv, csv_metadata_path, write_csv
from ..metrics import Maxima, choose_method, maxima
from ..model.ground import ground_json
from ..model.task import check_scenario
from .pool import check_workers, map_chunks

#: the fields of a SweepResult that are its maxima's
_MAXIMA = ("psi_max", "omega_max", "tau_psi_max", "tau_omega_max", "psi_max_upper", "omega_max_upper", "method")

#: largest number of configurations per chunk of the scenario 2 sweep (memory, progress steps)
CHUNK = 1000


@dataclass
class SweepResult:
    """Maxima of every configuration of a grid, in grid order (the first joint slowest).

    ``joints_deg`` (K, n_a) deg; ``com_r`` (K,) m; ``com_angle`` (K,) rad in (-pi, pi]; ``maxima``
    the batch :class:`~frictionwrench.Maxima` of the configurations (``psi_max``, ``omega_max`` (K,)
    W/s, ``tau_psi_max``, ``tau_omega_max`` (K, n_a) N m, their certified upper bounds and the
    method), whose fields the result also has.
    """

    problem: object
    scenario: int
    mu: float
    joints_deg: np.ndarray
    com_r: np.ndarray
    com_angle: np.ndarray
    maxima: Maxima
    settings: dict = field(default_factory=dict)
    run_time: float = 0.0
    chunks: int = 1          #: chunks the configurations were computed in
    processes: int = 1       #: processes that computed them (this one and the workers it started)

    def __len__(self):
        return self.joints_deg.shape[0]

    def __getattr__(self, name):
        if name in _MAXIMA:                  # the fields of the maxima
            return getattr(self.maxima, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def subset(self, keep):
        """The result of the configurations ``keep`` (a boolean or index array over K), in their order."""
        return replace(self, joints_deg=self.joints_deg[keep], com_r=self.com_r[keep], com_angle=self.com_angle[keep],
                       maxima=self.maxima[np.arange(len(self))[keep]])

    def columns(self):
        """The CSV columns, name -> (K,) array, in file order (:func:`column_names`); the unit ends
        each name (:data:`COLUMN_UNITS`), angles in deg as everywhere a user reads them."""
        values = [*self.joints_deg.T, self.com_r, np.degrees(self.com_angle), self.psi_max, self.omega_max,
                  self.psi_max_upper, self.omega_max_upper, *self.tau_psi_max.T, *self.tau_omega_max.T]
        return dict(zip(column_names(self.joints_deg.shape[1]), values))

    def options(self):
        """The options of the run, as recorded in the JSON metadata."""
        contacts = [{"link": c.link + 1, "position": c.position, "side": c.side, "touches": c.touches, "mu": c.mu}
                    for c in self.problem.task.contacts]       # as run (a task changed in Python included)
        return {"scenario": self.scenario, "mu": self.mu, "configurations": len(self),
                "grid_deg": _grid_of(self.joints_deg), "method": self.method, "method_options": self.settings,
                "contacts": contacts, "ground": ground_json(self.problem.task.with_(mu=self.mu))}


def column_names(n_joints):
    """The names of a sweep's columns for a snake of ``n_joints`` joints, in file order."""
    joints = range(1, n_joints + 1)
    return ([f"phi_{i}_deg" for i in joints] + ["com_r_m", "com_angle_deg", "psi_max_W_per_s", "omega_max_W_per_s",
                                                "psi_max_upper_W_per_s", "omega_max_upper_W_per_s"]
            + [f"tau_psi_max_{i}_Nm" for i in joints] + [f"tau_omega_max_{i}_Nm" for i in joints])


def _grid_of(joints_deg):
    """The per-joint values if ``joints_deg`` is a full tensor grid, else None."""
    values = np.unique(joints_deg[:, 0])
    n_a = joints_deg.shape[1]
    if len(joints_deg) == len(values) ** n_a and all(np.array_equal(np.unique(joints_deg[:, i]), values)
                                                     for i in range(n_a)):
        return values
    return None


def sweep(problem, scenario, *, mu=None, grid_deg=None, configurations=None, options=None,
          chunk=CHUNK, progress=None, solver="exact", workers=1):
    """``Psi_max`` and ``Omega_max`` of every configuration of ``problem``'s joint grid.

    Parameters
    ----------
    problem : Problem
        From :func:`~frictionwrench.load_problem`.
    scenario : {1, 2, 3}
    mu : float, optional
        Friction coefficient of the wheels (scenario 2), overrides the problem's.
    grid_deg : array_like, optional
        Values of every joint (deg), instead of the problem's ``[grid]``.
    configurations : array_like (K, n_a), optional
        Explicit joint angles (deg), instead of a grid.
    options : dict, optional
        Options of the method :func:`~frictionwrench.maxima` chooses where it is not exact
        (``"piecewise"``: ``rtol``, ``max_evaluations``); default its defaults.
    progress : callable, optional
        Called as ``progress(done, total)`` after each chunk; an exception it raises
        stops the sweep.
    workers : int or None
        Processes that compute the chunks of a method that is not exact (None: every
        core); the results do not depend on it. Default 1 (here, no worker processes: a
        script that starts them must guard its main code with ``if __name__ == "__main__"``).

    Returns
    -------
    SweepResult
    """
    t0 = time.perf_counter()
    scenario = check_scenario(scenario)
    task = problem.task if mu is None else problem.task.with_(mu=mu)
    n_a = task.snake.n_joints
    joints = _joints(problem, n_a, grid_deg, configurations)
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InputError(f"chunk must be a positive integer, got {chunk!r}")
    workers = check_workers(workers)
    q = np.hstack([np.zeros((len(joints), 3)), np.radians(joints)])
    com_r, com_angle = task.com_polar(q)
    settings = dict(options or {})
    # the exact method takes every configuration at once; the others go in chunks (memory, progress)
    exact = choose_method(ContactSystem.assemble(task, q[:1], scenario)) == "eigen"
    step = chunk_step(len(q), exact, workers, chunk)
    starts = range(0, len(q), step)
    finished = [0]

    def done(i):
        finished[0] += min(step, len(q) - starts[i])
        if progress is not None:
            progress(finished[0], len(q))

    parts = map_chunks(_chunk_maxima, [(task, q[s:s + step], scenario, solver, settings) for s in starts],
                       1 if exact else workers, done)
    found = Maxima.concatenate(parts)
    return SweepResult(problem, scenario, task.mu, joints, com_r, com_angle, found,
                       settings if found.method != "eigen" else {}, time.perf_counter() - t0, len(parts),
                       parts.processes)


def chunk_step(n, exact, workers, chunk=CHUNK):
    """Configurations per chunk of a sweep of ``n``: all at once for an exact method, else up to ten
    chunks per worker, each of 200 (the method's per-chunk cost then counts little) to ``chunk``."""
    return n if exact else min(chunk, max(200, -(-n // (10 * workers))))


def _joints(problem, n_a, grid_deg, configurations):
    """The joint angles (K, n_a) in deg of a sweep: ``configurations``, else the grid's combinations."""
    if configurations is None:
        return grid_configurations(problem.grid_deg if grid_deg is None else grid_deg, n_a)
    joints = np.asarray(configurations, dtype=float)
    if joints.ndim != 2 or joints.shape[1] != n_a or len(joints) == 0 or not np.all(np.isfinite(joints)):
        raise InputError(f"configurations must be finite joint angles (deg) with shape (K, {n_a}), got {joints.shape}")
    return joints


def _chunk_maxima(job):
    """The maxima of one chunk of configurations (a worker's job)."""
    task, q, scenario, solver, settings = job
    return maxima(ContactSystem.assemble(task, q, scenario), solver=solver, **settings)


def write_sweep(result, path):
    """Write ``result`` as CSV (one row per configuration, grid order) and its JSON metadata.

    Both files are written under temporary names and renamed when complete, the CSV
    first; the JSON records the CSV's SHA-256 (``csv_sha256``), so a CSV and a JSON of
    different runs are told apart (:func:`~frictionwrench.io.tables.check_csv`). Returns
    ``(csv_path, json_path)``.
    """
    cols = result.columns()
    meta = run_metadata(result.problem, result.options(), result.run_time)
    meta["columns"] = {name: column_unit(name) for name in cols}
    chunks = ({name: col[start:start + CSV_ROWS] for name, col in cols.items()}
              for start in range(0, max(len(result), 1), CSV_ROWS))
    return write_csv(path, chunks, meta)


#: rows per chunk of :func:`write_sweep` (formatted and written one chunk at a time)
CSV_ROWS = 4096


#: the unit of a CSV column, from the end of its name (sweep and mu_crit CSVs); no suffix: no unit
COLUMN_UNITS = {"_deg": "deg", "_m": "m", "_W_per_s": "W/s", "_Nm": "N m"}


def column_unit(name):
    """The unit of a CSV column named with :data:`COLUMN_UNITS` (``""`` for none)."""
    return next((unit for suffix, unit in COLUMN_UNITS.items() if name.endswith(suffix)), "")


def read_sweep(path):
    """The columns of a sweep CSV as float arrays, name -> (K,) array.

    Where the JSON metadata lie beside it, they must name this CSV's content (its SHA-256):
    a pair from two different runs raises :class:`InputError` instead of being read.
    """
    if csv_metadata_path(path).is_file():
        check_csv(path)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {name: data[:, i] for i, name in enumerate(header)}
