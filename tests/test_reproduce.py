"""The reproduction: every file written, figures drawn without a display, the summary's numbers."""

import json
from pathlib import Path

import numpy as np
import pytest

from frictionwrench.cli import main
from frictionwrench.studies import STEPS, reproduce, torque_map

GRIDS = {"2joint": [-135.0, 0.0, 135.0], "4joint": [-135.0, 135.0]}
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    pytest.importorskip("matplotlib")
    out = tmp_path_factory.mktemp("reproduction")
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("DISPLAY", raising=False)
        mp.setenv("MPLBACKEND", "TkAgg")   # an interactive default must not matter: figures use Agg
        ctx = reproduce(out, grids=GRIDS, map_points=41, figure_worker=True)
    return out, ctx


def test_every_figure_and_sweep_is_written(run):
    out, ctx = run
    names = {"fig1d_lambda_norm2.png", "fig1e_a_obj_norm2.png", "fig2a_psi_max_scatter.png",
             "fig2b_psi_max_polar.png", "fig2c_omega_max_scatter.png", "fig2d_omega_max_polar.png",
             "fig2e_omega_max_4joint.png", "mu_crit.png"}
    for name in names:
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 20_000, name
    for problem in ("reyes2017", "reyes2017_4joint"):
        for s in (1, 2, 3):
            assert (out / "sweeps" / f"{problem}_scenario{s}.csv").is_file()
            assert (out / "sweeps" / f"{problem}_scenario{s}.json").is_file()
    meta = json.loads((out / "reproduction.json").read_text())
    assert meta["options"]["steps"] == [s.name for s in STEPS]
    assert set(meta["options"]["timings_s"]) == {s.name for s in STEPS} | {"total", "figures (waiting)"}
    assert meta["options"]["figure_worker"] is True
    assert not [p for p in out.rglob("*.part")]
    assert len(ctx.sweeps["2joint", 1]) == 9 and len(ctx.sweeps["4joint", 2]) == 16


def test_the_figure_worker_writes_the_same_bytes_and_raises_the_figures_errors(run, tmp_path):
    """A figure drawn and a CSV written by the worker process equal, byte for byte, the ones written
    here, and so does a sweep of the object-friction study computed there; an error of a figure
    drawn there is raised by reproduce's wait."""
    import importlib

    from frictionwrench.errors import InputError
    from frictionwrench.plotting import plot_com_polar

    rep = importlib.import_module("frictionwrench.studies.reproduce")
    fwk = importlib.import_module("frictionwrench.studies.figure_worker")
    _, ctx = run
    sweeps = [ctx.sweeps["2joint", s] for s in (1, 2, 3)]
    here = rep.Context(tmp_path)
    pool, kernels = fwk.start_figure_worker()
    there = rep.Context(tmp_path, pool=pool, kernels=kernels)
    try:
        assert kernels.result() is None   # the kernels of a cold run, compiled there where not cached
        workers = list(pool._processes.values())
        a = here.submit(plot_com_polar, sweeps, "psi_max", tmp_path / "here.png", "t")
        b = there.submit(plot_com_polar, sweeps, "psi_max", tmp_path / "there.png", "t").result()
        assert a.read_bytes() == b.read_bytes()
        a = here.submit(rep._write_sweep, sweeps[1], tmp_path / "here.csv")      # and the tables
        b = there.submit(rep._write_sweep, sweeps[1], tmp_path / "there.csv").result()
        assert a.read_bytes() == b.read_bytes() and len(a.read_text().splitlines()) == len(sweeps[1]) + 1
        from frictionwrench.studies.object_friction import object_friction_sweep     # and a study's sweep
        args = (ctx.problem("2joint"), 2, 1.0)
        a, b = here.submit(object_friction_sweep, *args, grid_deg=GRIDS["2joint"]), there.submit(
            object_friction_sweep, *args, grid_deg=GRIDS["2joint"]).result()
        assert len(a) == 9 and np.array_equal(a.psi_max, b.psi_max) and np.array_equal(a.omega_max, b.omega_max)
        bad = there.submit(plot_com_polar, sweeps, "no_such_key", tmp_path / "bad.png", "t")
        with pytest.raises(InputError, match="key must be one of"):
            bad.result()
    finally:
        there.pool.shutdown()
    assert not (tmp_path / "bad.png").exists()
    assert [p.exitcode for p in workers] == [0]      # it exited, cleanly (by _exit_now: see below)


