"""The Euclidean projection on the 2-D Coulomb cone (numpy only: the mixed box-and-cone solve and
the 2-D friction-contact backends share it)."""

import numpy as np


def project_cone(v_n, v_t, mu):
    """Euclidean projection of ``(v_n, v_t)`` on the cone ``|r_t| <= mu r_n`` (per contact)."""
    inside = np.abs(v_t) <= mu * v_n
    polar = mu * np.abs(v_t) <= -v_n
    a = np.maximum(v_n + mu * np.abs(v_t), 0.0) / (1.0 + mu * mu)
    p_n = np.where(inside, v_n, np.where(polar, 0.0, a))
    p_t = np.where(inside, v_t, np.where(polar, 0.0, mu * a * np.sign(v_t)))
    return p_n, p_t
