"""Velocity terms of the floating-base snake away from rest (docs/simulation.md, section 2).

The equations of motion of the free snake are ``M_s(q) qddot + h(q, qdot) = B tau + J_s^T lambda``
(docs/model.md section 3 writes them from rest, where ``h = 0``). With the COM twists
``v_i = J_i qdot`` (eq. 3) and the planar link inertias ``diag(m_i, m_i, I_i)``,

    h = sum_i m_i Jp_i^T (Jdot_p_i qdot)

(the planar gyroscopic term ``omega x I omega`` vanishes; the angular rows of ``J_i`` are constant).
The COM of link ``i`` lies at ``p_i = base + sum_j a_ij u_j`` with ``u_j`` the direction of link ``j``,
``a_ij = l_j`` for ``j < i``, ``a_ii = com_i`` and ``-base_point`` added to ``a_i0``; so
``Jdot_p_i qdot = -sum_j a_ij omega_j^2 u_j``: the centripetal accelerations of the links'
rotations, which is ``h`` with ``Jdot`` never formed. Units: N (translations) and N m (rotations);
frames: {N}. ``h`` is Pinocchio's ``nonLinearEffects`` without gravity (tests/test_dynamics.py).
"""

import numpy as np


def _lever_arms(snake):
    """``a`` (n_l, n_l): ``p_i - base = sum_j a_ij u_j`` for the link COMs (m)."""
    n = snake.n_links
    a = np.tril(np.broadcast_to(snake.lengths, (n, n)), -1)
    a[np.arange(n), np.arange(n)] = snake.com
    a[:, 0] -= snake.base_point
    return a


def com_bias_accelerations(snake, q, v):
    """``Jdot_p_i qdot`` (..., n_l, 2): the COM accelerations in {N} (m/s^2) at ``qddot = 0``."""
    omega = np.asarray(v, dtype=float) @ snake.angular_jacobians().T                # (..., n_l)
    u = np.stack([np.cos(snake.link_angles(q)), np.sin(snake.link_angles(q))], -1)   # (..., n_l, 2)
    return -np.einsum("ij,...j,...jk->...ik", _lever_arms(snake), omega ** 2, u)


def velocity_terms(snake, q, v):
    """Coriolis and centrifugal generalized forces ``h(q, qdot)`` (..., n_s) of the module docstring.

    Parameters
    ----------
    snake : Snake
    q, v : array_like, (n_s,) or (K, n_s)
        Configuration(s) (m, m, rad, rad ...) and generalized velocities (m/s, m/s, rad/s ...).
    """
    q = snake.check_q(q)
    v = snake.check_q(v, "v")
    Jp = snake.point_jacobians(q, np.arange(snake.n_links), snake.com)               # (..., n_l, 2, n_s)
    bias = com_bias_accelerations(snake, q, v)
    return np.einsum("i,...ikn,...ik->...n", snake.masses, Jp, bias)


def kinetic_energy(snake, q, v):
    """``T = 0.5 qdot^T M_s(q) qdot`` (J), float or (K,)."""
    q = snake.check_q(q)
    v = snake.check_q(v, "v")
    T = 0.5 * np.einsum("...i,...ij,...j->...", v, snake.mass_matrix(q), v)
    return float(T) if np.ndim(T) == 0 else T
