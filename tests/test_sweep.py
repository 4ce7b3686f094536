"""Sweeps: values against independent computations, the CSV and JSON contract, atomic output."""

import csv
import os
import time
import json

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import main
from frictionwrench.io.output import _umask, atomic_path
from frictionwrench.studies import read_sweep, sweep, write_sweep

GRID = [-135.0, -45.0, 45.0, 135.0]


@pytest.fixture(scope="module")
def problem():
    return fw.load_problem("reyes2017")


def test_grid_order_and_com_columns(problem):
    r = sweep(problem, 1, grid_deg=GRID)
    assert len(r) == 16
    np.testing.assert_array_equal(r.joints_deg[:5], [[-135, -135], [-135, -45], [-135, 45], [-135, 135], [-45, -135]])
    for k in (0, 7, 15):
        q = problem.task.snake.configuration(np.radians(r.joints_deg[k]))
        assert (r.com_r[k], r.com_angle[k]) == pytest.approx(problem.task.com_polar(q), rel=1e-12)
    assert np.all((r.com_angle > -np.pi) & (r.com_angle <= np.pi))


@pytest.mark.parametrize("scenario", [1, 3])
def test_exact_scenarios_agree_with_direct_solves(problem, scenario):
    """The sweep's maxima are attained by its torques, and dense samples of the ellipse never exceed them."""
    r = sweep(problem, scenario, grid_deg=GRID)
    ang = 2 * np.pi * np.arange(1440) / 1440
    for k in range(0, len(r), 3):
        s = fw.ContactSystem.assemble(problem.task, problem.task.snake.configuration(np.radians(r.joints_deg[k])),
                                      scenario)
        assert fw.solve_contact(s, r.tau_psi_max[k]).lambda_norm2 == pytest.approx(r.psi_max[k], rel=1e-10)
        assert fw.solve_contact(s, r.tau_omega_max[k]).a_obj_norm2 == pytest.approx(r.omega_max[k], rel=1e-10)
        ring = np.linalg.solve(np.linalg.cholesky(s.W).T, np.stack([np.cos(ang), np.sin(ang)])).T
        sol = fw.solve_contact(s, ring)
        assert r.psi_max[k] == pytest.approx(sol.lambda_norm2.max(), rel=1e-4)   # the ring is fine enough
        assert r.psi_max[k] >= sol.lambda_norm2.max() * (1 - 1e-12)
        assert r.omega_max[k] >= sol.a_obj_norm2.max() * (1 - 1e-12)


@pytest.mark.parametrize("name", ["reyes2017", "reyes2017_4joint"])
def test_scenario_2_sweep_agrees_with_refined_sampling(name):
    """The sweep's scenario 2 maxima (piecewise, no per-joint setting) against much denser sampling
    on a few configurations: never below it by more than 1e-6, never above its own upper bound."""
    tol = 1e-6
    p = fw.load_problem(name)
    configs = [[-135.0] * p.task.snake.n_joints, [-15.0] * p.task.snake.n_joints,
               np.linspace(-105, 75, p.task.snake.n_joints).round()]
    r = sweep(p, 2, configurations=configs)
    q = np.hstack([np.zeros((3, 3)), np.radians(configs)])
    ref = fw.maxima(fw.ContactSystem.assemble(p.task, q, 2), method="sampled",
                    n_directions=400 if name == "reyes2017" else 1600)
    assert r.method == "piecewise"
    for got, want, upper in ((r.psi_max, ref.psi_max, r.psi_max_upper), (r.omega_max, ref.omega_max,
                                                                         r.omega_max_upper)):
        assert np.all(got >= want * (1 - tol)) and np.all(upper >= np.maximum(got, want) * (1 - 1e-12))
    for k, c in enumerate(configs):      # attained: the LCP at the reported torque gives the value
        s = fw.ContactSystem.assemble(p.task, q[k], 2)
        assert r.tau_psi_max[k] @ s.W @ r.tau_psi_max[k] <= 1 + 1e-12
        assert fw.solve_contact(s, r.tau_psi_max[k]).lambda_norm2 == pytest.approx(r.psi_max[k], rel=1e-12)
        assert fw.solve_contact(s, r.tau_omega_max[k]).a_obj_norm2 == pytest.approx(r.omega_max[k], rel=1e-12)


