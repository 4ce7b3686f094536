"""Chunk keys of resumable studies: every input that changes the numbers changes the key."""

import math
import shutil

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.io.chunks import code_sha256, inputs_key
from frictionwrench.studies import distributed, estimate
from frictionwrench.studies.distributed import study
from frictionwrench.studies.sampling import GridSource

GRID = [-135.0, 0.0, 135.0]


class Stop(Exception):
    pass


def stop_after_one(done, chunks, computed, left):
    raise Stop


def test_other_code_reuses_no_chunk(tmp_path, monkeypatch):
    """A rerun by edited code (same version string) recomputes everything."""
    p = fw.load_problem("reyes2017")
    out = tmp_path / "s.parquet"
    with pytest.raises(Stop):
        study(p, 1, source=GridSource(GRID, 2), chunk_size=3, out=out, progress=stop_after_one)
    assert study(p, 1, source=GridSource(GRID, 2), chunk_size=3, out=tmp_path / "t.parquet").chunks_reused == 0
    with pytest.raises(Stop):
        study(p, 1, source=GridSource(GRID, 2), chunk_size=3, out=out, progress=stop_after_one)
    monkeypatch.setattr(distributed, "code_sha256", lambda: "0" * 64)
    assert study(p, 1, source=GridSource(GRID, 2), chunk_size=3, out=out).chunks_reused == 0


def test_code_hash_follows_the_source(tmp_path):
    same, edited = tmp_path / "a" / "frictionwrench", tmp_path / "b" / "frictionwrench"
    for copy in (same, edited):
        shutil.copytree(fw.__path__[0], copy, ignore=shutil.ignore_patterns("__pycache__"))
    with open(edited / "metrics" / "maxima.py", "a") as f:
        f.write("\n# an edit\n")
    assert code_sha256(same) == code_sha256()
    assert code_sha256(edited) != code_sha256()


def test_non_finite_numbers_have_distinct_keys():
    keys = {inputs_key({"mu": v}) for v in (math.inf, -math.inf, math.nan, None, 1e308)}
    assert len(keys) == 5


def test_a_worker_with_other_code_refuses_its_chunk():
    """On Dask the chunk runs where another install may live: it checks the study's code hash."""
    from frictionwrench.errors import InputError

    p = fw.load_problem("reyes2017")
    src = GridSource(GRID, 2)
    assert distributed.compute_chunk(p, 1, 0.1, src, 0, 2, code_sha256())["phi_1_deg"].tolist() == [-135.0, -135.0]
    with pytest.raises(InputError, match="other frictionwrench code"):
        distributed.compute_chunk(p, 1, 0.1, src, 0, 2, "0" * 64)


def test_the_pilot_times_the_maxima_not_the_sampler(monkeypatch):
    """Drawing the pilot's spread-out samples (a Sobol fast_forward each) is not a chunk's cost."""
    import types

    clock = [0.0]
    monkeypatch.setattr(estimate, "time", types.SimpleNamespace(perf_counter=lambda: clock[0]))

    class SlowSource(GridSource):
        def at(self, indices):
            clock[0] += 100.0            # only the sampler moves the clock
            return super().at(indices)

    p = fw.load_problem("reyes2017")
    cost = estimate.pilot(p, 1, source=SlowSource(GRID, 2))
    assert cost.per_call == 0.0 and cost.seconds(1000, 10) < 1e-3


def test_the_pilot_cost_model_is_linear_in_calls_and_configurations(monkeypatch):
    """``a`` per chunk plus ``b`` per configuration: the 49 pilot configurations in one call (1.49 s)
    and in four (4.49 s) give a = 1 s, b = 10 ms; a run of 1000 in chunks of 100 is 10 a + 1000 b, over
    two processes half of that plus their start."""
    import types

    clock, runs = [0.0], []

    def fake_sweep(problem, scenario, mu=None, configurations=None):
        runs.append(len(configurations))
        clock[0] += 1.0 + 0.01 * len(configurations) if len(runs) > 1 else 50.0   # the first: compiling

    monkeypatch.setattr(estimate, "time", types.SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(estimate, "sweep", fake_sweep)
    cost = estimate.pilot(fw.load_problem("reyes2017"), 2)
    assert runs == [13, 49, 13, 12, 12, 12]          # 784 configurations: a pilot of 49, 13 first (untimed)
    assert np.isclose(cost.per_call, 1.0) and np.isclose(cost.per_configuration, 0.01)
    assert np.isclose(cost.seconds(1000, 100), 20.0) and np.isclose(cost.seconds(1000, 100, 2, 3.0), 13.0)
    assert np.isclose(cost.seconds(50, 100, 2, 3.0), 1.5)          # one chunk: one process, no start


def test_a_resumed_sweep_is_estimated_by_the_chunks_left(tmp_path, monkeypatch, capsys):
    """16 configurations at 1 per second is beyond --max-time 10 s; with 12 of them in finished
    chunks the rerun is estimated at 4 s and starts without --yes."""
    from frictionwrench.cli import main

    monkeypatch.setattr(estimate, "pilot", lambda *args, **kw: estimate.Pilot(0.0, 1.0))
    p = fw.load_problem("reyes2017")
    out = tmp_path / "g.parquet"
    argv = ["sweep", "--scenario", "1", "--grid=-135,135,90", "--chunk-size", "4", "--out", str(out),
            "--max-time", "10", "--no-progress"]
    assert main(argv) == 2 and "--yes" in capsys.readouterr().err

    def stop_after_three(done, chunks, computed, left):
        if done == 3:
            raise Stop
    with pytest.raises(Stop):
        study(p, 1, source=GridSource([-135.0, -45.0, 45.0, 135.0], 2), chunk_size=4, out=out,
              progress=stop_after_three)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "4 of them left to compute: estimated 4 s" in err
    assert out.exists()
