"""Reproduce the paper's case study (Figs. 1(d)-(e) and 2, Table I) in one call.

:func:`reproduce` runs the steps of :data:`STEPS` in order; each step is a function
``step(ctx)`` that computes what it needs through the shared :class:`Context` (sweeps
are computed once and cached, their CSVs written as they come) and returns the other files it
wrote (paths, or Futures of paths written in the worker). To add a study, append
a :class:`Step` to :data:`STEPS` (before ``summary`` if the summary should mention it,
adding its lines to ``ctx.summary``).

Figures and tables are written through ``ctx.submit``: by default in one worker process (started
with the run, so its imports overlap the sweeps), on the second core while the steps after them go
on; :func:`reproduce` waits for every file before it returns, and a file's error is raised there.
The object-friction step also computes one of its sweeps there.
"""

import time
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import load_problem
from ..io.output import run_metadata, write_json, write_text
from .summary import PAPER, findings, friction_for_psi, summary_table
from .mu_crit_map import mu_crit_map, mu_crit_summary, write_mu_crit_csv
from .sweep import sweep, write_sweep
from .torque_map import torque_map
from .figure_worker import kernels_ahead, start_figure_worker
from .pool import check_workers

#: the problems of the case study: the 2-joint snake (Table I) and the 4-joint one (Fig. 2(e))
PROBLEMS = {"2joint": "reyes2017", "4joint": "reyes2017_4joint"}
SCENARIOS = (1, 2, 3)
#: options of the sweeps whose maxima are searched (scenario 2): the 4-joint grid searches only the
#: Omega_max that Fig. 2(e) shows (exact; searching its Psi_max too, by branch and bound, takes
#: much longer, ``benchmarks/results/one_metric.md``); scenarios 1 and 3 are exact, with both
SWEEP_OPTIONS = {("4joint", 2): {"metrics": ("omega",)}}


@dataclass
class Context:
    """State shared by the steps: the output folder, the problems, cached sweeps, summary lines."""

    out: Path
    grids: dict = field(default_factory=dict)        #: problem key -> joint values (deg), overrides the file
    map_points: int = 201                             #: grid points per axis of the Fig. 1 maps
    progress: object = None                           #: ``progress(label, done, total)`` or None
    workers: object = 1                               #: worker processes of the sweeps (None: every core)
    problems: dict = field(default_factory=dict)
    sweeps: dict = field(default_factory=dict)
    summary: list = field(default_factory=list)       #: extra markdown lines appended to summary.md
    timings: dict = field(default_factory=dict)       #: step name -> s
    files: list = field(default_factory=list)         #: every file written, in order (paths; Futures until the end)
    pool: object = None                               #: the worker (an executor: figures, tables, a sweep), or None
    kernels: object = None                            #: its Future of a cold run's kernels, until waited for

    def submit(self, fn, *args, **kwargs):
        """``fn(*args, **kwargs)`` in the worker, where there is one (then a Future of its value),
        else here (the value): the figures and tables (functions that write one file and return its
        path), and parts of a study that run beside this process."""
        if self.pool is None:
            return fn(*args, **kwargs)
        return self.pool.submit(fn, *args, **kwargs)

    def problem(self, key):
        if key not in self.problems:
            self.problems[key] = load_problem(PROBLEMS[key])
        return self.problems[key]

    def sweep(self, key, scenario):
        """The sweep of problem ``key`` in ``scenario`` (computed once, written as CSV + JSON: the
        CSV's path joins ``files``)."""
        if (key, scenario) not in self.sweeps:
            kernels_ahead(self)                 # (the first time:) the kernels of a cold run, on both cores
            label = f"sweep {PROBLEMS[key]} scenario {scenario}"
            report = None if self.progress is None else (lambda d, t: self.progress(label, d, t))
            result = sweep(self.problem(key), scenario, grid_deg=self.grids.get(key), progress=report,
                           workers=self.workers, options=SWEEP_OPTIONS.get((key, scenario)))
            self.sweeps[key, scenario] = result
            path = self.out / "sweeps" / f"{PROBLEMS[key]}_scenario{scenario}.csv"
            self.files.append(self.submit(_write_sweep, result, path))
        return self.sweeps[key, scenario]


@dataclass(frozen=True)
class Step:
    name: str
    run: object  #: ``run(ctx) -> list of Path (or Futures of Paths)``


