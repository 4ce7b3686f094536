"""The command line never shows a traceback: bad files, bad outputs, limits, Ctrl-C, closed pipes, bugs.

Subprocess tests run ``python -m frictionwrench.cli`` with this checkout first on the path.
Tests run as root, so unwritable places are ones root cannot write either (``/sys``,
``/dev/full``, a file-size limit), never ``chmod``.
"""

import ast
import csv
import errno
import json
import os
import re
import resource
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.cli import build_parser, main
from frictionwrench.errors import OutputError, SolverError
from frictionwrench.io.output import atomic_path, dumps

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = (ROOT / "problems" / "reyes2017.toml").read_text()


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def spawn(*argv, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    env.pop("FRICTIONWRENCH_TRACEBACK", None)
    return subprocess.Popen([sys.executable, "-m", "frictionwrench.cli", *argv], env=env, cwd=kw.pop("cwd", ROOT),
                            **kw)


def problem_file(tmp_path, name="p.toml", **replace):
    text = PROBLEM
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def snake_file(tmp_path, n_links, joints):
    return problem_file(tmp_path, f"n{n_links}.toml", **{
        "n_links = 3": f"n_links = {n_links}",
        "joints = [-135.0, -135.0]": f"joints = {[float(joints)] * (n_links - 1)}"})


# -- problem files ----------------------------------------------------------------------------------
def test_bad_problem_files_exit_2_naming_file_and_key(capsys, tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x00\x01\x02\xff")
    latin = tmp_path / "latin.toml"
    latin.write_bytes(PROBLEM.replace("Table I", "Tabl\xe9 I").encode("latin-1"))
    far = problem_file(tmp_path, "far.toml", **{"[snake]\n": "[snake]\nbase_point = 1e300\n"})
    for path, words in ((binary, ["not UTF-8"]), (latin, ["not UTF-8", "0xe9"]),
                        (Path("/proc/self/mem"), ["cannot read"]), (far, ["snake.base_point", "0 .. 0.15 m"])):
        code, out, err = run(capsys, "solve", "--tau", "0.01,0.01", "--problem", str(path))
        assert code == 2 and out == "" and f"frictionwrench: error: {path}: " in err
        assert all(w in err for w in words), err


def test_tiny_grid_step_only_stops_a_sweep(capsys, tmp_path):
    """The grid is built when used: ``solve`` reads the file, ``sweep`` stops before computing."""
    fine = problem_file(tmp_path, "fine.toml", **{"step = 10.0": "step = 1e-9"})
    code, out, _ = run(capsys, "solve", "--tau", "0.01,-0.02", "--problem", str(fine), "--json")
    ref = json.loads(run(capsys, "solve", "--tau", "0.01,-0.02", "--json")[1])
    assert code == 0 and json.loads(out)["lambda"] == ref["lambda"]
    code, _, err = run(capsys, "sweep", "--problem", str(fine), "--out", str(tmp_path / "s.csv"), "--no-progress")
    assert code == 2 and f"{fine}: [grid]" in err and "2.7e+11 values per joint" in err and "1e+06" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fine.toml"]


@pytest.mark.parametrize("grid, words", [
    ("0,1,1e-12", ["--grid", "1e+12 values per joint"]),
    ("0,1e300,1", ["--grid", "-360 .. 360 deg"]),
    ("0,nan,1", ["--grid", "finite"]),
])
def test_sweep_grid_limits(capsys, tmp_path, grid, words):
    code, _, err = run(capsys, "sweep", f"--grid={grid}", "--out", str(tmp_path / "s.csv"), "--no-progress")
    assert code == 2 and all(w in err for w in words), err
    assert list(tmp_path.iterdir()) == []


def test_30_link_sweep_is_refused_by_the_configuration_limit(capsys, tmp_path):
    """28 values for 29 joints overflowed numpy's broadcasting; one value per joint still runs."""
    path = snake_file(tmp_path, 30, 10)
    code, _, err = run(capsys, "sweep", "--problem", str(path), "--scenario", "1", "--out", str(tmp_path / "s.csv"))
    assert code == 2 and "28 values for each of 29 joints give 9.28e+41 configurations" in err
    code, _, err = run(capsys, "sweep", "--problem", str(path), "--scenario", "1", "--grid", "10,10,1",
                       "--out", str(tmp_path / "s.csv"), "--no-progress")
    assert code == 0
    row = next(csv.DictReader((tmp_path / "s.csv").open()))
    task = fw.load_problem(str(path)).task
    m = fw.maxima(fw.ContactSystem.assemble(task, task.snake.configuration(np.radians([10.0] * 29)), 1), method="eigen")
    assert float(row["psi_max_W_per_s"]) == pytest.approx(m.psi_max, rel=1e-12)


def test_seven_joint_polytope_is_refused_before_computing(capsys, tmp_path):
    code, _, err = run(capsys, "wrenchset", "--problem", str(snake_file(tmp_path, 8, 10)), "--set", "polytope",
                       "--tau-max", "0.1")
    assert code == 2 and "--set polytope supports up to 6 joints" in err and "has 7" in err


def test_qhull_failure_is_a_solver_error(monkeypatch):
    from scipy.spatial import QhullError

    import frictionwrench.wrenchsets.polytope as polytope

    def fail(points):
        raise QhullError("QH6154 Qhull precision error: initial simplex is flat\nmore lines")

    monkeypatch.setattr("scipy.spatial.ConvexHull", fail)      # (imported where the hull is taken)
    with pytest.raises(SolverError, match=r"convex hull of 4 points in 2 dimensions failed \(qhull: QH6154"):
        polytope.Polytope([[0, 0], [1, 0], [0, 1], [1, 1]])


# -- outputs ------------------------------------------------------------------------------------
@pytest.mark.parametrize("out, words", [
    ("", ["--out must be a file name"]),
    ("{tmp}", ["is a folder"]),
    ("{tmp}/file.txt/x.csv", ["file.txt' is not a folder"]),
    ("/dev/null/x.csv", ["'/dev/null' is not a folder"]),
    ("/dev/full", ["exists and is not a regular file"]),
    ("/sys/x.csv", ["cannot write into '/sys'"]),
    ("{tmp}/x.json", ["must not end in .json"]),
])
def test_unwritable_outputs_exit_2_before_computing(capsys, tmp_path, monkeypatch, out, words):
    import frictionwrench.commands.sweep as command

    (tmp_path / "file.txt").write_text("a file")
    monkeypatch.setattr(command, "sweep", lambda *a, **k: pytest.fail("computed before checking --out"))
    code, _, err = run(capsys, "sweep", "--out", out.format(tmp=tmp_path), "--no-progress")
    assert code == 2 and all(w in err for w in words), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]
    assert Path("/dev/full").is_char_device()


def test_reproduce_and_plot_outputs_are_checked_first(capsys, tmp_path):
    (tmp_path / "file.txt").write_text("a file")
    code, _, err = run(capsys, "reproduce", "--out", str(tmp_path / "file.txt"), "--quick")
    assert code == 2 and "exists and is not a folder" in err
    code, _, err = run(capsys, "wrenchset", "--set", "ellipsoid", "--scenario", "3", "--plot", "/sys/x.png")
    assert code == 2 and "--plot '/sys/x.png': cannot write into '/sys'" in err
    code, _, err = run(capsys, "continuation", "--tau", "0.01,0.01", "--plot", str(tmp_path / "file.txt" / "a.png"))
    assert code == 2 and "is not a folder" in err


def test_full_disk_while_writing_leaves_nothing(tmp_path):
    """/dev/full fails every write with ENOSPC, as a full disk does."""
    target = tmp_path / "x.csv"
    with pytest.raises(OutputError) as err:
        with atomic_path(target) as tmp, open("/dev/full", "w") as full:
            tmp.write_text("half")
            full.write("x" * 10000)
            full.flush()
    assert err.value.errno is None and "No space left on device" in str(err.value) and str(target) in str(err.value)
    assert isinstance(err.value.__cause__, OSError) and err.value.__cause__.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


def test_file_size_limit_while_writing_a_sweep(tmp_path):
    """RLIMIT_FSIZE: the CSV write fails with EFBIG; a clear message, exit 2, no file, no .part."""
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))

    proc = spawn("sweep", "--scenario", "1", "--grid=-135,135,45", "--out", str(tmp_path / "s.csv"), "--no-progress",
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=limit)
    out, err = proc.communicate()
    assert proc.returncode == 2 and "Traceback" not in err and out == ""
    assert f"cannot write '{tmp_path / 's.csv'}': File too large; nothing was written" in err
    assert list(tmp_path.iterdir()) == []


