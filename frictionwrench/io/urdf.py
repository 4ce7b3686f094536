"""Snakes from URDF files: a planar serial chain of revolute joints (docs/explore.md, "Your own robot").

A URDF (the ROS robot description, XML) describes links (``<inertial>``: mass, centre of mass,
inertia tensor) joined by joints (``<origin xyz rpy>`` in the parent link's frame, ``<axis>`` in
the child's). :func:`read_urdf` reads it with the standard library and reduces it to the
:class:`~frictionwrench.Snake` of docs/model.md section 1:

* links joined by ``fixed`` joints form one rigid body: their masses, centres of mass and
  inertias are merged (as Pinocchio merges them);
* the bodies must form one serial chain joined by ``revolute`` or ``continuous`` joints whose
  axes are parallel at the zero posture (one plane normal ``n``, each joint's axis ``+n`` or
  ``-n``); any other joint type, a branch or a tilted axis is an error naming the joint or link;
* link ``i`` runs from its tail joint to its head joint: link 1's tail is the root link's frame
  origin, the last link's head the origin of the tip link (the one link fixed to the last body
  that has no inertia, or ``tip_link``) or ``head_length`` beyond its tail along the link's
  ``x`` axis. The lengths are the distances in the plane;
* each body's centre of mass must lie on its link (off the line by at most :data:`TOL`
  times the link length, ``tol``); its inertia is the one about ``n`` through the body's COM.

Joint angles: frictionwrench's ``phi_i`` is the angle between links ``i`` and ``i + 1``
(counter-clockwise about ``n``), ``phi = sign * q_urdf + offset`` (:meth:`UrdfChain.model_joints`):
``sign`` is -1 for a joint whose axis is ``-n``, ``offset`` the angle at the URDF's zero posture
(0 for a snake that is straight there). Units: m, kg, kg m^2, rad, as in URDF.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, ProblemFileError
from ..model import PushingTask, Snake

#: joint types of the chain; ``fixed`` joints merge their child into the parent body
MOVABLE = ("revolute", "continuous")

#: default ``tol``: the largest distance of a body's COM from its link's segment, relative to the
#: link length, and the largest sine of the angle between two joint axes
TOL = 1e-9


@dataclass(frozen=True)
class UrdfChain:
    """A URDF reduced to a planar snake.

    Attributes
    ----------
    snake : Snake
        Lengths, masses, inertias and COMs of the chain's bodies, tail first.
    link_names : tuple of str
        The URDF link that starts each body (the root link, then the child of each joint).
    body_links : tuple of tuple of str
        Every URDF link of each body (the first one and those fixed to it).
    joint_names : tuple of str
        The chain's revolute joints, from the tail.
    joint_signs : ndarray, (n_a,)
        +1 where the joint's axis is the plane normal ``n``, -1 where it is ``-n``.
    joint_offsets : ndarray, (n_a,)
        ``phi`` (rad) at the URDF's zero posture.
    normal : ndarray, (3,)
        ``n`` in the root link's frame (the first joint's axis).
    source : str
        The file read.
    """

    snake: Snake
    link_names: tuple
    body_links: tuple
    joint_names: tuple
    joint_signs: np.ndarray
    joint_offsets: np.ndarray
    normal: np.ndarray
    source: str

    def model_joints(self, q_urdf):
        """frictionwrench's joint angles ``phi = sign * q + offset`` (rad) from URDF joint values (rad)."""
        return self.joint_signs * np.asarray(q_urdf, dtype=float) + self.joint_offsets

    def urdf_joints(self, phi):
        """URDF joint values (rad) from frictionwrench's joint angles ``phi`` (rad)."""
        return self.joint_signs * (np.asarray(phi, dtype=float) - self.joint_offsets)

    def link_index(self, link, name="link"):
        """The 0-based chain index of ``link``: a URDF link name (of any link of a body) or an index."""
        if isinstance(link, str):
            for i, names in enumerate(self.body_links):
                if link in names:
                    return i
            raise InputError(f"{name} = {link!r} is not a link of {self.source}; its links: "
                             f"{[n for names in self.body_links for n in names]}")
        if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 0 <= link < self.snake.n_links:
            raise InputError(f"{name} must be a URDF link name or a 0-based index 0..{self.snake.n_links - 1}, "
                             f"got {link!r}")
        return int(link)


# -- the XML -------------------------------------------------------------------------------
def _floats(where, text, count, default):
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        values = np.zeros(0)
    if values.size != count or not np.all(np.isfinite(values)):
        raise ProblemFileError(f"{where} must be {count} finite numbers, got {text!r}")
    return values


