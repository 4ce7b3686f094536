"""The command line: the JSON contract, negative values, clear errors."""

import json

import numpy as np
import pytest

from frictionwrench import ContactSystem, maxima, solve_contact
from frictionwrench.cli import main
from helpers import reyes_task


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_json_contract_and_values(capsys):
    code, out, _ = run(capsys, "solve", "--problem", "reyes2017", "--joints=-135,-135", "--scenario", "2",
                       "--tau", "0.01,-0.02", "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("lambda", "a_obj", "lambda_norm2", "a_obj_norm2", "f_norm2", "contact", "wheels", "kkt_residual"):
        assert key in data
    task = reyes_task()
    sol = solve_contact(ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 2),
                        [0.01, -0.02])
    np.testing.assert_allclose(data["lambda"], sol.lam, rtol=1e-15)
    assert data["contact"] == "active" and data["wheels"] == ["stick", "stick"]
    assert len(data["a_obj"]) == 3 and data["kkt_residual"] < 1e-15
    assert data["rows"] == ["contact", "wheel 2", "wheel 3"] and len(data["rows"]) == len(data["lambda"])


def test_solve_json_names_every_row_with_friction_at_the_contact(capsys):
    data = json.loads(run(capsys, "solve", "--tau", "1,0.5", "--mu-object", "0.3", "--json")[1])
    assert data["rows"] == ["contact n", "contact t", "wheel 2", "wheel 3"] and len(data["lambda"]) == 4


def test_a_snake_without_wheels_is_said_so(capsys, tmp_path):
    """``[wheels] links = []`` (issue 29: accepted silently, the output still said mu_s = 0.2)."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "problems" / "reyes2017.toml").read_text()
    path = tmp_path / "nowheels.toml"
    path.write_text(text.replace("# links = [2, 3]", "links = []").replace("mu = 0.1", "mu = 0.2"))
    code, out, err = run(capsys, "maxima", "--problem", str(path), "--json")
    data = json.loads(out)
    assert code == 0 and data["mu"] is None and data["wheels"] == []
    assert err.count("warning") == 1 and "no wheels" in err and "scenario 2 then equals scenario 1" in err
    assert data["scenarios"]["2"]["psi_max"] == data["scenarios"]["1"]["psi_max"]
    code, out, err = run(capsys, "maxima", "--problem", str(path), "--scenario", "2")
    assert "no wheels" in out and "mu_s" not in out
    import frictionwrench as fw
    from frictionwrench.errors import FrictionWrenchWarning

    with pytest.warns(FrictionWrenchWarning, match="no wheels"):
        assert fw.load_problem(path).task.wheel_links == ()


def test_negative_values_in_both_forms(capsys):
    a = run(capsys, "solve", "--joints", "-135,-135", "--tau", "-0.05,0.01", "--json")[1]
    b = run(capsys, "solve", "--joints=-135,-135", "--tau=-0.05,0.01", "--json")[1]
    assert json.loads(a) == json.loads(b)
    assert json.loads(a)["contact"] == "separated"


def test_maxima_json_contract(capsys):
    """One shape with or without --scenario: {"scenarios": {"1": {...}, ...}} plus the configuration."""
    code, out, _ = run(capsys, "maxima", "--problem", "reyes2017", "--joints=-135,-135", "--scenario", "1", "--json")
    one = json.loads(out)
    code_all, out, _ = run(capsys, "maxima", "--problem", "reyes2017", "--joints=-135,-135", "--json")
    every = json.loads(out)
    assert code == code_all == 0 and set(one) == set(every) == {"problem", "joints_deg", "mu", "wheels", "ground",
                                                                "scenarios"}
    assert one["ground"] is None          # wheels (tests/test_ground.py: a ground)
    assert list(one["scenarios"]) == ["1"] and list(every["scenarios"]) == ["1", "2", "3"]
    assert one["scenarios"]["1"] == every["scenarios"]["1"]
    assert one["joints_deg"] == [-135.0, -135.0] and one["mu"] == 0.1 and one["wheels"] == [2, 3]
    data = one["scenarios"]["1"]
    assert data["method"] == "eigen"
    task = reyes_task()
    m = maxima(ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 1))
    assert data["psi_max"] == pytest.approx(m.psi_max, rel=1e-15)
    assert data["omega_max"] == pytest.approx(m.omega_max, rel=1e-15)
    assert len(data["tau_psi_max"]) == 2 and len(data["tau_omega_max"]) == 2


def test_human_readable_summaries(capsys):
    code, out, _ = run(capsys, "maxima")
    assert code == 0 and "Psi_max" in out and out.count("eigen") == 2 and "piecewise" in out
    code, out, _ = run(capsys, "solve", "--tau", "0.01,0.01", "--mu", "0.5", "--base", "1,2,30")
    assert code == 0 and "lambda" in out


@pytest.mark.parametrize("argv, words", [
    (["solve", "--tau", "0.1"], ["--tau", "2"]),
    (["solve", "--tau", "0.1,nan"], ["--tau", "finite"]),
    (["solve", "--tau", "0.1,0.1", "--joints=1_0,0"], ["--joints", "'1_0' is not one"]),
    (["solve", "--tau", "0x10,0"], ["--tau", "'0x10' is not one"]),
    (["solve", "--tau", "0.1,0.1", "--mu", "0.1,0.2"], ["--mu", "one value"]),
    (["solve", "--tau", "0.1,0.1", "--joints=400,0"], ["--joints", "-360 .. 360 deg"]),
    (["solve", "--tau", "0.1,0.1", "--problem", ""], ["problem", "name or a path"]),
    (["solve", "--tau", "0.1,0.1", "--joints", "1,2,3"], ["--joints", "2"]),
    (["solve", "--tau", "0.1,x"], ["--tau", "numbers"]),
    (["solve", "--tau", "0.1,0.1", "--mu=-1"], ["--mu", ">= 0"]),
    (["solve", "--tau", "0.1,0.1", "--problem", "nope"], ["unknown problem", "reyes2017"]),
    (["maxima", "--problem", "missing.toml"], ["does not exist"]),
])
def test_bad_input_names_the_argument(capsys, argv, words):
    code, _, err = run(capsys, *argv)
    assert code == 2
    for word in words:
        assert word in err


def test_bad_scenario_is_rejected(capsys):
    with pytest.raises(SystemExit):
        main(["solve", "--tau", "0,0", "--scenario", "4"])
    assert "must be 1, 2 or 3" in capsys.readouterr().err
