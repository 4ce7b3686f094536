"""Posture optimization against the grid maxima of the paper's robots, and the maxima command's value."""

import json

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import main
from frictionwrench.errors import InputError
from frictionwrench.studies.optimize import diverse_best, optimize_posture


@pytest.mark.parametrize("name, scenario, objective", [
    ("reyes2017", 1, "psi"), ("reyes2017", 1, "omega"), ("reyes2017", 3, "psi"), ("reyes2017", 3, "omega"),
    ("reyes2017_4joint", 1, "psi")])
def test_optimum_reaches_the_best_grid_point(name, scenario, objective):
    """The grid (10 deg for 2 joints, 30 deg for 4) is an independent search of the same range."""
    p = fw.load_problem(name)
    grid = fw.sweep(p, scenario)
    best = (grid.psi_max if objective == "psi" else grid.omega_max).max()
    o = optimize_posture(p, scenario, objective)
    assert o.value >= best * (1 - 1e-12)
    assert np.all(np.abs(o.joints_deg) <= 135.0)
    assert o.value == (o.psi_max if objective == "psi" else o.omega_max)


def test_scenario_2_reaches_the_coarse_grid():
    p = fw.load_problem("reyes2017")
    values = np.arange(-135.0, 136.0, 30.0)
    best = fw.sweep(p, 2, grid_deg=values).omega_max.max()
    o = optimize_posture(p, 2, "omega", starts=3, design=32)
    assert o.value >= best


def test_workers_without_a_scheduler_are_refused_before_anything_runs(capsys):
    """The posture search runs in this process without --scheduler: --workers is refused by name,
    before the estimate (not as the error of a chunked sweep the user never asked for)."""
    assert main(["optimize", "--workers", "1"]) == 2
    out, err = capsys.readouterr()
    assert "--workers 1 of the posture search needs --scheduler local" in err
    assert "chunked sweep" not in err and "estimated" not in err and out == ""


def test_cli_value_is_the_maxima_command_value(capsys):
    assert main(["optimize", "--scenario", "3", "--objective", "omega", "--starts", "2", "--json"]) == 0
    o, err = capsys.readouterr()
    data = json.loads(o)
    assert set(data) == {"joints", "value", "objective", "psi_max", "omega_max", "evaluations", "seconds"}
    assert "optimization: 64 design samples, 2 local searches" in err and "estimated" in err
    joints = ",".join(repr(v) for v in data["joints"])
    assert main(["maxima", "--scenario", "3", f"--joints={joints}", "--json"]) == 0
    m = json.loads(capsys.readouterr()[0])["scenarios"]["3"]
    assert (data["value"], data["psi_max"], data["omega_max"]) == (m["omega_max"], m["psi_max"], m["omega_max"])
    assert data["objective"] == "omega" and data["evaluations"] > 64


def test_starts_are_spread_out():
    pts = np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 1.0], [0.0, 1.0]])
    vals = np.array([4.0, 3.0, 2.0, 1.0])
    np.testing.assert_array_equal(diverse_best(pts, vals, 3, np.zeros(2), np.ones(2)), [0, 2, 3])
    np.testing.assert_array_equal(diverse_best(pts, vals, 4, np.zeros(2), np.ones(2)), [0, 2, 3, 1])


def test_bad_arguments():
    p = fw.load_problem("reyes2017")
    with pytest.raises(InputError, match="objective"):
        optimize_posture(p, 1, "force")
    with pytest.raises(InputError, match="starts"):
        optimize_posture(p, 1, starts=0)
    with pytest.raises(InputError, match="within"):
        optimize_posture(p, 1, design=[[0.0, 200.0]])


def test_the_reported_posture_is_the_best_candidate_by_maxima(monkeypatch):
    """The searches rank by the sweep's values; the posture reported is the candidate (a search's
    end or the best design sample) that maxima itself rates best. A search value that ranks
    postures in reverse stands in for sweep settings that rank them otherwise than maxima's
    defaults."""
    from frictionwrench.studies import optimize

    true = optimize._objective_values
    monkeypatch.setattr(optimize, "_objective_values", lambda *args: -true(*args))
    p = fw.load_problem("reyes2017")
    o = optimize_posture(p, 1, "omega", starts=3)
    candidates = [r["joints"] for r in o.starts] + [o.starts[0]["start"]]
    values = [fw.maxima(fw.ContactSystem.assemble(p.task, p.task.snake.configuration(np.radians(c)), 1)).omega_max
              for c in candidates]
    assert max(values) > min(values)
    assert o.value == max(values) and o.value == o.omega_max
    np.testing.assert_array_equal(o.joints_deg, candidates[int(np.argmax(values))])