def test_the_figure_worker_ends_without_the_interpreters_teardown(monkeypatch):
    """Its initializer registers an exit handler that flushes the output and ends the process at once
    with code 0 (its results are sent by then: ``reproduce`` has them all before it shuts it down)."""
    import importlib

    fwk = importlib.import_module("frictionwrench.studies.figure_worker")
    handlers, exits = [], []
    monkeypatch.setattr(fwk.atexit, "register", handlers.append)
    monkeypatch.setattr(fwk.os, "_exit", exits.append)
    monkeypatch.setattr(fwk, "worker_start", lambda: None)
    fwk._initializer()
    assert handlers == [fwk._exit_now]
    flushed = []
    for name in ("stdout", "stderr"):
        monkeypatch.setattr(fwk.sys, name, type("Stream", (), {"flush": lambda self, n=name: flushed.append(n)})())
    handlers[0]()
    assert flushed == ["stdout", "stderr"] and exits == [0]


def test_waiting_for_the_figure_workers_compiles(monkeypatch, tmp_path):
    """``kernels_ahead``: nothing without a worker; with one, once per run: this process's kernels,
    then a wait for the worker's task only where the disk cache lacks one of its kernels; the task's
    failure (a lost or stuck worker) only means this process compiles the kernel itself."""
    import importlib
    from concurrent.futures import Future

    from frictionwrench.solvers import jit

    rep = importlib.import_module("frictionwrench.studies.reproduce")
    fwk = importlib.import_module("frictionwrench.studies.figure_worker")
    events, cached = [], set()

    class Task(Future):
        def result(self, timeout=None):
            events.append(("result", timeout))
            raise RuntimeError("the worker is gone")

    fwk._declare_kernels()
    kernels = [jit.ahead(name)[0] for name in fwk.WORKER_KERNELS]
    monkeypatch.setattr(fwk, "_compile_here", lambda: events.append("here"))
    monkeypatch.setattr(jit, "_DIR", tmp_path)
    monkeypatch.setattr(jit, "cached", lambda kernel, args: kernel in cached)
    fwk.kernels_ahead(rep.Context(tmp_path))                        # no worker
    assert events == []
    cached.update(kernels)
    ctx = rep.Context(tmp_path, kernels=Task())
    fwk.kernels_ahead(ctx)                                          # the worker's kernels cached: no wait
    fwk.kernels_ahead(ctx)                                          # and once per run
    assert events == ["here"]
    cached.discard(kernels[-1])                                      # one of them not: the error is swallowed
    fwk.kernels_ahead(rep.Context(tmp_path, kernels=Task()))
    assert events == ["here", "here", ("result", fwk.AHEAD_TIMEOUT)]
    monkeypatch.setattr(jit, "_DIR", None)                           # no disk cache: nothing to wait for
    fwk.kernels_ahead(rep.Context(tmp_path, kernels=Task()))
    assert events == ["here", "here", ("result", fwk.AHEAD_TIMEOUT), "here"]


def test_the_figure_workers_first_tasks_compile_only_what_the_cache_lacks(monkeypatch):
    """``_kernels_there`` calls a kernel of ``WORKER_KERNELS`` only where the disk cache lacks it
    (the worker never uses them itself), and none without a disk cache; ``_lemke_there`` loads
    Lemke's kernel (which the worker's own sweep uses) where the cache holds it, and compiles it
    where there is no cache, but not where the cache lacks it (the main process compiles it)."""
    import importlib

    from frictionwrench.solvers import jit

    fwk = importlib.import_module("frictionwrench.studies.figure_worker")
    fwk._declare_kernels()
    calls, cached = [], set()
    kernels = [lambda *a, i=i: calls.append((i, len(a))) for i in range(3)]
    for i, (name, kernel) in enumerate(zip(fwk.WORKER_KERNELS, kernels)):
        monkeypatch.setitem(jit._AHEAD, name, (kernel, lambda i=i: (0,) * (i + 1)))
    lemke_kernel = jit.ahead(fwk.LEMKE_KERNEL)[0]
    monkeypatch.setattr(fwk, "_mixed_solve", lambda: calls.append("lemke"))
    monkeypatch.setattr(jit, "_DIR", "somewhere")
    monkeypatch.setattr(jit, "cached", lambda kernel, args: kernel in cached)
    cached.add(kernels[1])
    fwk._kernels_there()
    fwk._lemke_there()                          # a cold run: Lemke's kernel is compiled by the main process
    assert calls == [(0, 1), (2, 3)]
    cached.update(kernels + [lemke_kernel])      # a warm one
    fwk._kernels_there()
    fwk._lemke_there()
    assert calls == [(0, 1), (2, 3), "lemke"]
    monkeypatch.setattr(jit, "_DIR", None)
    monkeypatch.setattr(jit, "cached", lambda kernel, args: False)    # (as it is without a cache)
    fwk._kernels_there()
    fwk._lemke_there()
    assert calls == [(0, 1), (2, 3), "lemke", "lemke"]


