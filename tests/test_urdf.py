"""Snakes from URDF files (frictionwrench.io.urdf): the paper's robot as URDF solves like its problem
file, an unequal snake agrees with Pinocchio's model of the same file, and a file that is not a
planar serial chain is refused with the joint or link named."""

import re
from pathlib import Path

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.errors import InputError, ProblemFileError
from helpers import UNEQUAL, reyes_urdf, unequal_urdf, urdf_joint, urdf_link, urdf_robot

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def urdf_problem(tmp_path, urdf_key='urdf = "robot.urdf"'):
    """problems/reyes2017.toml with its [snake] table replaced by ``urdf_key``, beside reyes_urdf()."""
    write(tmp_path, reyes_urdf())
    text = (PROBLEMS / "reyes2017.toml").read_text()
    text = re.sub(r"\[snake\].*?\n\[object\]", f"[snake]\n{urdf_key}\n\n[object]", text, flags=re.S)
    path = tmp_path / "from_urdf.toml"
    path.write_text(text)
    return path


def test_the_paper_robot_as_urdf_is_its_problem_file(tmp_path):
    paper = fw.load_problem("reyes2017")
    problem = fw.load_problem(urdf_problem(tmp_path))
    a, b = paper.task.snake, problem.task.snake
    for field in ("lengths", "masses", "inertias", "com"):     # the same numbers, not merely close ones
        np.testing.assert_array_equal(getattr(b, field), getattr(a, field))
    grid = np.radians(paper.grid(np.arange(-135.0, 136.0, 45.0)))
    for scenario in (1, 2, 3):
        q = np.column_stack([np.zeros((len(grid), 3)), grid])
        D_paper = fw.ContactSystem.assemble(paper.task, q, scenario).D
        D_urdf = fw.ContactSystem.assemble(problem.task, q, scenario).D
        assert np.max(np.abs(D_urdf - D_paper) / np.abs(D_paper).max(axis=(1, 2))[:, None, None]) < 1e-14
        q1 = paper.task.snake.configuration(np.radians([-135.0, -135.0]))
        m_paper = fw.maxima(fw.ContactSystem.assemble(paper.task, q1, scenario))
        m_urdf = fw.maxima(fw.ContactSystem.assemble(problem.task, q1, scenario))
        assert m_urdf.psi_max == pytest.approx(m_paper.psi_max, rel=1e-12)
        assert m_urdf.omega_max == pytest.approx(m_paper.omega_max, rel=1e-12)


def test_load_urdf_names_the_links(tmp_path):
    path = write(tmp_path, reyes_urdf())
    paper = fw.load_problem("reyes2017").task
    task = fw.load_urdf(path, contact_link="link1", wheel_links=["link2", "link3"], obj=paper.obj, mu=0.1)
    assert (task.contact_link, task.wheel_links, task.mu) == (0, (1, 2), 0.1)
    q = paper.snake.configuration(np.radians([40.0, -70.0]))
    D = fw.ContactSystem.assemble(paper, q, 2).D
    np.testing.assert_allclose(fw.ContactSystem.assemble(task, q, 2).D, D, rtol=0, atol=1e-14 * np.abs(D).max())
    with pytest.raises(InputError, match="'link9' is not a link of .*link1"):
        fw.load_urdf(path, contact_link="link9", obj=paper.obj)
    with pytest.raises(InputError, match="obj is required"):
        fw.load_urdf(path, contact_link=0, obj=None)


