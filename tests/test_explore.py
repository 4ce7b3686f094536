"""The explorer's numbers (frictionwrench.explore): each one is the library's own call at the page's
posture, the commands the page copies print the same numbers, the drawing is to scale, and the
page (Bokeh) updates when a control moves. The browser test is tests/test_explore_browser.py."""

import base64
import json
import urllib.request
from dataclasses import replace

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import main
from frictionwrench.errors import InputError
from frictionwrench.explore import Explorer, Settings
from frictionwrench.explore.drawing import PROJECTIONS, ellipse_outline, snake_drawing
from frictionwrench.explore.report import commands, table_html, to_dict


@pytest.fixture(scope="module")
def paper():
    return Explorer(fw.load_problem("reyes2017"), "reyes2017")


def library_maxima(task, joints_deg, scenario):
    q = task.snake.configuration(np.radians(joints_deg))
    return fw.maxima(fw.ContactSystem.assemble(task, q, scenario))


@pytest.mark.parametrize("joints, scenario, mu, mu_o", [((-135.0, -135.0), 2, 0.1, 0.0), ((40.0, -70.0), 1, 0.1, 0.0),
                                                       ((10.0, 95.0), 3, 0.05, 0.0), ((-60.0, 30.0), 2, 0.07, 0.3)])
def test_the_numbers_are_the_library_calls(paper, joints, scenario, mu, mu_o):
    view = paper.view(Settings(joints, scenario, mu, mu_o, direction_deg=33.0))
    task = paper.problem.task.with_(mu=mu).with_mu_object(mu_o)
    for s in (1, 2, 3):
        assert view.posture.maxima[s].to_dict() == library_maxima(task, joints, s).to_dict()
    system = fw.ContactSystem.assemble(task, task.snake.configuration(np.radians(joints)), scenario)
    assert view.posture.critical.mu_crit == fw.critical_friction(
        fw.ContactSystem.assemble(task, system.q, 3)).mu_crit
    # the chosen torque: on the ellipse's boundary, along the direction, solved by solve_contact
    assert view.tau @ system.W @ view.tau == pytest.approx(1.0, rel=1e-12)
    assert np.degrees(np.arctan2(view.tau[1], view.tau[0])) == pytest.approx(33.0, abs=1e-9)
    np.testing.assert_array_equal(view.solution.lam, fw.solve_contact(system, view.tau).lam)
    np.testing.assert_allclose(view.wrench, system.G @ view.solution.lam, rtol=1e-15)


def test_the_ellipse_grid_and_the_maximizers(paper):
    view = paper.view(Settings((40.0, -70.0), 2, 0.1))
    e, system = view.ellipse, view.ellipse.system
    m = view.posture.maxima[2]
    np.testing.assert_allclose(e.markers["Psi_max"], m.tau_psi_max, rtol=1e-12)     # 2 joints: the torques
    rng = np.random.default_rng(7)
    inside = np.argwhere(np.isfinite(e.images["lambda_norm2"]))
    for row, col in inside[rng.choice(len(inside), 5, replace=False)]:
        tau = np.array([e.x[col], e.y[row]])
        sol = fw.solve_contact(system, tau)
        assert e.images["lambda_norm2"][row, col] == pytest.approx(sol.lambda_norm2, rel=1e-12)
        assert e.images["a_obj_norm2"][row, col] == pytest.approx(sol.a_obj_norm2, rel=1e-12)
    X, Y = np.meshgrid(e.x, e.y)
    outside = np.einsum("...i,ij,...j->...", np.stack([X, Y], -1), system.W, np.stack([X, Y], -1)) > 1
    assert np.all(np.isnan(e.images["lambda_norm2"][outside]))
    # the largest value on the grid is below Psi_max's certified bound
    assert np.nanmax(e.images["lambda_norm2"]) <= m.psi_max_upper * (1 + 1e-12)


