"""``frictionwrench wrenchset``: the JSON contract, agreement with the Python API, plots, errors."""

import json

import numpy as np
import pytest

from frictionwrench import ContactSystem
from frictionwrench.cli import main
from frictionwrench.wrenchsets import compute_ellipsoid, compute_static_polytope, compute_torque_polytope
from helpers import reyes_task

FIG1 = ["--problem", "reyes2017", "--joints=-135,-135"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def fig1(scenario):
    task = reyes_task()
    return ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), scenario)


def test_ellipsoid_contract(capsys):
    code, out, _ = run(capsys, "wrenchset", *FIG1, "--scenario", "3", "--set", "ellipsoid",
                       "--map", "object-wrench", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["set"] == "ellipsoid"
    E = compute_ellipsoid(fig1(3), "object-wrench")
    np.testing.assert_allclose(data["center"], np.zeros(3), atol=0)
    np.testing.assert_allclose(data["shape"], E.shape, rtol=1e-15, atol=1e-18)
    np.testing.assert_allclose(data["semi_axes"], E.semi_axes, rtol=1e-15)
    assert data["volume"] == 0.0 and data["dimension"] == 1 and "1-dimensional" in data["note"]


@pytest.mark.parametrize("extra", [[], ["--tau-min=-0.02,-0.05"]])
def test_polytope_contract(capsys, extra):
    code, out, _ = run(capsys, "wrenchset", *FIG1, "--scenario", "2", "--set", "polytope",
                       "--map", "lambda", "--tau-max", "0.05,0.05", *extra, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["set"] == "polytope"
    for key in ("vertices", "halfspaces", "volume", "dimension"):
        assert key in data
    tau_min = [-0.02, -0.05] if extra else None
    T = compute_torque_polytope(fig1(2), tau_max=[0.05, 0.05], tau_min=tau_min, map="lambda")
    np.testing.assert_allclose(data["vertices"], T.hull.vertices, rtol=1e-15, atol=1e-18)
    A, b = np.array(data["halfspaces"]["A"]), np.array(data["halfspaces"]["b"])
    assert np.all(np.array(data["vertices"]) @ A.T <= b + 1e-12) and data["dimension"] == 3
    assert data["volume"] == pytest.approx(T.hull.volume, rel=1e-15)


def test_static_contract(capsys):
    code, out, _ = run(capsys, "wrenchset", *FIG1, "--set", "static", "--tau-max", "0.05,0.05", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["set"] == "static" and data["scenario"] == 2
    P = compute_static_polytope(fig1(2), tau_max=0.05)
    np.testing.assert_allclose(data["vertices"], P.vertices, atol=1e-15)
    assert data["dimension"] == 1 and data["volume"] == 0.0
    assert len(data["halfspaces"]["A"]) == 2 and len(data["equalities"]["A"]) == 2


def test_plot_and_human_readable(capsys, tmp_path):
    path = tmp_path / "sets.png"
    code, out, _ = run(capsys, "wrenchset", *FIG1, "--set", "polytope", "--map", "lambda", "--tau-max", "0.3",
                       "--plot", str(path))
    assert code == 0 and "union of 14 pieces" in out and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, _ = run(capsys, "wrenchset", *FIG1, "--scenario", "1", "--set", "ellipsoid", "--plot",
                       str(tmp_path / "e.png"))
    assert code == 0 and "semi-axes" in out and (tmp_path / "e.png").exists()


@pytest.mark.parametrize("argv, words", [
    (["--set", "polytope"], ["--set polytope needs --tau-max"]),
    (["--set", "static", "--tau-max", "0.1,0.1,0.1"], ["--tau-max", "1 or 2"]),
    (["--set", "polytope", "--tau-max", "0.1", "--tau-min", "0.2"], ["tau_min must be < tau_max"]),
    (["--set", "ellipsoid", "--tau-max", "0.1"], ["--tau-max", "torque ellipsoid"]),
    (["--set", "ellipsoid", "--scenario", "2"], ["scenario 2", "ellipsoids need scenario 1, 3"]),
    (["--set", "static", "--tau-max", "0.1", "--map", "object-acceleration"], ["immovable"]),
])
def test_bad_input_names_the_argument(capsys, argv, words):
    code, _, err = run(capsys, "wrenchset", *FIG1, *argv)
    assert code == 2
    for word in words:
        assert word in err


def test_unknown_set_or_map_is_rejected(capsys):
    for argv in (["--set", "box"], ["--set", "ellipsoid", "--map", "force"]):
        with pytest.raises(SystemExit):
            main(["wrenchset", *argv])
        assert "invalid choice" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["wrenchset", "--set", "ellipsoid", "--scenario", "3", "--plot", "out.xyz"],
    ["continuation", "--plot", "curves.txt"],
])
def test_plot_needs_a_figure_suffix(argv, capsys, tmp_path):
    from frictionwrench.cli import main

    argv = [a if not a.startswith(("out.", "curves.")) else str(tmp_path / a) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--plot" in err and ".png" in err and not list(tmp_path.iterdir())
