"""Problem files: the shipped case study, and malformed files reported by key."""

import numpy as np
import pytest

from frictionwrench import InputError, ProblemFileError, PushingTask, RigidObject, Snake, known_problems, load_problem

GOOD = """
name = "mine"
[snake]
n_links = 4
length = [0.1, 0.2, 0.1, 0.2]
mass = 1.0
inertia = 0.002
[object]
mass = 30.0
inertia = 0.1
[contact]
link = 2
side = "right"
[wheels]
links = [1, 3]
mu = 0.4
[grid]
start = -90
stop = 90
step = 45
"""


def test_case_study_file_is_table_1():
    p = load_problem("reyes2017")
    t = p.task
    assert t.snake.n_links == 3 and np.all(t.snake.lengths == 0.15) and np.all(t.snake.masses == 1.0)
    assert np.all(t.snake.inertias == 0.002) and t.obj.mass == 100.0 and t.mu == 0.1
    assert t.contact_link == 0 and t.contact_position == pytest.approx(0.075) and t.wheel_links == (1, 2)
    assert p.grid().shape == (784, 2) and p.grid()[0].tolist() == [-135, -135] and p.grid()[-1].tolist() == [135, 135]
    assert p.example_deg.tolist() == [-135, -135]
    p4 = load_problem("reyes2017_4joint")
    assert p4.task.snake.n_links == 5 and p4.grid_deg.tolist() == list(range(-135, 136, 30))
    assert {"reyes2017", "reyes2017_4joint"} <= set(known_problems())


def test_user_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(GOOD)
    p = load_problem(str(f))
    assert p.task.contact_link == 1 and p.task.side == -1 and p.task.wheel_links == (0, 2)
    assert p.task.mu == 0.4 and p.grid_deg.tolist() == [-90, -45, 0, 45, 90]


@pytest.mark.parametrize("old, new, words", [
    ("mu = 0.4", "mu = -0.4", ["mu"]),
    ("mu = 0.4", "muu = 0.4", ["unknown key", "muu"]),
    ("link = 2", "link = 7", ["contact.link", "1..4"]),
    ("links = [1, 3]", "links = [1, 9]", ["wheels.links"]),
    ("links = [1, 3]", "links = [1, 2]", ["wheels.links", "contact link 2"]),
    ("mass = 30.0", "kappa = 30.0\nmass = 30.0", ["exactly one"]),
    ("inertia = 0.002", "inertia = -0.002", ["snake.inertia", "out of range", "kg m^2"]),
    ("length = [0.1, 0.2, 0.1, 0.2]", "length = [0.1, 0.2]", ["snake.length", "4"]),
    ("length = [0.1, 0.2, 0.1, 0.2]", 'length = "long"', ["snake.length", "number", "'long'"]),
    ('side = "right"', 'side = "up"', ["side"]),
    ("step = 45", "step = 0", ["step"]),
    ("n_links = 4", "n_links = 1", ["n_links"]),
    ("[snake]", "[snake]\n[snake]", ["not valid TOML"]),
])
def test_malformed_files_name_the_key(tmp_path, old, new, words):
    f = tmp_path / "bad.toml"
    assert old in GOOD
    f.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ProblemFileError) as err:
        load_problem(str(f))
    for word in words:
        assert word in str(err.value)


@pytest.mark.parametrize("kwargs, word", [
    (dict(contact_link=3), "contact_link"),
    (dict(wheel_links=(1, 5)), "wheel_links"),
    (dict(mu=-0.1), "mu"),
    (dict(mu=np.inf), "mu"),
    (dict(side=0), "side"),
    (dict(contact_position=0.5), "contact_position"),
])
def test_bad_task_arguments(kwargs, word):
    with pytest.raises(InputError, match=word):
        PushingTask(Snake.uniform(3, 0.15, 1.0, 0.002), RigidObject(100.0, 0.2), **kwargs)