def test_unequal_links_read_as_written(tmp_path):
    chain = fw.read_urdf(write(tmp_path, unequal_urdf()))
    np.testing.assert_allclose(chain.snake.lengths, UNEQUAL["lengths"], rtol=1e-15)
    np.testing.assert_allclose(chain.snake.masses, UNEQUAL["masses"], rtol=1e-15)
    np.testing.assert_array_equal(chain.joint_signs, UNEQUAL["signs"])
    np.testing.assert_allclose(chain.joint_offsets, UNEQUAL["offsets"], atol=1e-15)
    # link 2 with its battery: (1.2 kg at 0.1 m, 0.3 kg at 0.05 m), inertias about z plus Steiner's terms
    assert chain.snake.com[1] == pytest.approx(0.09, rel=1e-15)
    assert chain.snake.inertias[1] == pytest.approx(4e-3 + 2e-5 + 1.2 * 0.01 ** 2 + 0.3 * 0.04 ** 2, rel=1e-14)
    assert chain.link_index("battery") == 1 and chain.link_index("head_tip") == 3
    q = np.array([0.4, -1.1, 2.0])
    np.testing.assert_allclose(chain.urdf_joints(chain.model_joints(q)), q, rtol=1e-15)


def pinocchio_terms(xml, q_urdf, frame_link, point):
    """Pinocchio's planar-base model of ``xml``: the mass matrix and the world x, y rows of the
    Jacobian of ``point`` (in ``frame_link``'s frame) at the root pose 0 and URDF joints ``q_urdf``."""
    pin = pytest.importorskip("pinocchio", reason="the cross-check needs Pinocchio: pip install '.[test]'")
    model = pin.buildModelFromXML(xml, pin.JointModelPlanar())
    parent = model.frames[model.getFrameId(frame_link)]
    frame = model.addFrame(pin.Frame("point", parent.parentJoint, parent.placement * pin.SE3(np.eye(3), point),
                                     pin.FrameType.OP_FRAME))
    data = model.createData()
    q = np.concatenate([[0.0, 0.0, 1.0, 0.0], q_urdf])      # x, y, cos theta, sin theta, joints
    M = pin.crba(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:2]
    return np.triu(M) + np.triu(M, 1).T, J


@pytest.mark.parametrize("link, s", [(0, 0.07), (2, 0.11), (3, 0.3)])
def test_unequal_links_agree_with_pinocchio(tmp_path, link, s):
    xml = unequal_urdf()
    chain = fw.read_urdf(write(tmp_path, xml))
    snake = chain.snake
    # the point at s along link `link`, in that link's own URDF frame (each link's head joint lies
    # along its frame's x axis in this file; the head's frame is flipped, its x axis is not)
    name = chain.link_names[link]
    rng = np.random.default_rng(27 + link)
    S = np.diag(np.concatenate([[1.0, 1.0, 1.0], chain.joint_signs]))     # d phi = sign d q
    for _ in range(4):
        q_urdf = rng.uniform(-2.0, 2.0, snake.n_joints)
        M_pin, J_pin = pinocchio_terms(xml, q_urdf, name, np.array([s, 0.0, 0.0]))
        q = snake.configuration(chain.model_joints(q_urdf))
        np.testing.assert_allclose(S @ snake.mass_matrix(q) @ S, M_pin, rtol=0, atol=1e-14 * np.abs(M_pin).max())
        np.testing.assert_allclose(snake.point_jacobian(q, link, s) @ S, J_pin, rtol=0, atol=1e-15)


def chain_of(*links_and_joints):
    return urdf_robot(urdf_link("a", 1.0, (0.05, 0, 0)), urdf_link("b", 1.0, (0.05, 0, 0)), urdf_link("tip"),
                      *links_and_joints)


