"""Chunked studies in process: chunk independence, Parquet and CSV output, resume, changed inputs, guards."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import main
from frictionwrench.errors import InputError
from frictionwrench.io.tables import check_csv, parquet_metadata, read_parquet
from frictionwrench.studies import read_sweep, write_sweep
from frictionwrench.studies.distributed import study
from frictionwrench.studies.sampling import GridSource, SampleSource

GRID = [-135.0, -60.0, 15.0, 90.0]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def problem():
    return fw.load_problem("reyes2017")


@pytest.fixture(scope="module")
def reference(problem):
    return fw.sweep(problem, 2, grid_deg=GRID).columns()


def assert_same(got, want):
    assert list(got) == list(want)
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


@pytest.mark.parametrize("chunk_size", [1, 5, 16])
def test_chunks_do_not_change_the_numbers(problem, reference, chunk_size):
    """Scenario 2 (sampled maxima, batched solves) gives bit-identical columns in any chunks."""
    r = study(problem, 2, source=GridSource(GRID, 2), chunk_size=chunk_size)
    assert (r.configurations, r.chunks, r.chunks_reused) == (16, -(-16 // chunk_size), 0)
    assert r.scheduler == "in-process"
    assert_same(r.columns, reference)


def test_chunks_do_not_change_the_numbers_with_4_joints():
    p = fw.load_problem("reyes2017_4joint")
    src = SampleSource(12, "random", 9, [-135.0] * 4, [135.0] * 4)
    whole = fw.sweep(p, 2, configurations=src.configurations(0, 12)).columns()
    for chunk_size in (1, 5):
        assert_same(study(p, 2, source=src, chunk_size=chunk_size).columns, whole)


def test_samples_have_the_grid_columns():
    p = fw.load_problem("reyes2017_4joint")
    src = SampleSource(40, "halton", 2, [-135.0] * 4, [135.0] * 4)
    r = study(p, 1, source=src, chunk_size=9)
    assert_same(r.columns, fw.sweep(p, 1, configurations=src.configurations(0, 40)).columns())


def test_parquet_holds_table_and_metadata(problem, reference, tmp_path):
    out = tmp_path / "s.parquet"
    r = study(problem, 2, source=GridSource(GRID, 2), chunk_size=6, out=out)
    assert r.out == out and os.listdir(tmp_path) == ["s.parquet"]          # the work directory is gone
    assert_same(read_parquet(out), reference)
    meta = parquet_metadata(out)
    assert meta["problem"]["toml"] == Path(problem.source).read_text()
    assert meta["options"]["scenario"] == 2 and meta["options"]["mu"] == problem.task.mu
    assert meta["options"]["source"] == {"kind": "grid", "values_deg": GRID, "n_joints": 2}
    assert meta["options"]["chunks"] == 3 and meta["versions"]["pyarrow"]
    assert meta["columns"]["psi_max_W_per_s"] == "W/s" and meta["columns"]["phi_1_deg"] == "deg"
    assert meta["columns"]["tau_psi_max_2_Nm"] == "N m" and meta["columns"]["com_angle_deg"] == "deg"


def test_csv_and_json_cannot_be_mistaken(problem, reference, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    study(problem, 2, source=GridSource(GRID, 2), chunk_size=7, out=a)
    assert_same(read_sweep(a), reference)
    assert check_csv(a)["options"]["chunk_size"] == 7
    write_sweep(fw.sweep(problem, 1, grid_deg=GRID), b)
    assert check_csv(b)["options"]["scenario"] == 1
    (tmp_path / "b.json").write_text((tmp_path / "a.json").read_text())   # a JSON of another run
    with pytest.raises(InputError, match="different runs"):
        check_csv(b)


class Stop(Exception):
    pass


def stop_after(n):
    def progress(done, chunks, computed, left):
        if computed >= n:
            raise Stop
    return progress


def test_interrupted_run_resumes_and_changed_inputs_reuse_nothing(problem, reference, tmp_path):
    out = tmp_path / "s.parquet"
    with pytest.raises(Stop):
        study(problem, 2, source=GridSource(GRID, 2), chunk_size=3, out=out, progress=stop_after(6))
    assert not out.exists()
    [work] = [d for d in tmp_path.iterdir()]
    assert len(list(work.glob("*.npz"))) == 2
    # another mu: other inputs, another work directory, nothing reused
    other = study(problem, 2, mu=0.3, source=GridSource(GRID, 2), chunk_size=3, out=out)
    assert other.chunks_reused == 0
    assert not np.array_equal(read_parquet(out)["psi_max_W_per_s"], reference["psi_max_W_per_s"])
    assert os.listdir(tmp_path) == ["s.parquet"]      # the completed run removes the stale work directory
    with pytest.raises(Stop):
        study(problem, 2, source=GridSource(GRID, 2), chunk_size=3, out=out, progress=stop_after(6))
    again = study(problem, 2, source=GridSource(GRID, 2), chunk_size=3, out=out)
    assert (again.chunks, again.chunks_reused) == (6, 2)
    assert_same(read_parquet(out), reference)


def _damage(kind, work):
    """Damage chunk 1 of the work directory ``work`` (chunk 2 for a swap) as a crash, a full disk or
    a careless hand might."""
    f1, f2 = work / "000000001.npz", work / "000000002.npz"
    if kind == "truncated":
        with open(f1, "r+b") as f:
            f.truncate(50)
    elif kind == "garbage":
        f1.write_bytes(np.random.default_rng(1).bytes(300))
    elif kind == "empty":
        f1.write_bytes(b"")
    elif kind == "text":
        f1.write_text("psi_max 1.0\n")
    elif kind == "other columns":
        np.savez(f1, x=np.zeros(3))
    elif kind == "a folder":
        f1.unlink()
        f1.mkdir()
    elif kind == "one row short":
        data = dict(np.load(f1))
        np.savez(f1, **{k: v[:-1] if v.ndim == 1 and not k.startswith("__") else v for k, v in data.items()})
    elif kind == "swapped":
        tmp = work / "x"
        f1.rename(tmp), f2.rename(f1), tmp.rename(f2)


@pytest.mark.parametrize("kind", ["truncated", "garbage", "empty", "text", "other columns", "a folder",
                                  "one row short", "swapped"])
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_damaged_chunk_is_computed_again(problem, reference, tmp_path, kind, suffix):
    """Issue 29: a resumed study trusted whatever lay in its work directory (tracebacks, or a table
    that differed from an uninterrupted run); a chunk is reused only when it reads back whole, with
    its own index, range, columns and digest."""
    out = tmp_path / f"s{suffix}"
    with pytest.raises(Stop):
        study(problem, 2, source=GridSource(GRID, 2), chunk_size=3, out=out, progress=stop_after(9))
    [work] = [d for d in tmp_path.iterdir() if d.name.endswith(".chunks")]
    assert len(list(work.glob("*.npz"))) == 3
    _damage(kind, work)
    again = study(problem, 2, source=GridSource(GRID, 2), chunk_size=3, out=out)
    assert again.chunks_reused == (2 if kind != "swapped" else 1)
    assert_same(read_parquet(out) if suffix == ".parquet" else read_sweep(out), reference)
    assert sorted(os.listdir(tmp_path)) == sorted([out.name] + (["s.json"] if suffix == ".csv" else []))


def test_a_second_run_on_the_same_output_is_refused(problem, tmp_path):
    """Two studies writing one ``out`` raced (FileNotFoundError, work folders left behind); the
    second now stops at once, naming the file, and leaves the first's files as they are."""
    from frictionwrench.errors import OutputError
    from frictionwrench.io.output import output_lock

    out = tmp_path / "s.csv"
    with output_lock(out):
        with pytest.raises(OutputError, match="another frictionwrench run"):
            study(problem, 2, source=GridSource(GRID, 2), chunk_size=3, out=out)
        assert [p.name for p in tmp_path.iterdir()] == [".s.csv.lock"]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.subprocess