def test_commands_say_on_stderr_what_they_wrote(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    figure = tmp_path / "set.png"
    code, out, err = run(capsys, "wrenchset", "--set", "ellipsoid", "--scenario", "3", "--plot", str(figure))
    assert code == 0 and f"frictionwrench: wrote {figure}\n" in err and figure.stat().st_size > 0
    code, out, err = run(capsys, "continuation", "--tau", "0.01,0.01", "--plot", str(tmp_path / "p.png"), "--json")
    assert code == 0 and f"frictionwrench: wrote {tmp_path / 'p.png'}\n" in err and json.loads(out)


# -- interrupts, pipes, bugs ----------------------------------------------------------------------------
def test_ctrl_c_exits_130_without_traceback_or_files(tmp_path):
    """SIGINT while a sweep computes (after its first progress report, 1000 of 19^4 configurations).
    The child starts with SIGINT at its default: a runner started in the background of a
    non-interactive shell ignores SIGINT, and Python keeps an ignored SIGINT (the sweep then ends, 0)."""
    proc = spawn("sweep", "--problem", "reyes2017_4joint", "--scenario", "2", "--grid=-135,135,15",
                 "--out", str(tmp_path / "s.csv"), "--yes",     # the time guard depends on the machine's load
                 preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen = b""
    while b"sweep reyes2017_4joint" not in seen:      # the progress bar: the sweep is computing
        chunk = os.read(proc.stderr.fileno(), 256)
        assert chunk, f"the sweep ended before it was interrupted: {seen!r}"
        seen += chunk
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate()
    err = (seen + err).decode()
    assert proc.returncode == 130 and "\nfrictionwrench: interrupted\n" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.subprocess
@pytest.mark.parametrize("argv", [("solve", "--tau", "0.01,-0.02"), ("maxima",),
                                  ("fc2d", "tests/data/fc2d-siconos/FrictionContactProblem00031.dat"),
                                  ("sweep", "--scenario", "2", "--out", "{tmp}/s.csv"),
                                  ("sweep", "--scenario", "2", "--out", "{tmp}/s.csv", "--workers", "2")])
@pytest.mark.parametrize("module", ["numpy", "scipy"])
def test_ctrl_c_while_the_command_starts_exits_130_quietly(tmp_path, argv, module):
    """SIGINT while the command imports its modules (issue 29: a traceback within the first half second):
    sent when ``-X importtime`` reports that ``module`` has been imported, so without a fixed delay."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    env.pop("FRICTIONWRENCH_TRACEBACK", None)
    proc = subprocess.Popen([sys.executable, "-X", "importtime", "-m", "frictionwrench.cli", *argv], env=env,
                            cwd=ROOT, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen, done = b"", re.compile(rf"\|\s+{module}\n".encode())
    while not done.search(seen):
        chunk = os.read(proc.stderr.fileno(), 4096)
        assert chunk, f"the command ended before {module} was imported: {seen[-300:]!r}"
        seen += chunk
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate()
    err = (seen + err).decode()
    assert proc.returncode == 130 and "frictionwrench: interrupted" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_of_a_terminal_reaches_the_worker_processes_quietly(tmp_path):
    """SIGINT to the whole process group (a terminal's Ctrl-C) while ``reproduce`` runs its figure
    worker: exit 130, one message, no traceback (the workers ignore it, the parent stops them). The
    full run: the sweeps of ``--quick`` end before their progress is shown."""
    proc = spawn("reproduce", "--out", str(tmp_path / "r"), start_new_session=True,
                 preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen = b""
    while b"sweep reyes2017_4joint" not in seen:      # the figure worker started with the run
        chunk = os.read(proc.stderr.fileno(), 256)
        assert chunk, f"reproduce ended before it was interrupted: {seen!r}"
        seen += chunk
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate()
    err = (seen + err).decode()
    assert proc.returncode == 130 and "frictionwrench: interrupted" in err and "Traceback" not in err


def test_interrupt_while_writing_leaves_no_part_file(tmp_path):
    target = tmp_path / "x.csv"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_closed_pipe_is_quiet():
    """``frictionwrench maxima --json | head -0``: stdout has no reader when the command writes."""
    read, write = os.pipe()
    os.close(read)
    proc = spawn("maxima", "--json", stdout=write, stderr=subprocess.PIPE, text=True)
    os.close(write)
    _, err = proc.communicate()
    assert proc.returncode == 141 and err == ""


def test_an_unexpected_error_is_a_message_not_a_traceback(capsys, monkeypatch):
    import frictionwrench.commands.solve as command

    monkeypatch.setattr(command, "solve_contact", lambda *a, **k: 1 / 0)
    code, out, err = run(capsys, "solve", "--tau", "0,0")
    assert code == 1 and out == "" and "Traceback" not in err
    assert "internal error: ZeroDivisionError: division by zero" in err and "--traceback" in err
    with pytest.raises(ZeroDivisionError):
        main(["solve", "--tau", "0,0", "--traceback"])
    monkeypatch.setenv("FRICTIONWRENCH_TRACEBACK", "1")
    with pytest.raises(ZeroDivisionError):
        main(["solve", "--tau", "0,0"])


# -- strict JSON, plain messages -------------------------------------------------------------------------
def test_json_output_is_strict():
    text = dumps({"a": float("inf"), "b": np.float64("nan"), "c": [np.float32(-np.inf), 1.5], "d": np.int64(2)})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"not JSON: {c}")) == {
        "a": None, "b": None, "c": [None, 1.5], "d": 2}


def test_solver_failure_prints_plain_strings(capsys):
    task = fw.load_problem("reyes2017").task
    system = fw.ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 2)
    with pytest.raises(SolverError) as err:
        fw.solve_contact(system, [0.1, 0.1], solver="lemke", fallback=False, max_iter=1)
    assert "status 'iteration limit reached'" in str(err.value) and "np." not in str(err.value)


# -- what a new user reads ------------------------------------------------------------------------------
def test_help_shows_every_default():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    helps = {name: "".join(p.format_help().split()) for name, p in sub.items()}   # wrapping aside
    for name, text in [("solve", "reyes2017"), ("solve", "(default: 2)"), ("solve", "(default: exact)"),
                       ("maxima", "(default: all three)"), ("sweep", "(default: sweep.csv)"),
                       ("reproduce", "(default: frictionwrench-reproduction)"),
                       ("continuation", "(default: reyes2017)"), ("wrenchset", "(default: object-wrench)")]:
        assert "".join(text.split()) in helps[name], (name, text)
    for name, p in sub.items():   # every option with a default says it
        for action in p._actions:
            if action.option_strings and action.default not in (None, False, "==SUPPRESS=="):
                assert "default" in p._get_formatter()._get_help_string(action), (name, action.dest)


def test_mu_means_the_friction_coefficient_everywhere(capsys):
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    helps = {name: next(a.help for a in p._actions if "--mu" in a.option_strings)
             for name, p in sub.items() if any("--mu" in a.option_strings for a in p._actions)}
    assert set(helps) >= {"solve", "maxima", "sweep", "continuation", "wrenchset"}
    assert all(h.startswith("friction coefficient mu_s of the wheels, >= 0") for h in helps.values())
    code, out, _ = run(capsys, "continuation", "--joints=-135,-135", "--mu", "0.3", "--mu-grid", "0,0.3")
    assert code == 0 and "the problem's mu_s = 0.3" in out
    code, out, _ = run(capsys, "maxima", "--joints=-135,-135", "--mu", "0.3", "--scenario", "2", "--json")
    assert json.loads(out)["mu"] == 0.3


def test_link_numbers_as_problem_files_count_them(capsys):
    """reyes2017 has its contact on link 1 and wheels on links 2 and 3 (1-based, the file's numbering)."""
    code, out, _ = run(capsys, "solve", "--joints=-135,-135", "--tau", "0.01,-0.02")
    assert code == 0 and "wheels link 2 stick, link 3 stick" in out
    code, out, _ = run(capsys, "continuation", "--joints=-135,-135", "--mu-grid", "0,0.2", "--json")
    task = fw.load_problem("reyes2017").task
    crit = fw.critical_friction(fw.ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 3))
    assert json.loads(out)["critical_wheel_link"] == crit.wheel_link + 1 in (2, 3)
    code, out, _ = run(capsys, "continuation", "--joints=-135,-135", "--tau", "0.01,0.01", "--json")
    assert json.loads(out)["rows"] == ["contact", "wheel 2", "wheel 3"]
    code, out, _ = run(capsys, "wrenchset", "--joints=-135,-135", "--set", "polytope", "--tau-max", "0.05",
                       "--map", "lambda", "--json")
    labels = [p["pattern"] for p in json.loads(out)["pieces"]]
    assert code == 0 and all("wheel 2" in s and "wheel 3" in s and "wheel 0" not in s for s in labels)


def test_install_hints_match_the_readme():
    readme = (ROOT / "README.md").read_text()
    for extra in ("plot", "wrench", "solvers"):
        assert f'pip install ".[{extra}]"' in readme
        assert fw.errors.install_hint(extra).startswith(f'pip install ".[{extra}]"')


def test_output_module_does_not_import_the_package_root():
    tree = ast.parse((ROOT / "frictionwrench" / "io" / "output.py").read_text())
    parents = [node for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.level == 2
               and node.module is None]
    assert parents == []
    assert fw.io.output.versions()["frictionwrench"] == fw.__version__ == fw._version.__version__