def _write_sweep(result, path):
    return write_sweep(result, path)[0]


def _sweeps(ctx, key):
    for s in SCENARIOS:
        ctx.sweep(key, s)
    return []       # (their CSVs are in ctx.files)


def step_sweeps_2joint(ctx):
    return _sweeps(ctx, "2joint")


def step_sweeps_4joint(ctx):
    return _sweeps(ctx, "4joint")


def step_fig1(ctx):
    from ..plotting import plot_torque_maps

    problem = ctx.problem("2joint")
    joints = problem.example_deg
    maps = [torque_map(problem.task, joints, s, n=ctx.map_points) for s in SCENARIOS]
    config = "q_s = {0, 0, 0, " + ", ".join(f"{j:g} deg" for j in joints) + "}"
    return [ctx.submit(plot_torque_maps, maps, "lambda_norm2", ctx.out / "fig1d_lambda_norm2.png",
                       f"Fig. 1(d): $\\|\\lambda\\|^2$ over the torque ellipse, {config}"),
            ctx.submit(plot_torque_maps, maps, "a_obj_norm2", ctx.out / "fig1e_a_obj_norm2.png",
                       f"Fig. 1(e): $\\|a_{{obj}}\\|^2$ over the torque ellipse, {config}")]


def step_fig2(ctx):
    from ..plotting import plot_com_polar, plot_com_scatter

    sweeps = [ctx.sweep("2joint", s) for s in SCENARIOS]
    n = len(sweeps[0])
    return [ctx.submit(plot_com_scatter, sweeps, "psi_max", ctx.out / "fig2a_psi_max_scatter.png",
                       f"Fig. 2(a): $\\Psi_{{max}}$ of {n} configurations, 2 joints, $\\kappa$ = 100"),
            ctx.submit(plot_com_polar, sweeps, "psi_max", ctx.out / "fig2b_psi_max_polar.png",
                       r"Fig. 2(b): $\Psi_{max}$ against the COM's polar coordinates, 2 joints"),
            ctx.submit(plot_com_scatter, sweeps, "omega_max", ctx.out / "fig2c_omega_max_scatter.png",
                       f"Fig. 2(c): $\\Omega_{{max}}$ of {n} configurations, 2 joints, $\\kappa$ = 100"),
            ctx.submit(plot_com_polar, sweeps, "omega_max", ctx.out / "fig2d_omega_max_polar.png",
                       r"Fig. 2(d): $\Omega_{max}$ against the COM's polar coordinates, 2 joints")]


def step_fig2e(ctx):
    from ..plotting import plot_com_polar

    sweeps = [ctx.sweep("4joint", s) for s in SCENARIOS]
    return [ctx.submit(plot_com_polar, sweeps, "omega_max", ctx.out / "fig2e_omega_max_4joint.png",
                       f"Fig. 2(e): $\\Omega_{{max}}$ of a 4-joint snake ({len(sweeps[0])} configurations)")]


def step_mu_crit(ctx):
    """The critical friction coefficient of every 2-joint configuration (CSV, polar figure, summary)."""
    from ..plotting.continuation import plot_mu_crit_map

    problem = ctx.problem("2joint")
    m = mu_crit_map(problem, joints=problem.grid(ctx.grids.get("2joint")))
    ctx.summary += ["## Friction: the critical coefficient mu_crit", "", mu_crit_summary(m, problem.task.mu), ""]
    return [ctx.submit(write_mu_crit_csv, m, ctx.out / "mu_crit.csv"),
            ctx.submit(plot_mu_crit_map, m, ctx.out / "mu_crit.png", mu_s=problem.task.mu)]


