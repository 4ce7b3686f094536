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
    ("links = [1, 3]", "links = [1, 2]", ["wheel_links"]),
    ("mass = 30.0", "kappa = 30.0\nmass = 30.0", ["exactly one"]),
    ("inertia = 0.002", "inertia = -0.002", ["inertias"]),
    ("length = [0.1, 0.2, 0.1, 0.2]", "length = [0.1, 0.2]", ["snake.length", "4"]),
    ("length = [0.1, 0.2, 0.1, 0.2]", 'length = "long"', ["[snake]"]),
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