@pytest.mark.parametrize("scenario", [1, 3])
def test_an_external_wrench_is_swept_with_the_piecewise_method(problem, scenario):
    """An external wrench makes lambda affine in tau: the eigenvalue maxima do not apply (the sweep used
    to apply them in scenarios 1 and 3). The sweep's maxima are attained and not below a dense ring."""
    pushed = problem.with_task(problem.task.with_(external_wrench=(0.4, -0.3, 0.02)))
    r = sweep(pushed, scenario, grid_deg=[-135.0, 45.0])
    assert r.method == "piecewise" and np.all(r.psi_max_upper >= r.psi_max)
    ang = 2 * np.pi * np.arange(720) / 720
    for k in range(len(r)):
        s = fw.ContactSystem.assemble(pushed.task, pushed.task.snake.configuration(np.radians(r.joints_deg[k])),
                                      scenario)
        assert fw.solve_contact(s, r.tau_psi_max[k]).lambda_norm2 == pytest.approx(r.psi_max[k], rel=1e-12)
        assert fw.solve_contact(s, r.tau_omega_max[k]).a_obj_norm2 == pytest.approx(r.omega_max[k], rel=1e-12)
        ring = np.linalg.solve(np.linalg.cholesky(s.W).T, np.stack([np.cos(ang), np.sin(ang)])).T
        dense = fw.solve_contact(s, np.concatenate([t * ring for t in np.linspace(0.05, 1, 20)]))
        assert r.psi_max[k] >= dense.lambda_norm2.max() * (1 - 1e-9)
        assert r.omega_max[k] >= dense.a_obj_norm2.max() * (1 - 1e-9)
    plain = sweep(problem, scenario, grid_deg=[-135.0, 45.0])
    assert plain.method == "eigen" and not np.allclose(plain.psi_max, r.psi_max, rtol=1e-3)


def test_mu_zero_in_scenario_2_is_scenario_1(problem):
    a = sweep(problem, 2, mu=0.0, grid_deg=GRID)
    b = sweep(problem, 1, grid_deg=GRID)
    np.testing.assert_allclose(a.psi_max, b.psi_max, rtol=1e-13)
    assert a.mu == 0.0 and a.method == "eigen"


def test_csv_and_json_contract(tmp_path, capsys, problem):
    out = tmp_path / "results.csv"
    code = main(["sweep", "--problem", "reyes2017", "--scenario", "3", "--grid", "-135,135,90", "--out", str(out),
                 "--mu", "0.2", "--no-progress"])
    assert code == 0 and f"wrote {out}, {out.with_suffix('.json')}" in capsys.readouterr().err
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["phi_1_deg", "phi_2_deg", "com_r_m", "com_angle_deg", "psi_max_W_per_s", "omega_max_W_per_s",
                       "psi_max_upper_W_per_s", "omega_max_upper_W_per_s", "tau_psi_max_1_Nm", "tau_psi_max_2_Nm",
                       "tau_omega_max_1_Nm", "tau_omega_max_2_Nm"]
    assert len(rows) == 1 + 16
    cols = read_sweep(out)
    api = sweep(problem, 3, grid_deg=[-135, -45, 45, 135])
    for name, values in api.columns().items():
        np.testing.assert_array_equal(cols[name], values)     # repr round trip: exact
    meta = json.loads(out.with_suffix(".json").read_text())
    assert {"problem", "options", "versions", "run_time", "columns"} <= set(meta)
    assert meta["problem"]["name"] == "reyes2017" and "[snake]" in meta["problem"]["toml"]
    assert meta["options"]["scenario"] == 3 and meta["options"]["mu"] == 0.2
    assert meta["options"]["grid_deg"] == [-135.0, -45.0, 45.0, 135.0] and meta["options"]["configurations"] == 16
    assert meta["versions"]["numpy"] == np.__version__ and meta["versions"]["frictionwrench"] == fw.__version__
    assert meta["run_time"] > 0 and meta["columns"]["psi_max_W_per_s"] == "W/s" and meta["columns"]["phi_1_deg"] == "deg"
    np.testing.assert_array_equal(cols["psi_max_upper_W_per_s"], cols["psi_max_W_per_s"])   # scenario 3: exact