def _rotation(rpy):
    """URDF's fixed-axis roll, pitch, yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(element, where):
    """``(R, p)`` of an ``<origin>`` child of ``element`` (identity where absent)."""
    o = element.find("origin")
    if o is None:
        return np.eye(3), np.zeros(3)
    return (_rotation(_floats(f"{where} <origin rpy>", o.get("rpy"), 3, (0, 0, 0))),
            _floats(f"{where} <origin xyz>", o.get("xyz"), 3, (0, 0, 0)))


@dataclass
class _Inertial:
    mass: float
    com: np.ndarray       # (3,) in the link's frame
    inertia: np.ndarray   # (3, 3) about the COM, in the link's frame


def _inertial(link, where):
    el = link.find("inertial")
    if el is None:
        return _Inertial(0.0, np.zeros(3), np.zeros((3, 3)))
    R, p = _origin(el, f"{where} <inertial>")
    mass_el, inertia_el = el.find("mass"), el.find("inertia")
    mass = _floats(f"{where} <mass value>", None if mass_el is None else mass_el.get("value"), 1, (0.0,))[0]
    if mass < 0:
        raise ProblemFileError(f"{where} <mass value> must be >= 0 kg, got {mass:g}")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    v = dict(zip(keys, (_floats(f"{where} <inertia {k}>", None if inertia_el is None else inertia_el.get(k), 1,
                                (0.0,))[0] for k in keys)))
    I = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
    return _Inertial(float(mass), p, R @ I @ R.T)


@dataclass
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    R: np.ndarray
    p: np.ndarray
    axis: np.ndarray


def _joint(el, where, links):
    name = el.get("name", "?")
    here = f"{where}: joint {name!r}"
    kind = el.get("type")
    parent, child = el.find("parent"), el.find("child")
    if parent is None or child is None or parent.get("link") is None or child.get("link") is None:
        raise ProblemFileError(f"{here} needs <parent link=...> and <child link=...>")
    for role, link in (("parent", parent.get("link")), ("child", child.get("link"))):
        if link not in links:
            raise ProblemFileError(f"{here}: its {role} link {link!r} is not a <link> of the file")
    R, p = _origin(el, here)
    axis_el = el.find("axis")
    axis = _floats(f"{here} <axis xyz>", None if axis_el is None else axis_el.get("xyz"), 3, (1, 0, 0))
    if kind in MOVABLE and not np.linalg.norm(axis) > 0:
        raise ProblemFileError(f"{here}: <axis xyz> must not be zero")
    return _Joint(name, kind, parent.get("link"), child.get("link"), R, p, axis / (np.linalg.norm(axis) or 1.0))


def _parse(path):
    """Links (name -> _Inertial) and joints of the URDF file ``path``."""
    where = str(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise ProblemFileError(f"{where}: cannot read the URDF file: {exc.strerror or exc}") from None
    except ET.ParseError as exc:
        raise ProblemFileError(f"{where}: not valid XML: {exc}") from None
    if root.tag != "robot":
        raise ProblemFileError(f"{where}: a URDF file has a <robot> root element, got <{root.tag}>")
    links = {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name or name in links:
            raise ProblemFileError(f"{where}: every <link> needs a unique name, got {name!r}")
        links[name] = _inertial(el, f"{where}: link {name!r}")
    if not links:
        raise ProblemFileError(f"{where}: no <link> elements")
    return where, links, [_joint(el, where, links) for el in root.findall("joint")]


# -- the chain -----------------------------------------------------------------------------
def _bodies(where, links, joints):
    """Walk the tree from its root: the bodies (lists of ``(link, R, p)`` in the body's first frame,
    zero posture) and the movable joints between consecutive bodies."""
    children = {}
    for j in joints:
        if j.kind not in MOVABLE + ("fixed",):
            raise ProblemFileError(f"{where}: joint {j.name!r} is {j.kind!r}: a planar snake has revolute (or "
                                   "continuous) joints, and fixed ones inside a rigid body")
        children.setdefault(j.parent, []).append(j)
    roots = sorted(set(links) - {j.child for j in joints})
    if len(roots) != 1 or len({j.child for j in joints}) != len(joints):
        raise ProblemFileError(f"{where}: the links must form one tree (one root link, one parent joint per "
                               f"link), got root links {roots}")
    bodies, chain, first = [], [], roots[0]
    while first is not None:
        body, movable, stack = [], [], [(first, np.eye(3), np.zeros(3))]
        while stack:
            name, R, p = stack.pop()
            body.append((name, R, p))
            for j in children.get(name, []):
                if j.kind == "fixed":
                    stack.append((j.child, R @ j.R, p + R @ j.p))
                else:
                    movable.append((j, R, p))
        if len(movable) > 1:
            raise ProblemFileError(f"{where}: the rigid body of link {first!r} has {len(movable)} revolute child "
                                   f"joints ({', '.join(repr(m[0].name) for m in movable)}): not a serial chain")
        bodies.append(body)
        chain.append(movable[0] if movable else None)
        first = movable[0][0].child if movable else None
    if len(bodies) < 2:
        raise ProblemFileError(f"{where}: no revolute joint: a snake needs at least 2 links")
    return bodies, chain[:-1]


def _rotations(chain):
    """World rotations (zero posture, root link = identity) of each body's first frame."""
    R = [np.eye(3)]
    for j, Rl, _ in chain:           # the joint's parent link is turned by Rl in its body's first frame
        R.append(R[-1] @ Rl @ j.R)
    return R