def step_object_friction(ctx):
    """Beyond the paper: friction mu_o at the object contact (0, 0.2, 0.5, 1) over Table I's configurations."""
    from ..plotting.object_friction import plot_object_friction
    from .object_friction import (MU_OBJECT, object_friction, object_friction_summary, object_friction_sweep,
                                  write_object_friction_csv)

    problem, grid = ctx.problem("2joint"), ctx.grids.get("2joint")
    kernels_ahead(ctx)              # (where no sweep came before:) Lemke's kernel compiled here, not twice
    last = (2, MU_OBJECT[-1])       # one of the three costly sweeps, in the worker (where there is one) meanwhile
    far = ctx.submit(object_friction_sweep, problem, *last, grid_deg=grid)
    study = object_friction(problem, grid_deg=grid, given={last: far})
    n = {s: len(study.sweeps[s, 0.0]) for s in study.scenarios}
    ctx.summary += ["## Beyond the paper: Coulomb friction at the object contact", "",
                    f"The contact of Table I with a friction coefficient mu_o (docs/model.md section 9); scenarios 1 "
                    f"and 3 exact on {n[1]} configurations, scenario 2 sampled on {n[2]} (a coarser grid: its "
                    f"box-and-cone solves cost more). Ratios are per configuration, to mu_o = 0.", ""]
    ctx.summary += object_friction_summary(study) + [""]
    return [ctx.submit(write_object_friction_csv, study, ctx.out / "object_friction.csv"),
            ctx.submit(plot_object_friction, study, ctx.out / "object_friction.png",
                       "Beyond the paper: friction $\\mu_o$ at the object contact, 2 joints, "
                       "maxima relative to the frictionless contact")]


#: joint step (deg) of the push study's postures in ``reproduce``: a sub-grid of Fig. 2's (each one a
#: simulation of ``PUSH_DURATION`` s)
PUSH_STEP, PUSH_DURATION = 30.0, 0.5


def step_push(ctx):
    """Beyond the paper: the push after the first instant (:mod:`.push`), scenario 2, the postures of a
    sub-grid of Fig. 2, each driven by its first instant's ``tau_omega_max`` for ``PUSH_DURATION`` s."""
    from ..plotting.push import plot_push_study
    from .push import push_study, push_summary_lines, write_push_study

    problem, whole = ctx.problem("2joint"), ctx.sweep("2joint", 2)
    grid = np.unique(whole.joints_deg)
    keep = np.all(np.isin(whole.joints_deg, grid[::max(1, int(round(PUSH_STEP / np.diff(grid).min())))]), axis=1) \
        if grid.size > 1 else np.ones(len(whole), dtype=bool)
    result = push_study(problem, whole.subset(keep), duration=PUSH_DURATION, workers=1)
    ctx.summary += push_summary_lines(result)
    return [write_push_study(result, ctx.out / "push.csv")[0],
            ctx.submit(plot_push_study, result, ctx.out / "push.png")]


def step_ground(ctx):
    """Beyond the paper: Table I's configurations on the ground's real friction (:mod:`.ground_study`):
    the wheels, anisotropic Coulomb friction and limit surfaces, scenario 2."""
    from ..plotting.ground import plot_ground_study
    from .ground_study import ground_study, ground_summary_lines, write_ground_csv

    problem = ctx.problem("2joint")
    study = ground_study(problem, ctx.grids.get("2joint"), workers=ctx.workers, wheels=ctx.sweep("2joint", 2))
    ctx.summary += ground_summary_lines(study)
    return [write_ground_csv(study, ctx.out / "ground.csv")[0],
            ctx.submit(plot_ground_study, study, ctx.out / "ground.png")]


def step_summary(ctx):
    lines = ["# Reproduction of Reyes & Ma (IROS 2017), case study", ""]
    if ctx.grids:
        lines += ["**A coarse run** (joint grids " + "; ".join(f"{k}: {np.asarray(v).tolist()} deg" for k, v in
                                                       ctx.grids.items())
                  + ", not the paper's): a smoke test; its statistics and verdicts are not the paper's case study.",
                  ""]
    for key in PROBLEMS:
        if any(k == key for k, _ in ctx.sweeps):
            p = ctx.problem(key)
            sweeps = [ctx.sweeps[key, s] for s in SCENARIOS if (key, s) in ctx.sweeps]
            lines += [f"## {p.name}: {p.description}", "", f"{len(sweeps[0])} configurations, "
                      f"mu_s = {p.task.mu:g} in scenario 2.", "", summary_table(sweeps), ""]
            for (k, s), options in SWEEP_OPTIONS.items():
                if k == key and (k, s) in ctx.sweeps:
                    names = " and ".join({"psi": "Psi_max", "omega": "Omega_max"}[m] for m in options["metrics"])
                    lines += [f"Scenario {s} searched only {names} here (what the "
                              f"paper's figure shows); `frictionwrench sweep --problem {PROBLEMS[k]} --scenario {s}` gives "
                              "both.", ""]
    two = [ctx.sweeps["2joint", s] for s in SCENARIOS if ("2joint", s) in ctx.sweeps]
    four = [ctx.sweeps["4joint", s] for s in SCENARIOS if ("4joint", s) in ctx.sweeps]
    if len(two) == 3:
        problem = ctx.problem("2joint")
        match, match_hi = friction_for_psi(problem.task, problem.example_deg, PAPER["fig1d_top"][2])
        interval = None if match is None or match_hi is None else (match[0], match_hi[1])
        lines += ["## The paper's findings, checked", ""] + findings(problem, two, four, interval) + [""]
    lines += ctx.summary
    return [write_text(ctx.out / "summary.md", "\n".join(lines) + "\n")]


