"""The coupled snake-object contact system at one configuration (MODEL.md sections 2-3).

Assembles the constraint matrix ``A = [-J_s, G^T]`` (eq. 12), the stacked inertia
``I = blockdiag(M_s, I_obj)`` (eq. 14), the Delassus matrix ``D = A I^-1 A^T`` (the
metric tensor of the constraint basis, eq. 20) and the torque map
``C = A I^-1 [B; 0]``, so that the constraint accelerations are
``w = D lambda + C tau + c_ext``. Rows: the object contact first, then the wheels in
link order (scenario 1 has no wheel rows). Units: forces N, torques N m,
accelerations m/s^2 and rad/s^2, all vectors in the world frame {N}.

Options of the task (:class:`PushingTask`): ``contact_type = "point"`` gives the
contact two bilateral rows (world x, then y; ``lambda`` free) instead of one
unilateral row along the normal. ``welded_base = True`` fixes the base coordinates
``q[:3]``: the system is written in the joint coordinates only, i.e. the first three
columns of ``J_s``, rows of ``B`` and rows and columns of ``M_s`` are dropped
(``n_s = n_a``, ``B = 1``, ``A`` has ``n_a + 3`` columns).
"""

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from .._checks import as_vector
from ..errors import InputError
from ..model.snake import perp, unit
from ..model.task import PushingTask, check_scenario