def test_a_4_joint_plane_holds_both_maximizers():
    explorer = Explorer(fw.load_problem("reyes2017_4joint"))
    view = explorer.view(explorer.defaults(scenario=3, joints_deg=(30.0, -60.0, 90.0, -30.0)))
    e, m, W = view.ellipse, view.posture.maxima[3], view.ellipse.system.W
    np.testing.assert_allclose(e.basis.T @ W @ e.basis, np.eye(2), atol=1e-12)      # the unit disc
    for name, tau in (("Psi_max", m.tau_psi_max), ("Omega_max", m.tau_omega_max)):
        np.testing.assert_allclose(e.basis @ e.markers[name], tau, atol=1e-12 * np.abs(tau).max())
    assert np.nanmax(e.images["lambda_norm2"]) <= m.psi_max * (1 + 1e-12)


def test_the_drawing_is_to_scale(paper):
    view = paper.view(Settings((-135.0, -135.0), 2, 0.1, direction_deg=100.0))
    d = snake_drawing(view)
    lam = view.solution.lam
    forces = {name: f for a in d.arrows for name, f in zip(a.name, a.force)}
    assert forces["contact 1 (link 1)"] == pytest.approx(abs(lam[0]), rel=1e-14)
    assert [forces["wheel 2"], forces["wheel 3"]] == pytest.approx(np.abs(lam[1:]), rel=1e-14)
    for a in d.arrows:                                  # one scale (m per N) for every arrow
        lengths = np.hypot(np.subtract(a.x1, a.x0), np.subtract(a.y1, a.y0))
        np.testing.assert_allclose(lengths, d.scale * np.array(a.force), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d.joints, view.posture.task.snake.joint_positions(view.posture.q), rtol=1e-15)
    assert d.bar_force <= view.ellipse.force_max and d.bar_force > view.ellipse.force_max / 5


def test_the_wrench_set_is_compute_ellipsoid(paper):
    view = paper.view(Settings((40.0, -70.0), 3, 0.1))
    E = view.ellipse.wrench_ellipsoid
    ref = fw.compute_ellipsoid(view.ellipse.system, "object-wrench", "active")
    np.testing.assert_allclose(E.generator, ref.generator, rtol=1e-15)
    assert E.contains(view.wrench, tol=1e-9) and all(E.contains(w, tol=1e-9) for w in view.ellipse.wrenches[::50])
    for i, j in PROJECTIONS:                              # a projection's outline bounds the projected points
        outline = ellipse_outline(E.center, E.generator, i, j, points=721)
        reach = np.max(np.abs(outline), axis=0)
        assert np.all(np.abs(view.ellipse.wrenches[:, [i, j]]) <= reach * (1 + 1e-6) + 1e-12)
    assert paper.view(Settings((40.0, -70.0), 2, 0.1)).ellipse.wrench_ellipsoid is None   # not an ellipsoid


