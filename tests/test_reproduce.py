"""The reproduction: every file written, figures drawn without a display, the summary's numbers."""

import json

import numpy as np
import pytest

from frictionwrench.cli import main
from frictionwrench.studies import STEPS, reproduce, torque_map
from frictionwrench.studies.summary import summary_table

GRIDS = {"2joint": [-135.0, 0.0, 135.0], "4joint": [-135.0, 135.0]}
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    pytest.importorskip("matplotlib")
    out = tmp_path_factory.mktemp("reproduction")
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("DISPLAY", raising=False)
        mp.setenv("MPLBACKEND", "TkAgg")   # an interactive default must not matter: figures use Agg
        ctx = reproduce(out, grids=GRIDS, map_points=41)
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
    assert set(meta["options"]["timings_s"]) == {s.name for s in STEPS} | {"total"}
    assert not [p for p in out.rglob("*.part")]
    assert len(ctx.sweeps["2joint", 1]) == 9 and len(ctx.sweeps["4joint", 2]) == 16


def test_mu_crit_map_is_written_and_matches_the_exact_coefficient(run):
    from frictionwrench import ContactSystem, critical_friction, load_problem

    out, _ = run
    rows = (out / "mu_crit.csv").read_text().splitlines()
    assert rows[0].startswith("joint_1_deg,joint_2_deg,com_r_m,com_angle_deg,mu_crit") and len(rows) == 1 + 9
    task = load_problem("reyes2017").task
    for row in rows[1:]:
        j1, j2, _, _, mu = (float(v) for v in row.split(",")[:5])
        q = task.snake.configuration(np.radians([j1, j2]))
        assert mu == pytest.approx(critical_friction(ContactSystem.assemble(task, q, 3)).mu_crit, rel=1e-11)
    assert "## Friction: the critical coefficient mu_crit" in (out / "summary.md").read_text()


def test_summary_states_the_table_and_the_findings(run):
    out, ctx = run
    text = (out / "summary.md").read_text()
    for key in ("2joint", "4joint"):
        table = summary_table([ctx.sweeps[key, s] for s in (1, 2, 3)])
        assert table in text
    s1 = ctx.sweeps["2joint", 1]
    assert f"| 1 | {s1.psi_max.min():.4g} | {s1.psi_max.mean():.4g} | {s1.psi_max.max():.4g} |" in text
    for finding in ("1. *The passive wheels change", "2. *... but the object's acceleration",
                    "3. *A COM close to the object", "4. *Fig. 1(d)-(e)*", "6. *Fig. 2(e), 4 joints*"):
        assert finding in text
    assert text.count("**supported**") + text.count("**not supported**") == 3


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
    assert len(data["files"]) == 6 + 7 + 2 + 1 and (tmp_path / "r" / "summary.md").is_file()


def test_missing_matplotlib_is_a_clear_error_before_any_work(tmp_path, capsys, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ImportError("No module named 'matplotlib'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    code = main(["reproduce", "--out", str(tmp_path / "r"), "--quick", "--no-progress"])
    assert code == 2
    assert "frictionwrench[plot]" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
