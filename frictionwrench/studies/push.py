"""After the first instant: how far the object moves under the first instant's best torques (issue 26).

For every configuration of a sweep (Fig. 2: the 784 postures of Table I), the constant torques that
maximize the object's acceleration at the first instant (``tau_omega_max``, on the torque
ellipsoid of eq. 34) drive a Moreau-Jean simulation (:func:`frictionwrench.simulate`) for
``duration`` s; the study records how far the object has moved and compares the rankings: does a
posture with a larger ``Omega_max`` push the object farther? The finding is Spearman's rank
correlation ``rho`` between ``Omega_max`` and the displacement, with the criterion stated beside it
(:data:`CRITERION`): the first instant's ranking *holds* for ``rho >= 0.8``, *holds partly* for
``0.5 <= rho < 0.8``, *does not hold* below.

The simulations run as one batch (:func:`frictionwrench.simulation.batch.simulate_batch`, compiled,
on ``workers`` threads), or in chunks on a Dask cluster (``scheduler``: ``"local"`` or an address,
as :func:`frictionwrench.studies.distributed.study`), each chunk the same batch call, so the table
does not depend on where it was computed.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..simulation.batch import simulate_batch

#: the finding's thresholds on Spearman's rho
CRITERION = {"holds": 0.8, "holds partly": 0.5}


@dataclass
class PushStudy:
    """Per configuration (K,): joint angles (deg), the polar COM of Fig. 2 (m, rad), ``Omega_max`` (W/s),
    the torques (N m), the object's displacement (m) and final pose after ``duration`` s, the contact
    time (s) and whether a link started inside the object; ``rho`` and the finding."""

    joints_deg: np.ndarray
    com_r: np.ndarray
    com_angle: np.ndarray
    omega_max: np.ndarray
    tau: np.ndarray
    displacement: np.ndarray
    final_pose: np.ndarray
    contact_time: np.ndarray
    inside: np.ndarray
    duration: float
    dt: float
    scenario: int
    rho: float = field(init=False)
    finding: str = field(init=False)

    def __post_init__(self):
        from scipy.stats import spearmanr

        self.rho = float(spearmanr(self.omega_max, self.displacement).statistic)
        self.finding = next((k for k, v in CRITERION.items() if self.rho >= v), "does not hold")

    def columns(self):
        """The table: name -> (K,) array."""
        cols = {f"phi_{i + 1}_deg": self.joints_deg[:, i] for i in range(self.joints_deg.shape[1])}
        cols.update(com_r_m=self.com_r, com_angle_deg=np.degrees(self.com_angle), omega_max_W_per_s=self.omega_max)
        cols.update({f"tau_{i + 1}_Nm": self.tau[:, i] for i in range(self.tau.shape[1])})
        cols.update(displacement_m=self.displacement, object_x_m=self.final_pose[:, 0],
                    object_y_m=self.final_pose[:, 1], object_angle_deg=np.degrees(self.final_pose[:, 2]),
                    contact_time_s=self.contact_time, started_inside=self.inside.astype(float))
        return cols

    def summary(self):
        """The finding, stated with its criterion and numbers."""
        best_first = int(np.argmax(self.omega_max))
        best_push = int(np.argmax(self.displacement))
        top = max(1, len(self.omega_max) // 10)
        top_first = set(np.argsort(-self.omega_max)[:top])
        top_push = set(np.argsort(-self.displacement)[:top])
        return {
            "configurations": int(len(self.omega_max)), "duration_s": self.duration, "dt_s": self.dt,
            "scenario": self.scenario, "spearman_rho": self.rho, "finding": self.finding,
            "criterion": f"the first instant's ranking holds for Spearman rho >= {CRITERION['holds']}, holds partly "
                         f"for rho >= {CRITERION['holds partly']}, else does not hold",
            "largest_displacement_m": float(self.displacement[best_push]),
            "largest_displacement_joints_deg": self.joints_deg[best_push].tolist(),
            "omega_max_best_joints_deg": self.joints_deg[best_first].tolist(),
            "omega_max_best_displacement_m": float(self.displacement[best_first]),
            "top_decile_overlap": len(top_first & top_push) / top,
            "started_inside": int(self.inside.sum()),
        }


def push_chunk(task, scenario, q0, tau, duration, dt, geometry=None, workers=1):
    """Displacement, final pose, contact time and initial penetration of the simulations of one chunk."""
    trs = simulate_batch(task, q0, [t for t in tau], duration, dt, scenario=scenario, geometry=geometry,
                         workers=workers, record_every=int(round(duration / dt)))
    return {"displacement": np.array([tr.object_displacement()[-1] for tr in trs]),
            "final_pose": np.array([tr.object_pose[-1] for tr in trs]),
            "contact_time": np.array([tr.contact_time() for tr in trs]),
            "inside": np.array([bool(tr.options["initially_inside"]) for tr in trs])}


def push_study(problem, sweep, *, duration=0.5, dt=1e-3, workers=2, scheduler=None, chunk_size=64,
               progress=None):
    """The study of the module docstring on the configurations of ``sweep`` (a
    :class:`~frictionwrench.studies.sweep.SweepResult` of ``problem``, whose scenario it uses).

    ``contact_time`` counts the steps with a link on the object at the step's end (dt resolution).
    """
    scenario = sweep.scenario
    task = problem.task.with_(mu=sweep.mu)
    if sweep.joints_deg.shape[1] != task.snake.n_joints:
        raise InputError(f"the sweep has {sweep.joints_deg.shape[1]} joints, the problem {task.snake.n_joints}")
    q0 = np.array([task.snake.configuration(np.radians(j)) for j in sweep.joints_deg])
    tau = np.asarray(sweep.tau_omega_max, dtype=float)
    K = len(q0)
    chunks = [(a, min(a + chunk_size, K)) for a in range(0, K, chunk_size)]
    parts = {}
    if scheduler is None:
        for i, (a, b) in enumerate(chunks):
            parts[i] = push_chunk(task, scenario, q0[a:b], tau[a:b], duration, dt, problem.geometry, workers)
            if progress is not None:
                progress(i + 1, len(chunks))
    else:
        from distributed import as_completed

        from .distributed import dask_client

        with dask_client(scheduler, workers) as client:
            futures = {client.submit(push_chunk, task, scenario, q0[a:b], tau[a:b], duration, dt, problem.geometry,
                                     1, retries=2): i for i, (a, b) in enumerate(chunks)}
            for n, future in enumerate(as_completed(futures), 1):
                parts[futures[future]] = future.result()
                if progress is not None:
                    progress(n, len(chunks))
    out = {k: np.concatenate([parts[i][k] for i in range(len(chunks))]) for k in parts[0]}
    return PushStudy(sweep.joints_deg, sweep.com_r, sweep.com_angle, np.asarray(sweep.omega_max, float), tau,
                     out["displacement"], out["final_pose"], out["contact_time"], out["inside"], float(duration),
                     float(dt), scenario)


def write_push_study(result, path):
    """The table as CSV with its JSON (the summary as metadata), atomically; returns the paths."""
    from ..io.tables import write_csv

    return write_csv(path, [result.columns()], {"push_study": result.summary()})


def push_summary_lines(result):
    """Markdown lines of the finding for a report (``reproduce``'s summary)."""
    s = result.summary()
    return [f"## After the first instant: the push in {s['duration_s']:g} s", "",
            f"{s['configurations']} configurations of scenario {s['scenario']}, each driven by the constant torques "
            f"tau_omega_max of its first instant (Moreau-Jean, dt = {s['dt_s']:g} s, docs/simulation.md). "
            f"Spearman's rho between Omega_max and the object's displacement: {s['spearman_rho']:.3f}: the first "
            f"instant's ranking **{s['finding']}** ({s['criterion']}). {s['top_decile_overlap']:.0%} of the top "
            f"tenth by Omega_max are in the top tenth by displacement; the farthest push, "
            f"{s['largest_displacement_m'] * 1e3:.3g} mm, at joints {s['largest_displacement_joints_deg']} deg; "
            f"the best first instant, joints {s['omega_max_best_joints_deg']} deg, moves it "
            f"{s['omega_max_best_displacement_m'] * 1e3:.3g} mm. In {s['started_inside']} postures a link starts "
            "inside the object (the paper ignores the geometry); it touches nothing until it comes out.", ""]