#: the steps of :func:`reproduce`, in order: the 2-joint figures before the 4-joint sweeps, so that
#: the worker draws them while this process computes (``ctx.sweep`` computes any sweep a
#: step needs that was not computed before it, so the order is free otherwise)
STEPS = [
    Step("sweeps (2 joints)", step_sweeps_2joint),
    Step("Fig. 1(d)-(e)", step_fig1),
    Step("Fig. 2(a)-(d)", step_fig2),
    Step("mu_crit map", step_mu_crit),
    Step("sweeps (4 joints)", step_sweeps_4joint),
    Step("Fig. 2(e)", step_fig2e),
    Step("object friction", step_object_friction),
    Step("push after the first instant", step_push),
    Step("ground friction", step_ground),
    Step("summary", step_summary),
]


def reproduce(out="frictionwrench-reproduction", *, grids=None, map_points=201, progress=None, steps=None,
              workers=1, figure_worker=False):
    """Run the case study into folder ``out``; returns the :class:`Context` (files, sweeps, timings).

    ``grids`` maps ``"2joint"`` / ``"4joint"`` to joint values (deg) that replace the
    problem files' grids (for a quick run); ``steps`` a list of :class:`Step` instead of
    :data:`STEPS`; ``workers`` the processes of the sweeps (:func:`~frictionwrench.studies.sweep`);
    ``figure_worker``: write the figures and tables (CSV) in a worker process, alongside the steps
    (default False: each in its step; ``frictionwrench reproduce`` sets it). With ``workers > 1`` or ``figure_worker``,
    processes are started: a script must guard its main code with ``if __name__ == "__main__":``.
    A ``reproduction.json`` with versions, options and timings (``"figures (waiting)"``: the time
    spent waiting for the worker's files at the end) is written last.
    """
    from ..plotting.canvas import check_matplotlib, require_matplotlib

    t0 = time.perf_counter()
    if figure_worker:       # fail before the sweeps, not after them
        check_matplotlib()  # (found, not imported: the figure worker imports it)
    else:
        require_matplotlib()
    ctx = Context(Path(out), dict(grids or {}), map_points, progress, workers=check_workers(workers))
    ctx.out.mkdir(parents=True, exist_ok=True)
    ctx.pool, ctx.kernels = start_figure_worker() if figure_worker else (None, None)
    try:
        for step in STEPS if steps is None else steps:
            t = time.perf_counter()
            ctx.files += step.run(ctx)
            ctx.timings[step.name] = time.perf_counter() - t
        t = time.perf_counter()
        ctx.files = [f.result() if isinstance(f, Future) else f for f in ctx.files]
        if ctx.pool is not None:
            ctx.timings["figures (waiting)"] = time.perf_counter() - t
    finally:
        if ctx.pool is not None:
            ctx.pool.shutdown(cancel_futures=True)
            ctx.pool = None
    ctx.timings["total"] = time.perf_counter() - t0
    options = {"problems": PROBLEMS, "grids": {k: np.asarray(v).tolist() for k, v in ctx.grids.items()},
               "map_points": map_points, "figure_worker": ctx.timings.get("figures (waiting)") is not None,
               "steps": [s.name for s in (STEPS if steps is None else steps)],
               "files": [str(Path(f).relative_to(ctx.out)) for f in ctx.files], "timings_s": ctx.timings}
    write_json(ctx.out / "reproduction.json", run_metadata(ctx.problem("2joint"), options, ctx.timings["total"]))
    return ctx
