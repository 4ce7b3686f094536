"""The 2-D Coulomb cone ``|r_t| <= mu r_n``: projection and the row-wise acceptance test shared by
the mixed box-and-cone solve (:mod:`.mixed`) and the 2-D friction-contact backends (:mod:`.fc2d`).

Coulomb's law of a contact with rows ``(n, t)`` is a box LCP whose tangential box moves with the
normal force: ``0 <= r_n _|_ w_n >= 0`` is the box ``[0, inf)``, and ``|r_t| <= mu r_n`` with
``r_t = +mu r_n => w_t <= 0``, ``r_t = -mu r_n => w_t >= 0``, ``w_t = 0`` inside is the box
``[-mu r_n, mu r_n]`` of row ``t`` (a separated contact, ``r_n = 0``, leaves ``w_t`` free). So an
answer is judged row by row as a box-LCP answer is (:func:`frictionwrench.solvers.result.
rows_relative`), with these bounds: every row against its own terms, unchanged by a positive
scaling of any row of ``(D, c)`` and by a scaling of a contact's force (which keeps its cone), at
any ``mu`` (no term ``mu |w_t|``, whose round-off grows with ``mu``).
"""

import numpy as np

from .result import rows_relative


def project_cone(v_n, v_t, mu):
    """Euclidean projection of ``(v_n, v_t)`` on the cone ``|r_t| <= mu r_n`` (per contact)."""
    inside = np.abs(v_t) <= mu * v_n
    polar = mu * np.abs(v_t) <= -v_n
    a = np.maximum(v_n + mu * np.abs(v_t), 0.0) / (1.0 + mu * mu)
    p_n = np.where(inside, v_n, np.where(polar, 0.0, a))
    p_t = np.where(inside, v_t, np.where(polar, 0.0, mu * a * np.sign(v_t)))
    return p_n, p_t


def coulomb_box(lam, lo, hi, normal, tangent, mu):
    """``(lam, lo, hi)`` of the box LCP that states Coulomb's law at ``lam`` (module docstring).

    ``lam`` (..., n) is first put into the feasible set (``r_n`` clipped at 0, ``r_t`` into
    ``[-mu r_n, mu r_n]``, the box rows into ``[lo, hi]``), as a box-LCP answer is clipped into its
    box before it is judged; ``lo``, ``hi`` broadcast against ``lam`` (their cone rows are ignored).
    """
    lam = np.array(lam, dtype=float)
    lo = np.array(np.broadcast_to(lo, lam.shape), dtype=float)
    hi = np.array(np.broadcast_to(hi, lam.shape), dtype=float)
    lam = np.clip(lam, lo, hi) if not len(normal) else lam
    if len(normal):
        box = np.ones(lam.shape[-1], dtype=bool)
        box[normal] = box[tangent] = False
        lam[..., box] = np.clip(lam[..., box], lo[..., box], hi[..., box])
        r_n = np.maximum(lam[..., normal], 0.0)
        bound = mu * r_n
        lam[..., normal] = r_n
        lam[..., tangent] = np.clip(lam[..., tangent], -bound, bound)
        lo[..., normal], hi[..., normal] = 0.0, np.inf
        lo[..., tangent], hi[..., tangent] = -bound, bound
    return lam, lo, hi


def coulomb_rows(w, terms, diag, lam, lo, hi, normal, tangent, mu):
    """Row-wise relative residual (..., n) of a feasible ``lam`` (from :func:`coulomb_box`) with
    ``w = D lam + c``, the rows' terms ``|c| + |D| |lam|`` and the diagonal of ``D``."""
    _, lo, hi = coulomb_box(lam, lo, hi, normal, tangent, mu)
    return rows_relative(w, terms, diag, lam, lo, hi)
