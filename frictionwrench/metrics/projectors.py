"""The paper's closed-form projectors for the all-equality case (eqs. 16-17, 21, 23-24, 26, 28-31).

Valid when every constraint row holds with equality (object contact active, wheels
sticking): then ``lambda = lambda_Phi_tau tau + lambda_Phi_fobj f_obj`` (eq. 22) and
``a_obj = aobj_Phi_tau tau + aobj_Phi_fobj f_obj`` (eq. 27). Each function takes a
:class:`~frictionwrench.contact.ContactSystem`; ``G_c = D = A I^-1 A^T``.
"""

import numpy as np

from ..contact.system import ContactSystem


def _Iinv(s: ContactSystem):
    n_s = s.M_s.shape[0]
    Iinv = np.zeros((n_s + 3, n_s + 3))
    Iinv[:n_s, :n_s] = np.linalg.inv(s.M_s)
    Iinv[n_s:, n_s:] = np.linalg.inv(s.I_obj)
    return Iinv


def constraint_projector(s: ContactSystem):
    """``Phi = (A I^-1 A^T)^-1 A I^-1`` (eq. 16), also the left pseudo-inverse ``A^T+`` (eq. 17)."""
    Iinv = _Iinv(s)
    return np.linalg.solve(s.D, s.A @ Iinv)


def psi_matrix(s: ContactSystem):
    """``Psi = I^-1 A^T (A I^-1 A^T)^-1 A I^-1`` (eq. 21): ``||lambda||^2 = f^T Psi f``."""
    Iinv = _Iinv(s)
    return Iinv @ s.A.T @ constraint_projector(s)


def lambda_phi_tau(s: ContactSystem):
    """``(J_s M_s^-1 J_s^T + G^T I_obj^-1 G)^-1 J_s M_s^-1 B`` (eq. 23), N per N m."""
    return np.linalg.solve(s.D, s.J_s @ s.Minv_B)


def lambda_phi_fobj(s: ContactSystem):
    """``-(J_s M_s^-1 J_s^T + G^T I_obj^-1 G)^-1 G^T I_obj^-1`` (eq. 24)."""
    return -np.linalg.solve(s.D, s.G.T @ np.linalg.inv(s.I_obj))


def orthogonal_projector(s: ContactSystem):
    """``1 - A^T A^T+`` (eq. 26): ``a = I^-1 (1 - A^T A^T+) f`` (eq. 25)."""
    return np.eye(s.A.shape[1]) - s.A.T @ constraint_projector(s)


def aobj_phi_tau(s: ContactSystem):
    """``I_obj^-1 G G_c^-1 J_s M_s^-1 B`` (eq. 28)."""
    return np.linalg.solve(s.I_obj, s.G @ lambda_phi_tau(s))


def aobj_phi_fobj(s: ContactSystem):
    """``I_obj^-1 (1 - G G_c^-1 G^T I_obj^-1)`` (eq. 29)."""
    Ioi = np.linalg.inv(s.I_obj)
    return Ioi @ (np.eye(3) - s.G @ np.linalg.solve(s.D, s.G.T @ Ioi))


def omega_tau(s: ContactSystem):
    """``B^T M_s^-1 J_s^T G_c^-1 G^T I_obj^-1 G G_c^-1 J_s M_s^-1 B`` (eq. 31): ``||a_obj||^2 = tau^T Omega tau``."""
    K = lambda_phi_tau(s)
    return K.T @ s.G.T @ np.linalg.solve(s.I_obj, s.G @ K)