def test_two_commands_on_one_output_one_wins_one_is_refused(tmp_path):
    argv = ["sweep", "--scenario", "2", "--grid=-135,135,30", "--chunk-size", "4", "--out", "t.csv", "--no-progress",
            "--yes"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = [subprocess.Popen([sys.executable, "-m", "frictionwrench.cli", *argv], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [p.communicate() + (p.returncode,) for p in procs]
    codes = sorted(r[2] for r in results)
    refused = [r for r in results if r[2] == 2]
    assert codes in ([0, 0], [0, 2]), results           # (the second may start after the first ended)
    assert all("is being written by another frictionwrench run" in r[1] and "Traceback" not in r[1]
               for r in refused)
    assert sorted(os.listdir(tmp_path)) == ["t.csv", "t.json"]
    check_csv(tmp_path / "t.csv")


def test_stale_part_files_of_a_killed_write_are_removed(problem, reference, tmp_path):
    """A SIGKILL during the final write leaves ``.s.csv.XXXX.part`` (and of its JSON); the next run removes them."""
    out = tmp_path / "s.csv"
    for name in (".s.csv.abc123.part", ".s.json.def456.part"):
        (tmp_path / name).write_text("half a table")
    study(problem, 2, source=GridSource(GRID, 2), chunk_size=7, out=out)
    assert sorted(os.listdir(tmp_path)) == ["s.csv", "s.json"]
    assert_same(read_sweep(out), reference)


def test_killed_process_resumes_with_the_same_result(tmp_path):
    """A sweep process killed with SIGKILL mid-run; the same command reuses its finished chunks."""
    p = fw.load_problem("reyes2017")
    argv = ["sweep", "--scenario", "2", "--grid=-135,135,25", "--chunk-size", "4", "--out", "k.parquet",
            "--no-progress", "--json"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "frictionwrench.cli", *argv], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    chunks = lambda: list(tmp_path.glob(".k.parquet.*.chunks/*.npz"))  # noqa: E731
    deadline = time.monotonic() + 300.0
    while len(chunks()) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = len(chunks())
    assert not (tmp_path / "k.parquet").exists() and finished >= 3
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        assert main(argv) == 0
    finally:
        os.chdir(cwd)
    values = np.arange(-135.0, 136.0, 25.0)
    want = fw.sweep(p, 2, grid_deg=values).columns()
    assert_same(read_parquet(tmp_path / "k.parquet"), want)
    assert parquet_metadata(tmp_path / "k.parquet")["options"]["configurations"] == len(values) ** 2


def test_cli_summary_and_guard(capsys, tmp_path):
    out = tmp_path / "g.parquet"
    code = main(["sweep", "--problem", "reyes2017_4joint", "--scenario", "1", "--samples", "300", "--seed", "5",
                 "--chunk-size", "64", "--out", str(out), "--json"])
    o, err = capsys.readouterr()
    assert code == 0
    data = json.loads(o)
    assert set(data) == {"out", "configurations", "chunks", "chunks_reused", "seconds", "scheduler"}
    assert (data["configurations"], data["chunks"], data["chunks_reused"]) == (300, 5, 0)
    assert "sweep of 300 configurations in 5 chunk(s)" in err and "estimated" in err
    assert "chunks 5/5" in err and "configurations/s" in err and "left" in err
    assert read_parquet(out)["phi_1_deg"].shape == (300,)
    # beyond --max-time: refused without --yes, before anything is written
    code = main(["sweep", "--scenario", "2", "--out", str(tmp_path / "r.csv"), "--max-time", "1e-6"])
    _, err = capsys.readouterr()
    assert code == 2 and "--yes" in err and not (tmp_path / "r.csv").exists()
    code = main(["sweep", "--scenario", "1", "--grid=-135,135,90", "--out", str(tmp_path / "r.csv"),
                 "--max-time", "1e-6", "--yes"])
    assert code == 0 and (tmp_path / "r.csv").exists()
    capsys.readouterr()
    code = main(["sweep", "--scenario", "1", "--seed", "3", "--out", str(tmp_path / "x.csv")])
    assert code == 2 and "--samples" in capsys.readouterr().err


def test_no_dask_without_scheduler(tmp_path):
    code = ("import sys; from frictionwrench.cli import main; "
            f"main(['sweep', '--scenario', '2', '--grid=-135,135,90', '--out', {str(tmp_path / 'p.csv')!r}]); "
            "print(sorted(m for m in ('dask', 'distributed', 'pyarrow') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_read_sweep_refuses_a_csv_and_json_of_different_runs(problem, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    write_sweep(fw.sweep(problem, 1, grid_deg=GRID), a)
    write_sweep(fw.sweep(problem, 3, grid_deg=GRID), b)
    assert read_sweep(a)["psi_max_W_per_s"].shape == (len(GRID) ** 2,)
    b.with_suffix(".json").replace(a.with_suffix(".json"))      # a's CSV beside b's metadata
    with pytest.raises(InputError, match="different runs"):
        read_sweep(a)