@pytest.mark.parametrize("old, new, words", [
    ("mass = 30.0", "kappa = true", ["object.kappa", "number", "True"]),
    ("step = 45", 'step = "10"', ["grid.step", "number", "'10'"]),
    ("mu = 0.4", 'mu = "0.1"', ["wheels.mu", "number", "'0.1'"]),
    ("n_links = 4", "n_links = 4.0", ["snake.n_links", "integer"]),
    ("link = 2", "link = 2.0", ["contact.link", "1..4"]),
    ("link = 2", "link = true", ["contact.link", "1..4"]),
    ('side = "right"', "side = 1", ["contact.side", "'left' or 'right'"]),
    ("[grid]", "[example]\njoints = [nan, 0, 0]\n[grid]", ["example.joints", "finite", "nan"]),
    ("[grid]", "[example]\njoints = [0, 0]\n[grid]", ["example.joints", "3 values"]),
    ("[grid]", "[example]\njoints = [0, 0, 400]\n[grid]", ["example.joints", "-360 .. 360 deg"]),
    ('side = "right"', 'side = "right"\nposition = 0.5', ["contact.position", "on link 2", "0 .. 0.2"]),
    ("mu = 0.4", "mu = 0.4\npositions = [0.05, 0.5]", ["wheels.positions", "off link 3"]),
    ("inertia = 0.002", "inertia = 0.002\nbase_point = 1e300", ["snake.base_point", "0 .. 0.1 m"]),
    ("mass = 1.0", "mass = 1e300", ["snake.mass", "1e+06 kg"]),
    ("mu = 0.4", "mu = inf", ["wheels.mu", "finite"]),
    ("mu = 0.4", "mu = 0.4\ng = 0", ["wheels.g", "m/s^2"]),
    ('name = "mine"', "name = 3", ["name", "string"]),
    ("stop = 90", "stop = 1e300", ["grid.stop", "360"]),
])
def test_strict_values_name_file_and_key(tmp_path, old, new, words):
    """Booleans, strings and floats are not read as numbers or integers; each number lies in its
    physical range; the message names the file and the key (the section of a position included)."""
    f = tmp_path / "bad.toml"
    assert old in GOOD
    f.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ProblemFileError) as err:
        load_problem(str(f))
    assert str(err.value).startswith(str(f) + ": ")
    for word in words:
        assert word in str(err.value)


def test_base_point_on_link_1_is_read(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(GOOD.replace("inertia = 0.002", "inertia = 0.002\nbase_point = 0.04"))
    assert load_problem(str(f)).task.snake.base_point == 0.04


@pytest.mark.parametrize("content, words", [
    (b"\x00\x01\x02\xff", ["not UTF-8", "0xff", "offset 3"]),
    (GOOD.replace('name = "mine"', 'name = "caf\xe9"').encode("latin-1"), ["not UTF-8", "0xe9"]),
    (b"\x00\x00\x00", ["not valid TOML"]),
])
def test_binary_and_latin1_files(tmp_path, content, words):
    f = tmp_path / "bin.toml"
    f.write_bytes(content)
    with pytest.raises(ProblemFileError) as err:
        load_problem(str(f))
    for word in [str(f)] + words:
        assert word in str(err.value)


def test_unreadable_file_is_a_problem_file_error():
    """/proc/self/mem is a regular file that cannot be read from offset 0 (EIO), even by root."""
    with pytest.raises(ProblemFileError, match="/proc/self/mem: cannot read the problem file"):
        load_problem("/proc/self/mem")


def test_grid_is_built_when_used_and_bounded(tmp_path):
    """A tiny step does not stop loading (or ``solve``); the grid itself is refused with the limit."""
    from frictionwrench.io.grid import MAX_CONFIGURATIONS, grid_configurations

    f = tmp_path / "fine.toml"
    f.write_text(GOOD.replace("step = 45", "step = 1e-9"))
    p = load_problem(str(f))
    assert p.grid_range == (-90.0, 90.0, 1e-9) and p.task.mu == 0.4
    with pytest.raises(InputError) as err:
        p.grid_deg
    assert f"{f}: [grid]" in str(err.value) and "1.8e+11 values" in str(err.value)
    assert p.grid([0.0, 1.0]).shape == (8, 3)
    assert MAX_CONFIGURATIONS == 10 ** 6
    values = np.arange(11.0)                  # 11^6 > 1e6 > 11^5
    assert grid_configurations(values, 5).shape == (11 ** 5, 5)
    with pytest.raises(InputError, match="11 values for each of 6 joints give 1.77e\\+06 configurations"):
        grid_configurations(values, 6)
