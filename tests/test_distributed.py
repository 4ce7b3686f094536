"""Studies on a real Dask cluster (two worker processes): the same numbers as in process, a killed worker."""

import json
import os
import signal

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import main
from frictionwrench.io.tables import read_parquet
from frictionwrench.studies.distributed import WORKER_ENV, study
from frictionwrench.studies.optimize import optimize_posture
from frictionwrench.studies.sampling import GridSource, SampleSource

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  env=WORKER_ENV) as cluster, distributed.Client(cluster) as c:
        yield c


def assert_same(got, want):
    assert list(got) == list(want)
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


def test_distributed_equals_serial(client):
    """Bit for bit is the property: a study on a Dask cluster gives the file a single process writes."""
    p = fw.load_problem("reyes2017")
    grid = np.arange(-135.0, 136.0, 45.0)
    r = study(p, 2, source=GridSource(grid, 2), chunk_size=5, client=client)
    assert r.chunks == 10 and r.scheduler.startswith("client:")
    assert_same(r.columns, fw.sweep(p, 2, grid_deg=grid).columns())
    p4 = fw.load_problem("reyes2017_4joint")
    src = SampleSource(200, "sobol", 1, [-135.0] * 4, [135.0] * 4)
    r = study(p4, 3, source=src, chunk_size=32, client=client)
    assert_same(r.columns, fw.sweep(p4, 3, configurations=src.configurations(0, 200)).columns())


def test_cli_joins_a_running_scheduler(client, tmp_path, capsys):
    address = client.scheduler.address
    out = tmp_path / "d.parquet"
    assert main(["sweep", "--scenario", "1", "--grid=-135,135,30", "--chunk-size", "20", "--scheduler", address,
                 "--out", str(out), "--json"]) == 0
    o, err = capsys.readouterr()
    data = json.loads(o)
    assert data["scheduler"] == address and data["chunks"] == 5 and "on 2 worker(s)" in err
    p = fw.load_problem("reyes2017")
    assert_same(read_parquet(out), fw.sweep(p, 1, grid_deg=np.arange(-135.0, 136.0, 30.0)).columns())


def test_optimize_on_dask_equals_in_process(client):
    """Bit for bit is the property: the posture search on Dask ends where the in-process one does."""
    p = fw.load_problem("reyes2017")
    a = optimize_posture(p, 1, "omega", starts=3, client=client)
    b = optimize_posture(p, 1, "omega", starts=3)
    np.testing.assert_array_equal(a.joints_deg, b.joints_deg)
    assert (a.value, a.evaluations) == (b.value, b.evaluations)


def test_killed_worker_costs_only_its_chunk(client):
    """SIGKILL a worker process that is computing a chunk; Dask recomputes it elsewhere, same numbers."""
    p = fw.load_problem("reyes2017")
    grid = np.arange(-135.0, 136.0, 30.0)
    pids = client.run(os.getpid)
    killed = []

    def progress(done, chunks, computed, left):
        if not killed:
            busy = [w for w, keys in client.processing().items() if keys]
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(pids[busy[0]])

    r = study(p, 2, source=GridSource(grid, 2), chunk_size=4, client=client, progress=progress)
    assert killed and killed[0] not in client.run(os.getpid).values()
    assert_same(r.columns, fw.sweep(p, 2, grid_deg=grid).columns())


def test_cli_local_cluster_and_unreachable_scheduler(tmp_path, capsys):
    out = tmp_path / "l.csv"
    assert main(["sweep", "--scenario", "3", "--grid=-135,135,90", "--scheduler", "local", "--workers", "1",
                 "--out", str(out), "--json", "--no-progress"]) == 0
    data = json.loads(capsys.readouterr()[0])
    assert data["scheduler"] == "local:1" and data["configurations"] == 16
    p = fw.load_problem("reyes2017")
    assert_same(fw.studies.read_sweep(out), fw.sweep(p, 3, grid_deg=[-135.0, -45.0, 45.0, 135.0]).columns())
    assert main(["sweep", "--scenario", "1", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "u.csv")]) == 2
    assert "cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'" in capsys.readouterr().err


def test_chunks_are_submitted_a_few_at_a_time(client):
    """A study of many chunks keeps at most IN_FLIGHT per worker on the cluster (flat memory)."""
    from frictionwrench.studies.distributed import IN_FLIGHT

    p = fw.load_problem("reyes2017")
    seen = []

    def progress(done, chunks, computed, left):
        seen.append(sum(str(k).startswith("frictionwrench-chunk-") for k in client.futures))

    grid = np.arange(-135.0, 136.0, 30.0)
    r = study(p, 1, source=GridSource(grid, 2), chunk_size=1, client=client, progress=progress)
    assert r.chunks == 100 and len(seen) == 100
    assert max(seen) <= IN_FLIGHT * 2
    assert_same(r.columns, fw.sweep(p, 1, grid_deg=grid).columns())


def test_a_closed_port_is_refused_without_waiting_for_dask(monkeypatch):
    """Issue 29: a closed port answered after Dask's connect timeout (11.5 s); a refused TCP connection
    is now reported at once, before any Dask client is made."""
    import distributed

    from frictionwrench.errors import InputError
    from frictionwrench.studies.distributed import dask_client

    def no_client(*args, **kwargs):
        raise AssertionError("a Dask client was made for a port where nothing listens")

    monkeypatch.setattr(distributed, "Client", no_client)
    with pytest.raises(InputError, match="nothing answers on 127.0.0.1:9"):
        with dask_client("tcp://127.0.0.1:9"):
            pass
    with pytest.raises(InputError, match="needs a host and a port"):
        with dask_client("tcp://127.0.0.1"):
            pass
