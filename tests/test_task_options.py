"""The task options ``welded_base`` and ``contact_type = "point"``: defaults unchanged, Pinocchio, errors."""

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench import ContactSystem, InputError, solve_contact
from helpers import pinocchio_model, random_q, random_task


def test_defaults_are_the_paper_model():
    rng = np.random.default_rng(5)
    task = random_task(rng, 4)
    explicit = task.with_(welded_base=False, contact_type="normal")
    q = random_q(rng, task.snake)
    for scenario in (1, 2, 3):
        a, b = ContactSystem.assemble(task, q, scenario), ContactSystem.assemble(explicit, q, scenario)
        assert np.array_equal(a.D, b.D) and np.array_equal(a.C, b.C) and a.n_contact_rows == 1


def test_welded_base_point_contact_matches_pinocchio():
    """Scenario 3 with a point contact has equality rows only: Pinocchio's constrained dynamics
    with three more rows that hold the base (q[:3]) still must give the same accelerations."""
    import pinocchio as pin
    rng = np.random.default_rng(8)
    for n_links in (2, 3, 4, 6):
        base = random_task(rng, n_links, contact_link=n_links - 1)
        task = base.with_(welded_base=True, contact_type="point", wheel_links=None, wheel_positions=None,
                          contact_position=float(base.snake.lengths[-1]))
        assert 0 not in task.wheel_links
        snake, obj = task.snake, task.obj
        q = random_q(rng, snake)
        tau = rng.normal(scale=0.5, size=snake.n_joints)
        s = ContactSystem.assemble(task, q, 3)
        assert s.M_s.shape == (snake.n_joints,) * 2 and s.row_names[:2] == ["contact x", "contact y"]
        sol = solve_contact(s, tau)
        assert sol.contact == "bilateral"
        model, joints, obj_joint = pinocchio_model(snake, obj)
        theta = snake.link_angles(q)
        c = task.contact_link
        t_vec, n_vec = np.array([np.cos(theta[c]), np.sin(theta[c])]), task.side * np.array([-np.sin(theta[c]),
                                                                                              np.cos(theta[c])])
        p = snake.point_position(q, c, task.contact_position)
        com_obj = p + obj.com_offset[0] * t_vec + obj.com_offset[1] * n_vec
        q_full = np.concatenate([q, [com_obj[0], com_obj[1], 0.0]])

        def frame(name, joint, xy):
            return model.addFrame(pin.Frame(name, joint, pin.SE3(np.eye(3), np.array([xy[0], xy[1], 0.0])),
                                            pin.FrameType.OP_FRAME))
        x_c = task.contact_position - (snake.base_point if c == 0 else 0.0)
        f_link, f_obj = frame("link", joints[c], (x_c, 0.0)), frame("obj", obj_joint, p - com_obj)
        f_wheels = [frame(f"w{k}", joints[k], (s_k, 0.0)) for k, s_k in zip(task.wheel_links, task.wheel_positions)]
        data = model.createData()
        pin.computeJointJacobians(model, data, q_full)
        pin.updateFramePlacements(model, data)
        Jw = lambda f: pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:2]  # noqa: E731
        rows = [np.eye(len(q_full))[:3]]                                   # the welded base
        rows.append(Jw(f_obj) - Jw(f_link))                                # the point contact
        rows += [np.array([-np.sin(theta[k]), np.cos(theta[k])]) @ Jw(f) for k, f in zip(task.wheel_links, f_wheels)]
        A_pin = np.vstack(rows)
        ddq = pin.forwardDynamics(model, data, q_full, np.zeros_like(q_full),
                                  np.concatenate([np.zeros(3), tau, np.zeros(3)]), A_pin, np.zeros(len(A_pin)))
        np.testing.assert_allclose(ddq[:3], 0.0, atol=1e-9)
        np.testing.assert_allclose(np.concatenate([sol.qdd, sol.a_obj]), ddq[3:], atol=1e-9)
        # the contact force on the object is Pinocchio's multiplier of the contact rows
        np.testing.assert_allclose(sol.lam[:2], data.lambda_c[3:5], atol=1e-9)


@pytest.mark.parametrize("changes, words", [
    ({"contact_type": "line"}, ["contact_type", "'line'", "point"]),
    ({"welded_base": "yes"}, ["welded_base", "'yes'"]),
    ({"welded_base": True, "wheel_links": (0, 2)}, ["wheel_links", "link 0 is welded"]),
])
def test_bad_options_name_the_argument(changes, words):
    task = random_task(np.random.default_rng(1), 3, contact_link=1)
    with pytest.raises(InputError) as info:
        task.with_(**{"wheel_links": None, "wheel_positions": None, **changes})
    for word in words:
        assert word in str(info.value)


def test_with_derives_the_defaults_again():
    task = fw.load_problem("reyes2017").task  # wheels and positions left to their defaults
    big = task.with_(snake=fw.Snake.uniform(5, 0.2, 1.5, 0.003))
    assert big.wheel_links == (1, 2, 3, 4) and big.wheel_positions == (0.1,) * 4
    assert big.contact_position == pytest.approx(0.1)
    assert task.with_(contact_link=2).wheel_links == (0, 1)
    assert task.with_(mu=0.3).wheel_links == task.wheel_links
    # fields given explicitly are kept
    fixed = task.with_(wheel_links=(2,), wheel_positions=(0.05,))
    assert fixed.with_(snake=fw.Snake.uniform(5, 0.2, 1.5, 0.003)).wheel_links == (2,)
    with pytest.raises(fw.InputError, match="wheel_links"):
        fixed.with_(contact_link=2)
    # equal tasks give equal copies, however their fields were given
    explicit = fw.PushingTask(**{**task.__dict__, "wheel_links": (1, 2)})
    assert explicit == task
    copy = explicit.with_(snake=big.snake)
    assert copy == big and copy.wheel_links == (1, 2, 3, 4)


def test_with_keeps_wheels_whose_positions_were_given():
    task = fw.load_problem("reyes2017").task.with_(wheel_links=(1, 2), wheel_positions=(0.05, 0.10))
    assert task.with_(mu=0.2).wheel_positions == (0.05, 0.10)
    with pytest.raises(InputError, match="wheel_links"):
        task.with_(contact_link=1)  # link 1 carries a wheel: said, not silently moved
    welded = random_task(np.random.default_rng(2), 3, contact_link=1).with_(wheel_links=(0, 2),
                                                                           wheel_positions=(0.05, 0.05))
    with pytest.raises(InputError, match="link 0 is welded"):
        welded.with_(welded_base=True)