def test_mu_crit_map_is_written_and_matches_the_exact_coefficient(run):
    from frictionwrench import ContactSystem, critical_friction, load_problem

    out, _ = run
    rows = (out / "mu_crit.csv").read_text().splitlines()
    assert rows[0].startswith("phi_1_deg,phi_2_deg,com_r_m,com_angle_deg,mu_crit") and len(rows) == 1 + 9
    task = load_problem("reyes2017").task
    for row in rows[1:]:
        j1, j2, _, _, mu = (float(v) for v in row.split(",")[:5])
        q = task.snake.configuration(np.radians([j1, j2]))
        assert mu == pytest.approx(critical_friction(ContactSystem.assemble(task, q, 3)).mu_crit, rel=1e-11)
    assert "## Friction: the critical coefficient mu_crit" in (out / "summary.md").read_text()


def test_summary_table_matches_the_written_sweeps(run):
    """The statistics in summary.md, parsed back, equal those of the CSV files read back."""
    from frictionwrench.studies.sweep import read_sweep

    out, _ = run
    text = (out / "summary.md").read_text()
    assert text.startswith("# Reproduction") and "**A coarse run**" in text   # GRIDS are not the paper's
    for problem in ("reyes2017", "reyes2017_4joint"):
        section = text.split(f"## {problem}:")[1].split("##")[0]
        rows = [line.split("|")[1:-1] for line in section.splitlines() if line.startswith("| 1 ")
                or line.startswith("| 2 ") or line.startswith("| 3 ")]
        assert len(rows) == 3
        for row in rows:
            cols = read_sweep(out / "sweeps" / f"{problem}_scenario{int(row[0])}.csv")
            for i, key in enumerate(("psi_max_W_per_s", "omega_max_W_per_s")):
                cells = [v.strip() for v in row[1 + 3 * i: 4 + 3 * i]]
                # only the 4-joint scenario 2 sweep leaves Psi_max out (Fig. 2(e) shows Omega_max)
                skipped = (problem, int(row[0]), key) == ("reyes2017_4joint", 2, "psi_max_W_per_s")
                assert np.all(np.isnan(cols[key])) == skipped
                if skipped:
                    assert cells == ["not computed", "-", "-"]
                else:
                    expected = [f(cols[key]) for f in (np.min, np.mean, np.max)]
                    np.testing.assert_allclose([float(v) for v in cells], expected, rtol=5e-4)
    assert "Scenario 2 searched only Omega_max here" in text.split("## reyes2017_4joint:")[1]


def _fake_sweeps(psi_gain, omega_gain, angle_deg):
    """Three synthetic 2-joint sweeps: scenario k multiplies Psi_max and Omega_max of scenario 1."""
    from types import SimpleNamespace

    rng = np.random.default_rng(3)
    n = 200
    psi1, omega1 = rng.uniform(0.1, 0.5, n), rng.uniform(0.001, 0.005, n)
    com_r, angle = rng.uniform(0.03, 0.15, n), np.radians(rng.uniform(-180, 180, n))
    top = np.argsort(omega1)[-20:]
    com_r[top], angle[top] = 0.03, np.radians(angle_deg)
    joints = np.column_stack([np.linspace(-135, 135, n), np.zeros(n)])
    joints[0] = [-135.0, -135.0]
    return [SimpleNamespace(scenario=k, psi_max=psi1 * g, omega_max=omega1 * h, com_r=com_r, com_angle=angle,
                            joints_deg=joints)
            for k, g, h in ((1, 1, 1), (2, 0.5 * (1 + psi_gain), 0.5 * (1 + omega_gain)), (3, psi_gain, omega_gain))]


