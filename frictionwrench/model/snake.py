"""Planar snake robot: a floating-base chain of rigid links (MODEL.md section 1).

Frames and units: the inertial frame {N} is the plane's world frame; lengths in m,
masses in kg, rotational inertias in kg m^2 about each link's centre of mass (COM),
angles in rad. Generalized coordinates ``q = [x_1, y_1, theta_1, phi_1 .. phi_na]``:
the base point of link 1 (the tail) and its angle in {N}, then the relative joint
angles, ``theta_{i+1} = theta_i + phi_i``. Links are numbered 0..n_l-1 in Python
(link 1 of the paper is index 0). Link i+1 is attached at the head end of link i.
"""

from dataclasses import dataclass

import numpy as np

from .._checks import as_scalar, as_vector, per_link
from ..errors import InputError


def perp(v):
    """Rotate planar vectors by +90 deg: ``z x v`` (works on (..., 2) arrays)."""
    v = np.asarray(v, dtype=float)
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def unit(theta):
    """Unit vector(s) along angle(s) ``theta`` (rad)."""
    theta = np.asarray(theta, dtype=float)
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


@dataclass(frozen=True)
class Snake:
    """A planar snake robot of ``n_links >= 2`` links.

    Parameters
    ----------
    lengths, masses, inertias : array_like, shape (n_l,)
        Link lengths (m), masses (kg) and rotational inertias about the COM (kg m^2).
    com : array_like, shape (n_l,), optional
        Distance of each link's COM from its tail end along the link (m); default
        the middle, ``lengths / 2``.
    base_point : float
        Distance (m) from the tail end of link 1 to the point whose position is
        ``(x_1, y_1)``. A convention: no metric depends on it (MODEL.md section 6).
    """

    lengths: np.ndarray
    masses: np.ndarray
    inertias: np.ndarray
    com: np.ndarray = None
    base_point: float = 0.0

    def __post_init__(self):
        lengths = as_vector("lengths", self.lengths, positive=True)
        n = lengths.size
        if n < 2:
            raise InputError(f"lengths must describe at least 2 links, got {n}")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        set_("lengths", lengths)
        set_("masses", per_link("masses", self.masses, n, positive=True))
        set_("inertias", per_link("inertias", self.inertias, n, positive=True))
        com = lengths / 2 if self.com is None else per_link("com", self.com, n, nonnegative=True)
        if np.any(com > lengths):
            raise InputError(f"com must lie on each link (0 <= com <= length), got {com.tolist()}")
        set_("com", com)
        set_("base_point", as_scalar("base_point", self.base_point))
        for arr in (self.lengths, self.masses, self.inertias, self.com):
            arr.setflags(write=False)

    @classmethod
    def uniform(cls, n_links, length, mass, inertia, **kw):
        """A snake of ``n_links`` identical links."""
        if isinstance(n_links, bool) or not isinstance(n_links, (int, np.integer)) or n_links < 2:
            raise InputError(f"n_links must be an integer >= 2, got {n_links!r}")
        return cls(np.full(n_links, float(length)), mass, inertia, **kw)

    @property
    def n_links(self):
        return self.lengths.size

    @property
    def n_joints(self):
        """Number of actuated joints ``n_a = n_l - 1``."""
        return self.n_links - 1

    @property
    def n_dof(self):
        """Number of generalized coordinates ``n_s = n_a + 3``."""
        return self.n_links + 2

    def check_q(self, q, name="q"):
        """Validate a configuration vector of length ``n_s``."""
        return as_vector(name, q, self.n_dof)

    def configuration(self, joints, base=(0.0, 0.0, 0.0)):
        """``q`` from joint angles (rad) and the base pose ``(x_1, y_1, theta_1)`` (m, m, rad)."""
        joints = as_vector("joints", joints, self.n_joints)
        base = as_vector("base", base, 3)
        return np.concatenate([base, joints])

    # -- kinematics -------------------------------------------------------------------
    def link_angles(self, q):
        """Absolute link angles ``theta_i`` in {N} (rad), shape (n_l,)."""
        q = self.check_q(q)
        return q[2] + np.concatenate([[0.0], np.cumsum(q[3:])])

    def joint_positions(self, q):
        """Tail ends of the links in {N} (m), shape (n_l + 1, 2); the last row is the head tip."""
        q = self.check_q(q)
        u = unit(self.link_angles(q))
        tail = q[:2] - self.base_point * u[0]
        return tail + np.vstack([np.zeros(2), np.cumsum(self.lengths[:, None] * u, axis=0)])

    def point_position(self, q, link, s):
        """Position in {N} (m) of the point at distance ``s`` (m) from the tail of ``link``."""
        return self.joint_positions(q)[link] + s * unit(self.link_angles(q)[link])

    def com_positions(self, q):
        """Link COM positions in {N} (m), shape (n_l, 2)."""
        u = unit(self.link_angles(q))
        return self.joint_positions(q)[:-1] + self.com[:, None] * u

    def point_jacobian(self, q, link, s):
        """Jacobian (2 x n_s) of the velocity in {N} of a point fixed on ``link``.

        ``v_p = J qdot``; the point lies at distance ``s`` (m) from the link's tail.
        Column of theta_1: ``z x (p - base)``; of phi_k (k < link): ``z x (p - joint_k)``.
        """
        joints = self.joint_positions(q)
        p = joints[link] + s * unit(self.link_angles(q)[link])
        J = np.zeros((2, self.n_dof))
        J[:, :2] = np.eye(2)
        J[:, 2] = perp(p - q[:2])
        for k in range(link):  # joint k sits at the tail of link k + 1
            J[:, 3 + k] = perp(p - joints[k + 1])
        return J

    def angular_jacobian(self, link):
        """Row (n_s,) mapping qdot to the angular velocity of ``link`` (rad/s)."""
        row = np.zeros(self.n_dof)
        row[2] = 1.0
        row[3:3 + link] = 1.0
        return row

    def link_jacobians(self, q):
        """COM twist Jacobians ``J_i`` (eq. 3), shape (n_l, 3, n_s): ``[vx, vy, omega] = J_i qdot``."""
        q = self.check_q(q)
        J = np.empty((self.n_links, 3, self.n_dof))
        for i in range(self.n_links):
            J[i, :2] = self.point_jacobian(q, i, self.com[i])
            J[i, 2] = self.angular_jacobian(i)
        return J

    def mass_matrix(self, q):
        """Mass matrix ``M_s = sum_i J_i^T diag(m_i, m_i, I_i) J_i`` (eq. 4), kg / kg m / kg m^2."""
        J = self.link_jacobians(q)
        w = np.stack([self.masses, self.masses, self.inertias], axis=1)  # (n_l, 3)
        return np.einsum("ira,ir,irb->ab", J, w, J)

    def actuation(self):
        """Actuation matrix ``B = [0_(3 x na); 1_(na)]`` (eq. 5), shape (n_s, n_a)."""
        return np.vstack([np.zeros((3, self.n_joints)), np.eye(self.n_joints)])

    def center_of_mass(self, q):
        """The snake's COM in {N} (m)."""
        return self.masses @ self.com_positions(q) / self.masses.sum()

    def com_polar(self, q, link, s):
        """Polar coordinates ``(|COM|, angle COM)`` of the snake's COM (m, rad in (-pi, pi]).

        Taken relative to the point at distance ``s`` from the tail of ``link``, in that
        link's frame (x along the link, y = z x x): the parameterization of Fig. 2.
        """
        theta = self.link_angles(q)[link]
        d = self.center_of_mass(q) - self.point_position(q, link, s)
        c, s_ = np.cos(theta), np.sin(theta)
        local = np.array([c * d[0] + s_ * d[1], -s_ * d[0] + c * d[1]])
        return float(np.hypot(*local)), float(np.arctan2(local[1], local[0]))