def _merged(links, body, normal):
    """Mass (kg), COM (3,) in the body's first frame (m) and inertia about ``normal`` through that COM
    (kg m^2) of the links of ``body`` (``(name, R, p)`` in that frame)."""
    parts = [(links[name], R, p) for name, R, p in body]
    mass = sum(part.mass for part, _, _ in parts)
    if not mass > 0:
        return 0.0, np.zeros(3), 0.0
    massive = [(part, R, p) for part, R, p in parts if part.mass > 0]
    com = (massive[0][2] + massive[0][1] @ massive[0][0].com if len(massive) == 1 else
           sum(part.mass * (p + R @ part.com) for part, R, p in massive) / mass)
    inertia = 0.0
    for part, R, p in parts:
        d = p + R @ part.com - com
        d_perp = d - (d @ normal) * normal                         # Steiner: the distance from the axis
        inertia += normal @ (R @ part.inertia @ R.T) @ normal + part.mass * (d_perp @ d_perp)
    return mass, com, inertia


def _tip(where, links, body, tip_link, head_length):
    """The head end of the last body, in its first frame: the origin of ``tip_link``, of its one
    massless fixed link, or ``head_length`` along its x axis."""
    names = [name for name, _, _ in body]
    if tip_link is not None:
        if tip_link not in names[1:]:
            raise InputError(f"tip_link = {tip_link!r} is not a link fixed to the last link {names[0]!r} of "
                             f"{where}; those are: {names[1:]}")
        return next(p for name, _, p in body if name == tip_link)
    if head_length is not None:
        return np.array([float(head_length), 0.0, 0.0])
    tips = [(name, p) for name, _, p in body[1:] if links[name].mass == 0]
    if len(tips) != 1:
        raise ProblemFileError(
            f"{where}: the length of the last link {names[0]!r} is not defined by a joint: fix one massless "
            f"link at its head end (a tip), or give tip_link= or head_length= (m); massless links fixed to it: "
            f"{[name for name, _ in tips]}")
    return tips[0][1]


def _plane(where, chain, R, tol):
    """The plane normal ``n`` (world) and each joint's sign (+1: axis ``+n``, -1: ``-n``)."""
    axes = [R[i + 1] @ j.axis for i, (j, _, _) in enumerate(chain)]      # the axis is in the child's frame
    normal = axes[0]
    signs = []
    for (j, _, _), a in zip(chain, axes):
        if np.linalg.norm(np.cross(a, normal)) > tol:
            raise ProblemFileError(f"{where}: joint {j.name!r} turns about {np.round(a, 6).tolist()} (in the root "
                                   f"link's frame), not parallel to joint {chain[0][0].name!r}'s axis "
                                   f"{np.round(normal, 6).tolist()}: not a planar chain")
        signs.append(1.0 if a @ normal > 0 else -1.0)
    return normal, np.array(signs)


def _on_link(where, name, com, u, length, normal, tol):
    """The distance (m) along ``u`` of ``com`` (from the link's tail), checked to lie on the link."""
    along, off = com @ u, com @ np.cross(normal, u)
    if abs(off) > tol * length or not -tol * length <= along <= (1 + tol) * length:
        raise ProblemFileError(
            f"{where}: the centre of mass of link {name!r} lies {along:.6g} m along and {off:.3g} m across the "
            f"line from its tail to its head ({length:.6g} m long): the planar snake model needs it on that "
            f"segment (within tol = {tol:g} of the length)")
    return min(max(along, 0.0), length)


def _project(v, normal):
    return v - (v @ normal) * normal