@pytest.mark.parametrize("psi_gain, omega_gain, angle, verdicts", [
    (2.5, 1.1, 90.0, ["supported", "supported", "supported"]),
    (1.1, 1.01, 90.0, ["not supported", "supported", "supported"]),    # wheels barely change Psi
    (2.5, 2.5, 90.0, ["supported", "not supported", "supported"]),     # ... and Omega as much
    (2.5, 1.1, 0.0, ["supported", "supported", "not supported"]),      # best Omega straight ahead
])
def test_findings_verdicts_follow_the_data(psi_gain, omega_gain, angle, verdicts):
    from frictionwrench import load_problem
    from frictionwrench.studies.summary import findings

    lines = findings(load_problem("reyes2017"), _fake_sweeps(psi_gain, omega_gain, angle))
    got = [line.rsplit("**", 2)[-2] for line in lines[:3]]
    assert got == verdicts
    assert all(line.rstrip(".").endswith("**") or "Criterion" in line for line in lines)


def test_friction_for_psi_brackets_the_target():
    """Scenario 2's Psi_max crosses the target between the two returned coefficients."""
    from frictionwrench import ContactSystem, load_problem, maxima
    from frictionwrench.studies.summary import friction_for_psi

    p = load_problem("reyes2017")
    q = p.task.snake.configuration(np.radians(p.example_deg))
    lo, hi = friction_for_psi(p.task, p.example_deg, 0.6, rtol=1e-2)
    psi = [maxima(ContactSystem.assemble(p.task, q, 2, mu=m)).psi_max for m in (lo, hi)]
    assert psi[0] <= 0.6 <= psi[1] and 0 < lo < hi < p.task.mu
    assert friction_for_psi(p.task, p.example_deg, 1.5) is None      # above scenario 3's maximum


def test_friction_for_psi_of_several_targets_brackets_each_to_rtol():
    """Targets searched together: each bracket as alone, of width at most rtol mu_crit, around the crossing."""
    from frictionwrench import ContactSystem, load_problem, maxima
    from frictionwrench.studies.continuation import critical_friction
    from frictionwrench.studies.summary import friction_for_psi

    p = load_problem("reyes2017")
    q = p.task.snake.configuration(np.radians(p.example_deg))
    mu_crit = critical_friction(ContactSystem.assemble(p.task, q, 3)).mu_crit
    targets = [0.62, 1.5, 0.7]
    both = friction_for_psi(p.task, p.example_deg, targets, rtol=1e-2)
    assert both[1] is None
    for t, got in zip(targets, both):
        assert got == friction_for_psi(p.task, p.example_deg, t, rtol=1e-2)
        if got is not None:
            lo, hi = got
            assert 0 < hi - lo <= 1e-2 * mu_crit
            psi = [maxima(ContactSystem.assemble(p.task, q, 2, mu=m)).psi_max for m in got]
            assert psi[0] < t <= psi[1]


def test_torque_map_agrees_with_the_maxima():
    """The largest value on the Fig. 1 grid is below the exact maximum and close to it."""
    from frictionwrench import ContactSystem, load_problem, maxima

    p = load_problem("reyes2017")
    for scenario in (1, 3):
        m = torque_map(p.task, p.example_deg, scenario, n=161)
        exact = maxima(ContactSystem.assemble(p.task, p.task.snake.configuration(np.radians(p.example_deg)),
                                                    scenario))
        assert np.nanmax(m.lambda_norm2) <= exact.psi_max * (1 + 1e-12)
        assert np.nanmax(m.lambda_norm2) == pytest.approx(exact.psi_max, rel=0.05)
        assert np.isnan(m.lambda_norm2[0, 0]) and not np.isnan(m.lambda_norm2[80, 80])


