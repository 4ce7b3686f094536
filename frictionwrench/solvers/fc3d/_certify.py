"""Certificates of uniqueness for the 3-D problem: an exhaustive one for one contact, a
sufficient condition for a few contacts. ``None`` means not decided, never "probably unique".

One contact: ``_local.candidates`` lists every solution (separated, stick, and the roots of the
degree-4 polynomial of the sliding direction) where ``W`` is invertible and that polynomial is
not identically zero; the solution is unique exactly when it lists one.

Several contacts: two solutions ``r1, r2`` satisfy De Saxce's variational inequality
``<M r + q + s(r), r' - r> >= 0`` for every ``r'`` in the cones (``s(r) = [mu ||u_t||, 0, 0]``);
adding the two with ``r' = r2``, ``r' = r1`` gives, for ``d = r1 - r2``,

    d^T S d <= sum_i mu_i |d_n,i| ||(M d)_t,i|| <= ||N d|| ||D T M d||
            <= (eps ||N d||^2 + ||D T M d||^2 / eps) / 2       for every eps > 0

(``S`` the symmetric part of ``M``, ``N`` the normal rows, ``T`` the tangential rows, ``D`` the
friction coefficients; ``| ||a|| - ||b|| | <= ||a - b||``, then Cauchy-Schwarz and Young). So
``d = 0`` where ``S - (eps N^T N + M^T T^T D^2 T M / eps) / 2`` is positive definite for one
``eps``: checked on a grid of ``eps``, with a margin of ``1e-9`` of its norm against round-off,
on the equilibrated problem (whose solutions are those of the problem, scaled per contact).
It holds for small friction coefficients on a positive definite ``M`` and fails on a singular
one (where sticking forces are not unique in general).
"""

import numpy as np
import scipy.sparse as sp

from ._core import DIM, diagonal_blocks
from ._local import MAX_CANDIDATES, candidates

#: the largest number of contacts of the sufficient condition (dense eigenvalues, 3n rows)
MAX_CONTACTS = 20
EPS_GRID = np.logspace(-3, 3, 13)


def _one_contact(M, q, mu):
    W = diagonal_blocks(M, 1)[0]
    out = np.empty((MAX_CANDIDATES, DIM))
    count, complete = candidates(W, np.asarray(q, float), float(mu[0]), np.zeros(DIM), out)
    if not complete:
        return None
    return True if count == 1 else (False if count > 1 else None)


def unique(M, q, mu):
    """True where the problem (``M``, ``q`` equilibrated) has at most one solution (one contact:
    exactly one), False where two distinct solutions were found, None where it is not decided."""
    n = mu.size
    if n == 1:
        return _one_contact(M, q, mu)
    if n > MAX_CONTACTS:
        return None
    A = M.toarray() if sp.issparse(M) else np.asarray(M, float)
    S = (A + A.T) / 2
    normal = np.arange(n) * DIM
    tang = np.concatenate([normal + 1, normal + 2])
    DTM = np.concatenate([mu, mu])[:, None] * A[tang]
    NtN = np.zeros_like(S)
    NtN[normal, normal] = 1.0
    B = DTM.T @ DTM
    norm = np.abs(S).sum(axis=1).max() + np.abs(B).sum(axis=1).max()
    for eps in EPS_GRID:
        if np.linalg.eigvalsh(S - (eps * NtN + B / eps) / 2).min() > 1e-9 * norm:
            return True
    return None
