"""``lemke``: the 2-D Coulomb problem as one LCP, solved by Lemke's method.

Per contact, ``r_t = b_+ - b_-`` and a sliding multiplier ``l`` (the sliding speed ``|u_t|``)
give four complementary pairs (Stewart and Trinkle, IJNME 39, 1996, with the two tangent
directions ``+t``, ``-t`` of the planar cone):

    u_n               >= 0  _|_  r_n >= 0
    u_t + l           >= 0  _|_  b_+ >= 0
    -u_t + l          >= 0  _|_  b_- >= 0
    mu r_n - b_+ - b_- >= 0  _|_  l   >= 0

with ``u = M r + q``. Their solutions are exactly the Coulomb solutions (``l > 0`` forces
``b_+ + b_- = mu r_n`` and the sign of ``u_t``; ``l = 0`` forces ``u_t = 0`` inside the cone).
The LCP matrix is not copositive-plus in general, so Lemke's method can end on a secondary
ray although a solution exists: reported as failure, never as an answer. The answer is then
solved again exactly on its state pattern (``_core.polish``). Supports dense or sparse ``M``
(converted to a dense tableau of ``4 n`` rows: 0.5 s at 80 contacts, 0.9 s for the 2 pivots of
Siconos' 667-contact problem, 230 s in one trial with 1000 contacts and many pivots).
"""

import numpy as np
import scipy.sparse as sp

from .. import lemke as _lemke
from ._core import polish

OPTIONS = {"tol": 1e-10, "pivot_tol": 1e-11, "max_iter": None}


def lcp_matrix(M, q, mu):
    """``(A, b)`` of the LCP ``w = A z + b`` in ``z = (r_n, b_+, b_-, l)`` per contact (4n)."""
    M = M.toarray() if sp.issparse(M) else M
    n = mu.size
    E = np.zeros((2 * n, 4 * n))  # r = E z
    i = np.arange(n)
    E[2 * i, 4 * i] = 1.0
    E[2 * i + 1, 4 * i + 1] = 1.0
    E[2 * i + 1, 4 * i + 2] = -1.0
    A = np.zeros((4 * n, 4 * n))
    b = np.zeros(4 * n)
    MN, MT = M[0::2] @ E, M[1::2] @ E
    A[4 * i] = MN
    A[4 * i + 1] = MT
    A[4 * i + 2] = -MT
    A[4 * i + 1, 4 * i + 3] += 1.0
    A[4 * i + 2, 4 * i + 3] += 1.0
    A[4 * i + 3, 4 * i] = mu
    A[4 * i + 3, 4 * i + 1] = -1.0
    A[4 * i + 3, 4 * i + 2] = -1.0
    b[4 * i], b[4 * i + 1], b[4 * i + 2] = q[0::2], q[1::2], -q[1::2]
    return A, b, E


def solve(M, q, mu, tol=1e-10, pivot_tol=1e-11, max_iter=None):
    """``(r, status, extras)``; ``extras``: pivots, polished."""
    A, b, E = lcp_matrix(M, q, mu)
    z, code, pivots, _ = _lemke.solve_lcp_batch(A[None], b[None], np.zeros(1, dtype=np.int64), float(pivot_tol),
                                                _lemke.max_pivots(b.size, max_iter))
    extras = {"pivots": int(pivots[0]), "lcp_size": b.size}
    if code[0] != _lemke.SOLVED:
        return np.full(q.size, np.nan), f"lemke: {_lemke.STATUS_TEXT[code[0]]}", {**extras, "polished": False}
    r, err, ok = polish(M, q, mu, E @ z[0], tol)
    return r, "solved", {**extras, "polished": ok}