@dataclass(frozen=True)
class ContactSystem:
    """Matrices of the contact-force problem for one task, configuration and scenario."""

    task: PushingTask
    q: np.ndarray
    scenario: int
    mu: float
    A: np.ndarray        #: (n_c, n_s + 3) constraint matrix, eq. 12 (n_s = n_a for a welded base)
    J_s: np.ndarray      #: (n_c, n_s) robot (hand) Jacobian
    G: np.ndarray        #: (3, n_c) grasp matrix, zero columns for the wheels
    M_s: np.ndarray      #: (n_s, n_s) snake mass matrix
    I_obj: np.ndarray    #: (3, 3) object inertia, eq. 6
    B: np.ndarray        #: (n_s, n_a) actuation matrix, eq. 5
    D: np.ndarray        #: (n_c, n_c) Delassus matrix A I^-1 A^T
    C: np.ndarray        #: (n_c, n_a) torque map A I^-1 [B; 0]
    c_ext: np.ndarray    #: (n_c,) A I^-1 [0; f_obj]
    lo: np.ndarray       #: (n_c,) lower bounds of lambda
    hi: np.ndarray       #: (n_c,) upper bounds of lambda
    W: np.ndarray        #: (n_a, n_a) torque-region metric B^T M_s^-1 B, eq. 34
    Minv_B: np.ndarray   #: (n_s, n_a) M_s^-1 B
    Minv_Js: np.ndarray  #: (n_s, n_c) M_s^-1 J_s^T

    @classmethod
    def assemble(cls, task, q, scenario, mu=None):
        """Build the system for ``task`` at configuration ``q`` (n_s,) in ``scenario`` 1, 2 or 3.

        ``mu`` overrides ``task.mu`` (scenario 2 only).
        """
        scenario = check_scenario(scenario)
        snake = task.snake
        q = snake.check_q(q)
        mu = task.mu if mu is None else float(as_vector("mu", mu, 1, nonnegative=True)[0])
        theta = snake.link_angles(q)
        # object contact row: n . (v_obj,p - v_link,p) >= 0
        c_link, s_c = task.contact_link, task.contact_position
        n_vec = task.side * perp(unit(theta[c_link]))
        t_vec = unit(theta[c_link])
        p = snake.point_position(q, c_link, s_c)
        com_obj = p + task.obj.com_offset[0] * t_vec + task.obj.com_offset[1] * n_vec
        r = p - com_obj
        if task.contact_type == "point":  # bilateral: world x and y components, both free
            rows_J = list(snake.point_jacobian(q, c_link, s_c))
            rows_G = [np.array([1.0, 0.0, -r[1]]), np.array([0.0, 1.0, r[0]])]
            lo, hi = [-np.inf, -np.inf], [np.inf, np.inf]
        else:
            rows_J = [n_vec @ snake.point_jacobian(q, c_link, s_c)]
            rows_G = [np.array([n_vec[0], n_vec[1], r[0] * n_vec[1] - r[1] * n_vec[0]])]
            lo, hi = [0.0], [np.inf]
        if scenario != 1:  # wheel rows: no lateral slip t_k . v_k = 0 (eq. 10)
            b = task.friction_bounds(mu) if scenario == 2 else np.full(len(task.wheel_links), np.inf)
            for k, s_k, b_k in zip(task.wheel_links, task.wheel_positions, b):
                rows_J.append(perp(unit(theta[k])) @ snake.point_jacobian(q, k, s_k))
                rows_G.append(np.zeros(3))
                lo.append(-b_k)
                hi.append(b_k)
        J_s = np.array(rows_J)
        G = np.array(rows_G).T
        M_s = snake.mass_matrix(q)
        B = snake.actuation()
        if task.welded_base:  # base coordinates fixed: keep the joint coordinates only
            J_s, M_s, B = J_s[:, 3:], M_s[3:, 3:], B[3:]
        A = np.hstack([-J_s, G.T])
        I_obj = task.obj.inertia_matrix
        chol = cho_factor(M_s)
        Minv_B = cho_solve(chol, B)
        Minv_Js = cho_solve(chol, J_s.T)
        D = J_s @ Minv_Js + G.T @ np.linalg.solve(I_obj, G)
        D = 0.5 * (D + D.T)
        C = -J_s @ Minv_B
        c_ext = G.T @ np.linalg.solve(I_obj, np.asarray(task.external_wrench))
        W = B.T @ Minv_B
        return cls(task, q, scenario, mu, A, J_s, G, M_s, I_obj, B, D, C, c_ext,
                   np.array(lo), np.array(hi), 0.5 * (W + W.T), Minv_B, Minv_Js)

    @property
    def n_rows(self):
        return self.D.shape[0]

    @property
    def n_contact_rows(self):
        """Rows of the object contact: 1 (``"normal"``) or 2 (``"point"``), before the wheel rows."""
        return 2 if self.task.contact_type == "point" else 1

    @property
    def row_names(self):
        """``"contact"`` (or ``"contact x"``, ``"contact y"``) then ``"wheel <link>"``, the link
        numbered as problem files count it (1..n_links; ``task.wheel_links`` are 0-based)."""
        wheels = [f"wheel {k + 1}" for k in self.task.wheel_links] if self.scenario != 1 else []
        contact = ["contact x", "contact y"] if self.n_contact_rows == 2 else ["contact"]
        return contact + wheels

    def check_tau(self, tau):
        """Validate joint torques (N m), shape (n_a,) or (N, n_a)."""
        tau = np.asarray(tau, dtype=float)
        n_a = self.B.shape[1]
        if tau.ndim == 1:
            return as_vector("tau", tau, n_a)
        if tau.ndim != 2 or tau.shape[1] != n_a or not np.all(np.isfinite(tau)):
            raise InputError(f"tau must be finite with shape ({n_a},) or (N, {n_a}), got {tau.shape}")
        return tau

    def c(self, tau):
        """``c = A I^-1 f`` for torques ``tau`` (n_a,) or (N, n_a) (m/s^2)."""
        return self.check_tau(tau) @ self.C.T + self.c_ext

    def accelerations(self, tau, lam):
        """``a = I^-1 (f + A^T lambda)`` (eq. 14): returns ``(qddot_s, a_obj)`` (batched on the first axis)."""
        tau = np.asarray(tau, dtype=float)
        lam = np.asarray(lam, dtype=float)
        qdd = tau @ self.Minv_B.T - lam @ self.Minv_Js.T
        f_obj = np.asarray(self.task.external_wrench)
        a_obj = np.linalg.solve(self.I_obj, (f_obj + lam @ self.G.T).T).T
        return qdd, a_obj

    def lambda_norm2(self, lam):
        """``||lambda||^2 = lambda^T D lambda`` (eq. 20), W/s."""
        lam = np.asarray(lam, dtype=float)
        return np.einsum("...i,ij,...j->...", lam, self.D, lam)

    def a_obj_norm2(self, a_obj):
        """``||a_obj||^2 = a_obj^T I_obj a_obj`` (eq. 30), W/s."""
        a_obj = np.asarray(a_obj, dtype=float)
        return np.einsum("...i,ij,...j->...", a_obj, self.I_obj, a_obj)

    def f_norm2(self, tau):
        """``||f||^2 = f^T I^-1 f`` of the input (W/s); ``tau^T W tau`` plus the object's part."""
        tau = np.asarray(tau, dtype=float)
        f_obj = np.asarray(self.task.external_wrench)
        return np.einsum("...i,ij,...j->...", tau, self.W, tau) + f_obj @ np.linalg.solve(self.I_obj, f_obj)
