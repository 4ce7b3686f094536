"""Planar snake robot: a floating-base chain of rigid links (docs/model.md section 1).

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
    out = np.empty_like(v)
    out[..., 0] = -v[..., 1]
    out[..., 1] = v[..., 0]
    return out


def unit(theta):
    """Unit vector(s) along angle(s) ``theta`` (rad), shape (..., 2)."""
    theta = np.asarray(theta, dtype=float)
    out = np.empty(theta.shape + (2,))
    out[..., 0] = np.cos(theta)
    out[..., 1] = np.sin(theta)
    return out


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
        ``(x_1, y_1)``. A convention: no metric depends on it (docs/model.md section 6).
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
        """Validate configurations: shape (n_s,) or (K, n_s) with K >= 1, finite (m, m, rad, rad ...)."""
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be numbers with shape ({self.n_dof},) or (K, {self.n_dof}), "
                             f"got {q!r}") from None
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.n_dof or arr.size == 0:
            raise InputError(f"{name} must have shape ({self.n_dof},) or (K, {self.n_dof}) with K >= 1 "
                             f"(x_1, y_1, theta_1 and {self.n_joints} joint angles), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{name} must be finite, got {arr.tolist() if arr.ndim == 1 else 'a non-finite value'}")
        return arr

    def configuration(self, joints, base=(0.0, 0.0, 0.0)):
        """``q`` from joint angles (rad) and the base pose ``(x_1, y_1, theta_1)`` (m, m, rad)."""
        joints = as_vector("joints", joints, self.n_joints)
        base = as_vector("base", base, 3)
        return np.concatenate([base, joints])

    # -- kinematics (docs/model.md section 1) ----------------------------------------------
    # Every method takes one configuration q (n_s,) or a batch (K, n_s) and returns arrays
    # with the same leading axis. Positions are built as offsets from the base point
    # (x_1, y_1): Jacobians, mass matrix and every metric use differences of offsets only,
    # so they do not depend on where the base is at all (docs/model.md section 6);
    # absolute positions add (x_1, y_1) at the end.
    def link_angles(self, q):
        """Absolute link angles ``theta_i`` in {N} (rad), shape (..., n_l)."""
        q = self.check_q(q)
        zero = np.zeros(q.shape[:-1] + (1,))
        return q[..., 2:3] + np.concatenate([zero, np.cumsum(q[..., 3:], axis=-1)], axis=-1)

    def _chain(self, q):
        """Link directions ``u`` (..., n_l, 2) and tail ends relative to the base point (..., n_l + 1, 2)."""
        u = unit(self.link_angles(q))
        r = np.zeros(u.shape[:-2] + (self.n_links + 1, 2))
        np.cumsum(self.lengths[:, None] * u, axis=-2, out=r[..., 1:, :])
        r -= self.base_point * u[..., :1, :]
        return u, r

    def joint_offsets(self, q):
        """Tail ends of the links relative to the base point ``(x_1, y_1)``, in {N} axes (m).

        Shape (..., n_l + 1, 2); the last row is the head tip.
        """
        return self._chain(q)[1]

    def joint_positions(self, q):
        """Tail ends of the links in {N} (m), shape (..., n_l + 1, 2); the last row is the head tip."""
        q = self.check_q(q)
        return q[..., None, :2] + self.joint_offsets(q)

    def _point_offsets(self, chain, links, s):
        """Offsets from the base point (m) of points at ``s`` from the tails of ``links``: (..., m, 2)."""
        u, r = chain
        links = np.asarray(links, dtype=int)
        return r[..., links, :] + np.asarray(s, dtype=float)[:, None] * u[..., links, :]

    def point_position(self, q, link, s):
        """Position in {N} (m) of the point at distance ``s`` (m) from the tail of ``link``: (..., 2)."""
        q = self.check_q(q)
        return q[..., :2] + self._point_offsets(self._chain(q), [link], [s])[..., 0, :]

    def com_positions(self, q):
        """Link COM positions in {N} (m), shape (..., n_l, 2)."""
        q = self.check_q(q)
        return q[..., None, :2] + self._point_offsets(self._chain(q), np.arange(self.n_links), self.com)

    def point_jacobians(self, q, links, s):
        """Jacobians (..., m, 2, n_s) of the velocities in {N} of points fixed on ``links``.

        ``v_p = J qdot``; point j lies at distance ``s[j]`` (m) from the tail of ``links[j]``.
        Columns: x_1, y_1 the identity; theta_1 ``z x (p - base)``; phi_k ``z x (p - joint_k)``
        for the joints below the point's link (joint k sits at the tail of link k + 1), else 0.
        """
        return self._jacobians(self._chain(q), links, s)

    def _jacobians(self, chain, links, s):
        links = np.asarray(links, dtype=int)
        joints = chain[1]                                                      # (..., n_l + 1, 2)
        p = self._point_offsets(chain, links, s)                               # (..., m, 2)
        J = np.zeros(p.shape[:-2] + (links.size, 2, self.n_dof))
        J[..., 0, 0] = J[..., 1, 1] = 1.0
        J[..., 0, 2], J[..., 1, 2] = -p[..., 1], p[..., 0]                    # z x (p - base)
        moves = np.arange(self.n_joints)[None, :] < links[:, None]             # (m, n_a): joint k moves the point
        # z x (p - joint_k) for the joints k below the point's link (joint k at the tail of link k + 1)
        np.multiply(joints[..., None, 1:-1, 1] - p[..., :, None, 1], moves, out=J[..., 0, 3:])
        np.multiply(p[..., :, None, 0] - joints[..., None, 1:-1, 0], moves, out=J[..., 1, 3:])
        return J

    def point_jacobian(self, q, link, s):
        """Jacobian (..., 2, n_s) of the velocity in {N} of the point at ``s`` (m) from the tail of ``link``."""
        return self.point_jacobians(q, [link], [s])[..., 0, :, :]

    def angular_jacobians(self):
        """Rows (n_l, n_s) mapping qdot to the angular velocities of the links (rad/s); constant."""
        rows = np.zeros((self.n_links, self.n_dof))
        rows[:, 2] = 1.0
        rows[:, 3:] = np.arange(self.n_joints)[None, :] < np.arange(self.n_links)[:, None]
        return rows

    def link_jacobians(self, q):
        """COM twist Jacobians ``J_i`` (eq. 3), shape (..., n_l, 3, n_s): ``[vx, vy, omega] = J_i qdot``."""
        Jp = self.point_jacobians(q, np.arange(self.n_links), self.com)
        ang = np.broadcast_to(self.angular_jacobians()[:, None, :], Jp.shape[:-2] + (1, self.n_dof))
        return np.concatenate([Jp, ang], axis=-2)

    def mass_matrix(self, q):
        """Mass matrix ``M_s = sum_i J_i^T diag(m_i, m_i, I_i) J_i`` (eq. 4), shape (..., n_s, n_s).

        Units kg (translations), kg m (couplings), kg m^2 (rotations).
        """
        return self._mass(self.point_jacobians(q, np.arange(self.n_links), self.com))

    def _mass(self, Jcom):
        """``M_s`` from the COM point Jacobians (..., n_l, 2, n_s)."""
        X = (np.sqrt(self.masses)[:, None, None] * Jcom).reshape(Jcom.shape[:-3] + (2 * self.n_links, self.n_dof))
        ang = self.angular_jacobians()
        M = np.swapaxes(X, -1, -2) @ X + (ang.T * self.inertias) @ ang
        return 0.5 * (M + np.swapaxes(M, -1, -2))

    def assembly_terms(self, q, links, s):
        """One pass over the chain for the contact assembly: link directions ``u`` (..., n_l, 2),
        the point Jacobians (..., m, 2, n_s) of the points at ``s`` on ``links`` (as
        :meth:`point_jacobians`) and the mass matrix (..., n_s, n_s) (as :meth:`mass_matrix`)."""
        chain = self._chain(q)
        n_l = self.n_links
        J = self._jacobians(chain, np.concatenate([np.arange(n_l), np.asarray(links, dtype=int)]),
                            np.concatenate([self.com, np.asarray(s, dtype=float)]))
        return chain[0], J[..., n_l:, :, :], self._mass(J[..., :n_l, :, :])

    def actuation(self):
        """Actuation matrix ``B = [0_(3 x na); 1_(na)]`` (eq. 5), shape (n_s, n_a)."""
        return np.vstack([np.zeros((3, self.n_joints)), np.eye(self.n_joints)])

    def _com_offset(self, chain):
        """The snake's COM relative to the base point, in {N} axes (m), shape (..., 2)."""
        return self.masses @ self._point_offsets(chain, np.arange(self.n_links), self.com) / self.masses.sum()

    def center_of_mass(self, q):
        """The snake's COM in {N} (m), shape (..., 2)."""
        q = self.check_q(q)
        return q[..., :2] + self._com_offset(self._chain(q))

    def com_in_link_frame(self, q, link, s):
        """The snake's COM relative to the point at ``s`` (m) from the tail of ``link``, in that
        link's frame (x along the link from tail to head, y = z x x), shape (..., 2) in m."""
        chain = self._chain(q)
        u = chain[0][..., link, :]
        d = self._com_offset(chain) - self._point_offsets(chain, [link], [s])[..., 0, :]
        return np.stack([np.sum(d * u, axis=-1), np.sum(d * perp(u), axis=-1)], axis=-1)

    def com_polar(self, q, link, s):
        """Polar coordinates ``(|COM|, angle COM)`` of the snake's COM (m, rad in (-pi, pi]).

        Of :meth:`com_in_link_frame` (the parameterization of Fig. 2); floats for one
        configuration, arrays (K,) for a batch.
        """
        local = self.com_in_link_frame(q, link, s)
        r, angle = np.hypot(local[..., 0], local[..., 1]), np.arctan2(local[..., 1] + 0.0, local[..., 0])
        return (float(r), float(angle)) if local.ndim == 1 else (r, angle)