@pytest.mark.parametrize("text, message", [
    (chain_of(urdf_joint("slide", "a", "b", (0.1, 0, 0), kind="prismatic"),
              urdf_joint("t", "b", "tip", (0.1, 0, 0), kind="fixed")), r"joint 'slide' is 'prismatic'"),
    (chain_of(urdf_joint("j", "a", "b", (0.1, 0, 0)), urdf_link("c", 1.0, (0.05, 0, 0)),
              urdf_joint("k", "b", "c", (0.1, 0, 0)), urdf_joint("l", "b", "tip", (0.1, 0, 0))),
     r"the rigid body of link 'b' has 2 revolute child joints \('k', 'l'\): not a serial chain"),
    (chain_of(urdf_joint("j", "a", "b", (0.1, 0, 0)), urdf_link("c", 1.0, (0.05, 0, 0)),
              urdf_joint("tilted", "b", "c", (0.1, 0, 0), axis=(0, 1, 0)),
              urdf_joint("t", "c", "tip", (0.1, 0, 0), kind="fixed")), r"joint 'tilted' turns about .* not a planar"),
    (urdf_robot(urdf_link("a", 1.0, (0.05, 0.01, 0)), urdf_link("b", 1.0, (0.05, 0, 0)), urdf_link("tip"),
                urdf_joint("j", "a", "b", (0.1, 0, 0)), urdf_joint("t", "b", "tip", (0.1, 0, 0), kind="fixed")),
     r"centre of mass of link 'a' lies 0.05 m along and -?0.01 m across"),
    (urdf_robot(urdf_link("a", 1.0, (0.05, 0, 0)), urdf_link("b", 1.0, (0.05, 0, 0)),
                urdf_joint("j", "a", "b", (0.1, 0, 0))), r"length of the last link 'b' is not defined"),
    (urdf_robot(urdf_link("a"), urdf_link("b", 1.0, (0.05, 0, 0)), urdf_link("tip"),
                urdf_joint("j", "a", "b", (0.1, 0, 0)), urdf_joint("t", "b", "tip", (0.1, 0, 0), kind="fixed")),
     r"link 'a' .* needs a mass > 0"),
    (urdf_robot(urdf_link("a", 1.0, (0.05, 0, 0)), urdf_link("tip"),
                urdf_joint("t", "a", "tip", (0.1, 0, 0), kind="fixed")), r"no revolute joint"),
    (urdf_robot(urdf_link("a", 1.0), urdf_joint("j", "a", "zz", (0.1, 0, 0))), r"child link 'zz' is not a <link>"),
    ("<robot><link name='a'/>", r"not valid XML"),
    ("<sdf version='1.6'/>", r"a URDF file has a <robot> root element, got <sdf>"),
])
def test_not_a_planar_chain_names_the_place(tmp_path, text, message):
    with pytest.raises(ProblemFileError, match=message):
        fw.read_urdf(write(tmp_path, text))


def test_tolerance_and_head_length(tmp_path):
    off = urdf_robot(urdf_link("a", 1.0, (0.05, 1e-7, 0)), urdf_link("b", 1.0, (0.05, 0, 0)),
                     urdf_joint("j", "a", "b", (0.1, 0, 0)))
    path = write(tmp_path, off)
    with pytest.raises(ProblemFileError, match="across"):
        fw.read_urdf(path, head_length=0.2)
    snake = fw.read_urdf(path, head_length=0.2, tol=1e-5).snake
    np.testing.assert_allclose(snake.lengths, [0.1, 0.2], rtol=1e-15)
    with pytest.raises(InputError, match="head_length must be a length > 0"):
        fw.read_urdf(path, head_length=-1.0)
    with pytest.raises(ProblemFileError, match="cannot read the URDF file"):
        fw.read_urdf(tmp_path / "missing.urdf")


def test_problem_file_keys(tmp_path):
    with pytest.raises(ProblemFileError, match=r"unknown key\(s\) \['length'\] in \[snake\]; allowed: "
                                               r"\['base_point', 'head_length', 'radius', 'urdf'\]"):
        fw.load_problem(urdf_problem(tmp_path, 'urdf = "robot.urdf"\nlength = 0.15'))
    problem = fw.load_problem(urdf_problem(tmp_path, 'urdf = "robot.urdf"\nbase_point = 0.05'))
    assert problem.task.snake.base_point == 0.05
    bad = urdf_problem(tmp_path, 'urdf = "missing.urdf"')
    with pytest.raises(ProblemFileError, match=r"from_urdf.toml: snake.urdf: .*missing.urdf: cannot read"):
        fw.load_problem(bad)
