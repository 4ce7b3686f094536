"""``frictionwrench simulate`` and the simulation's problem-file keys."""

import json
import subprocess
import sys

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import main
from frictionwrench.io.tables import check_csv, parquet_metadata, read_parquet
from helpers import reyes_task

BASE = """
[snake]
n_links = 3
length = 0.15
mass = 1.0
inertia = 0.002
{snake}
[object]
kappa = 100
inertia = 0.2
{object}
[contact]
link = 1
{rest}
"""


def problem(tmp_path, snake="", object="", rest=""):
    path = tmp_path / "p.toml"
    path.write_text(BASE.format(snake=snake, object=object, rest=rest))
    return path


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_geometry_keys_are_read(tmp_path):
    p = fw.load_problem(problem(tmp_path, "radius = 0.01", 'shape = "box"\nsides = [0.1, 0.2]\nmu_ground = 0.3',
                                '[[obstacles]]\ntype = "half-plane"\npoint = [0, -0.3]\nnormal = [0, 2]\nmu = 0.2\n'
                                '[[obstacles]]\ntype = "segment"\na = [0.3, 0]\nb = [0.3, 0.5]\nradius = 0.01'))
    g = p.geometry
    assert g.link_radius == 0.01 and g.mu_ground == 0.3 and g.shape == fw.Box((0.1, 0.2))
    assert g.obstacles == (fw.HalfPlane((0, -0.3), (0, 1), mu=0.2), fw.Segment((0.3, 0), (0.3, 0.5), 0.01))
    assert fw.load_problem("reyes2017").geometry == fw.Geometry()


@pytest.mark.parametrize("snake, obj, rest, words", [
    ("", 'shape = "ball"', "", ["object.shape", "'ball'"]),
    ("", 'shape = "box"', "", ["object.sides", "required"]),
    ("", 'radius = -1', "", ["object.radius", "out of range"]),
    ("", 'shape = "box"\nsides = [0.1]', "", ["object.sides", "2 values"]),
    ("", 'sides = [0.1, 0.2]', "", ["object.sides", "box"]),
    ("", 'mu_ground = "a lot"', "", ["object.mu_ground", "number"]),
    ("radius = true", "", "", ["snake.radius", "number"]),
    ("", "", '[[obstacles]]\ntype = "wall"', ["obstacles[1].type", "'wall'"]),
    ("", "", '[[obstacles]]\ntype = "half-plane"\npoint = [0, 0]', ["obstacles[1]", "normal"]),
    ("", "", '[[obstacles]]\ntype = "segment"\na = [0, 0]\nb = [0, 0]', ["obstacles[1].radius", "post"]),
    ("", "", '[[obstacles]]\ntype = "segment"\na = [0, 0]\nb = [1, 0]\nmu = -1', ["obstacles[1].mu", "range"]),
    ("", "", '[[obstacles]]\ntype = "segment"\na = [0, 0]\nb = [1, 0]\ncolour = 1', ["obstacles[1]", "colour"]),
    ("", "", '[[obstacles]]\ntype = "half-plane"\npoint = [0, 0]\nnormal = [0, 0]', ["obstacles[1].normal"]),
])
def test_bad_geometry_keys_name_the_file_and_key(tmp_path, snake, obj, rest, words):
    path = problem(tmp_path, snake, obj, rest)
    with pytest.raises(fw.ProblemFileError) as err:
        fw.load_problem(path)
    assert str(path) in str(err.value)
    for w in words:
        assert w in str(err.value)


def test_simulate_json_and_tables(capsys, tmp_path):
    argv = ["simulate", "--joints=-135,-135", "--tau", "0.05,-0.02", "--duration", "0.2", "--dt", "1e-3",
            "--no-progress", "--json"]
    code, out, _ = run(capsys, *argv, "--out", str(tmp_path / "t.parquet"))
    assert code == 0
    data = json.loads(out)
    task = reyes_task()
    tr = fw.simulate(task, task.snake.configuration(np.radians([-135, -135])), [0.05, -0.02], 0.2, 1e-3)
    assert data["final_object_pose"]["y"] == tr.object_pose[-1, 1]
    assert data["energy"]["balance_error"] <= 1e-14
    cols = read_parquet(tmp_path / "t.parquet")
    assert np.array_equal(cols["object_y"], tr.object_pose[:, 1]) and np.array_equal(cols["t"], tr.t)
    meta = parquet_metadata(tmp_path / "t.parquet")
    assert meta["summary"]["steps"] == 200 and meta["columns"]["states"] == tr.state_names
    code, _, _ = run(capsys, *argv, "--out", str(tmp_path / "t.csv"))
    assert code == 0 and check_csv(tmp_path / "t.csv")["summary"]["steps"] == 200


def test_simulate_plot_and_animation(capsys, tmp_path):
    code, out, err = run(capsys, "simulate", "--tau", "0.05,-0.02", "--duration", "0.1", "--no-progress",
                         "--plot", str(tmp_path / "p.png"), "--animate", str(tmp_path / "a.gif"), "--fps", "50")
    assert code == 0 and "moved" in out and "wrote" in err
    from PIL import Image

    gif = Image.open(tmp_path / "a.gif")
    assert gif.n_frames == 6 and gif.size[0] > 100
    assert Image.open(tmp_path / "p.png").size[1] > 500


@pytest.mark.parametrize("extra, words", [
    (["--tau", "0.1"], "--tau needs 2"),
    ([], "exactly one of --tau"),
    (["--tau", "0,0", "--theta", "0.2"], "theta"),
    (["--tau", "0,0", "--out", "x.txt"], ".parquet or .csv"),
    (["--tau", "0,0", "--animate", "x.png"], ".gif or .mp4"),
    (["--tau", "0,0", "--dt", "0.3"], "whole number"),
])
def test_simulate_bad_input_exits_2(capsys, tmp_path, extra, words):
    code, _, err = run(capsys, "simulate", "--duration", "0.1", *extra)
    assert code == 2 and words in err


def test_tau_table(capsys, tmp_path):
    path = tmp_path / "tau.csv"
    path.write_text("t,tau1,tau2\n0,0.05,-0.02\n1,0.05,-0.02\n")
    a = json.loads(run(capsys, "simulate", "--tau-table", str(path), "--duration", "0.05", "--json")[1])
    b = json.loads(run(capsys, "simulate", "--tau", "0.05,-0.02", "--duration", "0.05", "--json")[1])
    assert a["final_object_pose"] == b["final_object_pose"]


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_issue_command_runs(tmp_path):
    """The "done when" command of issue 26, in a child process."""
    cmd = [sys.executable, "-m", "frictionwrench", "simulate", "--problem", "reyes2017", "--joints=-135,-135",
           "--tau", "0.05,-0.02", "--duration", "1", "--dt", "1e-3", "--out", "push.parquet", "--animate",
           "push.gif", "--json"]
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["steps"] == 1000 and data["final_time"] == 1.0
    assert (tmp_path / "push.parquet").stat().st_size > 0 and (tmp_path / "push.gif").stat().st_size > 0