def test_reproduce_command(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    from frictionwrench.commands import reproduce as command

    monkeypatch.setattr(command, "QUICK_GRIDS", {"2joint": [0.0, 90.0], "4joint": [0.0]})
    code = main(["reproduce", "--out", str(tmp_path / "r"), "--quick", "--no-progress", "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["files"]) == 6 + 7 + 2 + 2 + 2 + 2 + 1 and (tmp_path / "r" / "summary.md").is_file()  # push, ground
    assert {"ground.csv", "ground.png"} <= {Path(f).name for f in data["files"]}
    assert "the ground's real friction" in (tmp_path / "r" / "summary.md").read_text()


def test_missing_matplotlib_is_a_clear_error_before_any_work(tmp_path, capsys, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ImportError("No module named 'matplotlib'")
        return real_import(name, *args, **kwargs)

    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name.startswith("matplotlib") else find_spec(name, *a))
    code = main(["reproduce", "--out", str(tmp_path / "r"), "--quick", "--no-progress"])
    assert code == 2
    assert 'pip install ".[plot]"' in capsys.readouterr().err     # as the README installs it
    assert not (tmp_path / "r").exists()


def test_object_friction_step(run):
    """The friction-at-the-object study: its CSV against exact maxima recomputed here, its figure and summary."""
    from frictionwrench import ContactSystem, load_problem, maxima

    out, _ = run
    assert (out / "object_friction.png").read_bytes()[:8] == PNG
    rows = [r.split(",") for r in (out / "object_friction.csv").read_text().splitlines()]
    assert rows[0][:4] == ["scenario", "mu_object", "phi_1_deg", "phi_2_deg"] and len(rows) == 1 + 3 * 4 * 9
    task = load_problem("reyes2017").task
    for row in rows[1::7]:
        scenario, mu, j1, j2 = int(row[0]), float(row[1]), float(row[2]), float(row[3])
        system = ContactSystem.assemble(task.with_mu_object(mu), task.snake.configuration(np.radians([j1, j2])),
                                        scenario)
        m = maxima(system)       # the method the sweep chose, with its defaults
        assert float(row[6]) == pytest.approx(m.psi_max, rel=1e-9)
        assert float(row[7]) == pytest.approx(m.omega_max, rel=1e-9)
    text = (out / "summary.md").read_text()
    assert "## Beyond the paper: Coulomb friction at the object contact" in text and "mu_o = 1" in text


def test_the_object_friction_study_in_parts_equals_the_whole():
    """``reproduce`` computes one sweep of the study in its worker (``object_friction_sweep``), given to
    the rest as a Future: together they are the study computed at once, to the bit, in its order; a
    Future the worker has not started is taken back."""
    from concurrent.futures import Future

    from frictionwrench import InputError, load_problem
    from frictionwrench.studies.object_friction import object_friction, object_friction_sweep

    problem, grid = load_problem("reyes2017"), [-135.0, 0.0, 90.0]
    whole = object_friction(problem, mu_object=(0.0, 0.5), grid_deg=grid)
    far = Future()
    far.set_result(object_friction_sweep(problem, 2, 0.5, grid_deg=grid))
    part = object_friction(problem, mu_object=(0.0, 0.5), grid_deg=grid, given={(2, 0.5): far})
    assert list(part.sweeps) == list(whole.sweeps) and part.sweeps[2, 0.5] is far.result()
    assert part.seconds[2, 0.5] == far.result().run_time
    for key, s in whole.sweeps.items():
        t = part.sweeps[key]
        assert np.array_equal(s.joints_deg, t.joints_deg) and len(s) == 9
        assert np.array_equal(s.psi_max, t.psi_max) and np.array_equal(s.omega_max, t.omega_max)
    pending = Future()                  # not started by then (a busy worker): cancelled, computed here
    again = object_friction(problem, mu_object=(0.0, 0.5), grid_deg=grid, given={(2, 0.5): pending})
    assert pending.cancelled() and np.array_equal(again.sweeps[2, 0.5].omega_max, whole.sweeps[2, 0.5].omega_max)
    with pytest.raises(InputError, match=r"given holds sweeps \[\(2, 0.7\)\]"):
        object_friction(problem, mu_object=(0.0, 0.5), grid_deg=grid, given={(2, 0.7): far})


def test_a_fixed_layout_ignores_the_users_matplotlibrc():
    """The figures of ``reproduce`` place their panels by ``margins`` (inches), whatever a matplotlibrc
    asks for (tight or constrained layout by default); bad margins are refused."""
    matplotlib = pytest.importorskip("matplotlib")
    from frictionwrench.errors import InputError
    from frictionwrench.plotting.canvas import new_figure

    for rc in ({"figure.autolayout": True}, {"figure.constrained_layout.use": True}):
        with matplotlib.rc_context(rc):
            fig = new_figure(8.0, 4.0, margins=(0.8, 0.4, 1.0, 0.5, 0.2))
            ax = fig.subplots(1, 2)[0]
            assert fig.get_layout_engine() is None
            assert ax.get_position().x0 == pytest.approx(0.1) and ax.get_position().y0 == pytest.approx(0.25)
            assert new_figure(8.0, 4.0).get_layout_engine() is not None         # (the default: constrained)
    with pytest.raises(InputError, match=r"margins must be \(left, right, bottom, top"):
        new_figure(8.0, 4.0, margins=(1.0, 2.0))