def read_urdf(path, *, tip_link=None, head_length=None, tol=TOL):
    """Read a planar serial chain from the URDF file ``path`` (see the module docstring).

    Parameters
    ----------
    path : str or Path
    tip_link : str, optional
        A link fixed to the last body whose origin is the head end of the last link; default the
        one massless link fixed to it.
    head_length : float, optional
        The last link's length (m) along its frame's x axis, for files without a tip link.
    tol : float
        Relative tolerance of the planarity checks (joint axes parallel, COMs on their links).

    Returns
    -------
    UrdfChain
        Raises :class:`~frictionwrench.errors.ProblemFileError` naming the file and the joint or link
        where the file is not a planar serial chain.
    """
    if head_length is not None and not (np.isfinite(head_length) and head_length > 0):
        raise InputError(f"head_length must be a length > 0 (m), got {head_length!r}")
    if not (isinstance(tol, (int, float)) and 0 <= tol < 0.1):
        raise InputError(f"tol must be a number in 0 .. 0.1 (relative), got {tol!r}")
    where, links, joints = _parse(Path(path))
    bodies, chain = _bodies(where, links, joints)
    R = _rotations(chain)
    normal, signs = _plane(where, chain, R, tol)
    # each link in its own body's frame (its tail at the origin), so that exact numbers stay exact
    heads = [pl + Rl @ j.p for j, Rl, pl in chain] + [_tip(where, links, bodies[-1], tip_link, head_length)]
    lengths, u = [], []
    for i, body in enumerate(bodies):
        d = _project(heads[i], R[i].T @ normal)
        lengths.append(float(np.linalg.norm(d)))
        if not lengths[-1] > 0:
            raise ProblemFileError(f"{where}: link {body[0][0]!r} has zero length in the plane: its tail and head "
                                   "(joint origins) coincide")
        u.append(d / lengths[-1])
    masses, inertias, com = [], [], []
    for i, body in enumerate(bodies):
        mass, c, inertia = _merged(links, body, R[i].T @ normal)
        if not (mass > 0 and inertia > 0):
            raise ProblemFileError(f"{where}: link {body[0][0]!r} (with the links fixed to it) needs a mass > 0 and "
                                   f"an inertia about the joint axis > 0 (its <inertial>), got {mass:g} kg, "
                                   f"{inertia:g} kg m^2")
        masses.append(mass)
        inertias.append(inertia)
        n_b = R[i].T @ normal
        com.append(_on_link(where, body[0][0], _project(c, n_b), u[i], lengths[i], n_b, tol))
    u = [Ri @ v for Ri, v in zip(R, u)]                                     # in the root link's frame
    x_axis = u[0]
    angle = [math.atan2(np.cross(x_axis, v) @ normal, x_axis @ v) for v in u]
    offsets = np.angle(np.exp(1j * np.diff(angle)))
    snake = Snake(np.array(lengths), np.array(masses), np.array(inertias), com=np.array(com))
    return UrdfChain(snake, tuple(b[0][0] for b in bodies), tuple(tuple(n for n, _, _ in b) for b in bodies),
                     tuple(j.name for j, _, _ in chain), signs, offsets, normal, where)


def load_urdf(path, *, contact_link, obj, wheel_links=None, contact_position=None, side=1, wheel_positions=None,
              mu=0.1, g=9.81, tip_link=None, head_length=None, tol=TOL):
    """A :class:`~frictionwrench.PushingTask` whose snake is the planar chain of the URDF file ``path``.

    ``contact_link`` and ``wheel_links`` are URDF link names (any link of a body: the ones fixed to
    it too) or 0-based chain indices; ``obj`` is the pushed :class:`~frictionwrench.RigidObject`
    (the URDF describes the snake only); the other arguments are those of
    :class:`~frictionwrench.PushingTask` (positions in m from each link's tail joint) and of
    :func:`read_urdf`. The joint angles of the task are frictionwrench's ``phi``
    (:meth:`UrdfChain.model_joints` maps URDF joint values to them).
    """
    if obj is None:
        raise InputError("obj is required: the URDF describes the snake only; pass a RigidObject (kg, kg m^2)")
    chain = read_urdf(path, tip_link=tip_link, head_length=head_length, tol=tol)
    contact = chain.link_index(contact_link, "contact_link")
    wheels = None if wheel_links is None else tuple(chain.link_index(k, "wheel_links") for k in wheel_links)
    return PushingTask(chain.snake, obj, contact, contact_position, side, wheels,
                       None if wheel_positions is None else tuple(wheel_positions), mu, g)


def problem_snake(problem_file, urdf, head_length=None):
    """The snake of a problem file's ``[snake] urdf`` (a path relative to ``problem_file``); errors name both."""
    try:
        return read_urdf(Path(problem_file).parent / urdf, head_length=head_length).snake
    except ProblemFileError as exc:
        raise ProblemFileError(f"{problem_file}: snake.urdf: {exc}") from None