def test_the_copied_commands_print_the_numbers(paper, capsys):
    view = paper.view(Settings((40.0, -70.0), 2, 0.08, 0.0, direction_deg=200.0))
    maxima_line, solve_line = commands(view, "reyes2017").splitlines()
    assert main(maxima_line.split()[1:]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["scenarios"] == to_dict(view, "reyes2017")["scenarios"]
    assert main(solve_line.split()[1:]) == 0
    solved = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(solved["lambda"], view.solution.lam, rtol=1e-10, atol=1e-12)
    assert (solved["contact"], solved["wheels"]) == (view.solution.contact, list(view.solution.wheels))


def test_the_table_shows_every_number(paper):
    view = paper.view(Settings((-135.0, -135.0), 2, 0.1))
    text = table_html(view)
    for s, m in view.posture.maxima.items():
        assert f'id="psi_max-{s}" data-value="{m.psi_max!r}">{m.psi_max:.6g}<' in text
        assert f'id="omega_max_upper-{s}" data-value="{m.omega_max_upper!r}"' in text
    assert f"data-value='{view.posture.critical.mu_crit!r}'" in text
    data = to_dict(view, "reyes2017")
    json.loads(json.dumps(data, allow_nan=False))        # strict JSON
    assert data["mu_crit"]["wheel_link"] == view.posture.critical.wheel_link + 1


def test_settings_are_checked(paper):
    with pytest.raises(InputError, match="joints_deg must be 2 angles"):
        paper.view(Settings((1.0,)))
    with pytest.raises(InputError, match="mu must be a friction coefficient"):
        paper.view(Settings((0.0, 0.0), mu=-1.0))
    with pytest.raises(InputError, match="scenario must be one of"):
        paper.view(Settings((0.0, 0.0), scenario=4))
    with pytest.raises(InputError, match="colour must be one of"):
        paper.view(Settings((0.0, 0.0), colour="red"))


def test_the_page_updates_when_a_control_moves(paper):
    pytest.importorskip("bokeh", reason="the page needs Bokeh: pip install '.[explore]'")
    from frictionwrench.explore.page import build_page

    page = build_page(paper)
    assert page.view.settings.joints_deg == (-135.0, -135.0)
    page.joints[0].value = -100.0                      # a slider moved (Bokeh calls the page back)
    page.scenario.active = 2
    assert page.view.settings.joints_deg == (-100.0, -135.0) and page.view.settings.scenario == 3
    m = library_maxima(paper.problem.task, (-100.0, -135.0), 3)
    assert f'data-value="{m.psi_max!r}"' in page.numbers.text
    payload = page.download.text.split("base64,")[1].split('"')[0]
    assert json.loads(base64.b64decode(payload))["scenarios"]["3"]["psi_max"] == m.psi_max
    page.friction["mu"].value = 0.02
    assert page.view.posture.task.mu == 0.02 and "--mu 0.02" in page.command.value
    page.direction.value = 90.0
    assert page.view.tau[0] == pytest.approx(0.0, abs=1e-15) and page.view.tau[1] > 0


def test_the_notebook_widget(paper):
    pytest.importorskip("jupyter_bokeh", reason="the widget needs jupyter_bokeh: pip install '.[explore]'")
    from frictionwrench.explore import explore_widget

    widget = explore_widget("reyes2017", joints_deg=(40.0, -70.0), scenario=1)
    assert widget.page.view.settings.joints_deg == (40.0, -70.0)
    assert widget.page.view.posture.maxima[1].psi_max == library_maxima(paper.problem.task, (40.0, -70.0), 1).psi_max


@pytest.mark.subprocess
def test_the_server_serves_its_own_scripts():
    """The page loads Bokeh's scripts from the server (no CDN: it works offline), on 127.0.0.1."""
    from frictionwrench.explore.browser import ExploreServer

    with ExploreServer("--problem", "reyes2017") as server:
        assert server.url.startswith("http://127.0.0.1:")
        html = urllib.request.urlopen(server.url, timeout=60).read().decode()
        scripts = [s for s in html.split("<script")[1:] if "src=" in s.split(">")[0]]
        assert scripts and all('src="/static/' in s.split(">")[0] for s in scripts), scripts
        assert "cdn.bokeh.org" not in html and "https://" not in html


def test_explore_bad_options(capsys):
    assert main(["explore", "--problem", "no-such-problem", "--no-browser"]) == 2
    assert "unknown problem" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["explore", "--port", "70000"])
    assert exc.value.code == 2 and "must be a TCP port" in capsys.readouterr().err


def test_settings_of_a_problem(paper):
    s = Settings.of(paper.problem)
    assert (s.joints_deg, s.mu, s.mu_object, s.scenario) == ((-135.0, -135.0), 0.1, 0.0, 2)
    assert replace(s, mu=0.2).checked(2).mu == 0.2


def test_without_bokeh_the_command_names_the_extra(capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "bokeh", None)          # as if Bokeh were not installed
    assert main(["explore", "--no-browser", "--port", "0"]) == 2
    assert 'needs Bokeh (not installed); install it with: pip install ".[explore]"' in capsys.readouterr().err


def test_a_busy_port_is_bad_input(capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["explore", "--no-browser", "--port", str(port)]) == 2
    assert f"--port {port}: cannot listen on 127.0.0.1:{port}" in capsys.readouterr().err