def test_interrupted_sweep_leaves_no_file(tmp_path, capsys):
    from frictionwrench.commands import sweep as sweep_command

    out = tmp_path / "results.csv"
    args = fw.cli.build_parser().parse_args(["sweep", "--problem", "reyes2017_4joint", "--grid=-135,135,90",
                                             "--out", str(out)])
    calls = []

    def interrupt(done, total):
        calls.append(done)
        if done < total:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep_command.run(args, progress=interrupt)
    assert calls and calls[0] < 256
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_keeps_the_old_file_when_writing_fails(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(path) as tmp:
            tmp.write_text("half a fi")
            raise RuntimeError("disk full")
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["x.csv"]
    with atomic_path(path) as tmp:
        tmp.write_text("new")
    assert path.read_text() == "new" and path.stat().st_mode & 0o777 == 0o666 & ~_umask()


def test_write_sweep_refuses_a_json_csv_name(tmp_path, problem):
    r = sweep(problem, 1, grid_deg=[0.0])
    with pytest.raises(ValueError, match=r"must not end in \.json"):
        write_sweep(r, tmp_path / "results.json")


@pytest.mark.parametrize("argv, words", [
    (["sweep", "--grid", "0,10"], ["--grid", "3"]),
    (["sweep", "--grid", "10,0,5"], ["--grid", "STOP >= START"]),
    (["sweep", "--grid", "0,10,-1"], ["--grid", "STEP > 0"]),
    (["sweep", "--metrics", "omega,lambda"], ["--metrics", "'omega,lambda'", "psi"]),
    (["sweep", "--metrics", "omega", "--chunk-size", "10"], ["--metrics", "chunked study"]),
    (["sweep", "--scenario", "2", "--metrics", "omega", "--mu-object", "0.2"], ["--metrics omega", "sampled"]),
])
def test_bad_sweep_options_name_the_argument(capsys, tmp_path, argv, words):
    code = main(argv + ["--out", str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code == 2 and all(w in err for w in words)
    assert list(tmp_path.iterdir()) == []


def test_worker_processes_give_the_serial_results_bit_for_bit(problem, monkeypatch):
    """The chunks of a scenario 2 sweep computed here and by a spawned worker (started however
    short the sweep): the same numbers, the progress reported once per chunk and complete at
    the end."""
    from frictionwrench.studies import pool

    monkeypatch.setattr(pool, "POOL_SECONDS", 0.0)
    grid = [-135.0, -75.0, -15.0, 45.0, 105.0]
    calls = []
    serial = sweep(problem, 2, grid_deg=grid, chunk=5)
    parallel = sweep(problem, 2, grid_deg=grid, chunk=5, workers=2, progress=lambda d, t: calls.append((d, t)))
    for name in ("psi_max", "omega_max", "psi_max_upper", "omega_max_upper", "tau_psi_max", "tau_omega_max"):
        assert np.array_equal(getattr(serial, name), getattr(parallel, name)), name
    assert len(calls) == 5 and calls[-1] == (25, 25)


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2", np.int64(0)])
def test_bad_workers_name_the_argument(problem, workers):
    with pytest.raises(fw.InputError, match="workers must be None"):
        sweep(problem, 2, grid_deg=GRID, workers=workers)


def test_workers_accepts_numpy_integers():
    from frictionwrench.studies.pool import check_workers

    assert check_workers(np.int64(2)) == 2 and type(check_workers(np.int32(3))) is int


def test_map_chunks_uses_the_workers_and_keeps_the_order(monkeypatch, tmp_path):
    """Every item once, in order, whoever computes it; a worker's error reaches the caller."""
    from frictionwrench.studies import pool

    monkeypatch.setattr(pool, "POOL_SECONDS", 0.0)
    seen = []
    assert pool.map_chunks(os.getpid, [()] * 0, 2) == []
    me = os.getpid()
    jobs = [(me, str(tmp_path), False)] + [(me, str(tmp_path), True)] * 7
    pids = pool.map_chunks(_pid_after_a_worker, jobs, 2, done=seen.append)
    assert sorted(seen) == list(range(8)) and len(set(pids)) == 2 and pids[0] == me
    assert pool.map_chunks(abs, [-3, 1, -2, 5, -7], 2) == [3, 1, 2, 5, 7]
    with pytest.raises(TypeError):              # the last item goes to the worker: its error
        pool.map_chunks(abs, [-1, 2, 3, "x"], 2)


def _pid_after_a_worker(job):
    """The pid of the process that runs it. A worker leaves a file in ``folder``; the caller
    (``pid``), where ``wait``, polls for one (60 s at most), so a worker has computed an item."""
    pid, folder, wait = job
    if os.getpid() != pid:
        open(os.path.join(folder, str(os.getpid())), "w").close()
    elif wait:
        deadline = time.monotonic() + 60.0
        while not os.listdir(folder) and time.monotonic() < deadline:
            time.sleep(0.01)
    return os.getpid()


def test_a_worker_that_dies_is_reported_not_waited_for(monkeypatch):
    from frictionwrench.studies import pool

    monkeypatch.setattr(pool, "POOL_SECONDS", 0.0)
    me = os.getpid()
    with pytest.raises(fw.errors.WorkerLost, match="worker process of the sweep ended"):
        pool.map_chunks(_die_in_worker, [me] * 4, 2)


def _die_in_worker(parent):
    """Ends the process abruptly unless it is ``parent`` (the caller)."""
    if os.getpid() != parent:
        os._exit(3)
    return parent


def test_one_metric_sweep_keeps_the_other_columns_as_nan(tmp_path, capsys, problem):
    """``--metrics omega``: the Omega columns of the full sweep, bit for bit; the Psi ones NaN."""
    grid = ["--grid", "-135,135,90", "--no-progress"]
    full, one = tmp_path / "both.csv", tmp_path / "omega.csv"
    assert main(["sweep", "--problem", "reyes2017", "--scenario", "2", *grid, "--out", str(full)]) == 0
    assert main(["sweep", "--problem", "reyes2017", "--scenario", "2", *grid, "--metrics", "omega",
                 "--out", str(one)]) == 0
    assert "Psi_max not computed, Omega_max" in capsys.readouterr().out
    a, b = read_sweep(full), read_sweep(one)
    assert list(a) == list(b)
    for name in a:
        if "psi" in name:
            assert np.all(np.isnan(b[name]))
        else:
            np.testing.assert_array_equal(b[name], a[name])
    meta = json.loads(one.with_suffix(".json").read_text())
    assert meta["options"]["method_options"] == {"metrics": ["omega"]}
