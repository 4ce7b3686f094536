"""Exact rational solution of a small box LCP by enumeration: the double data read exactly
(``fractions.Fraction``), every pattern solved by Gaussian elimination; the first pattern
whose bounds and multiplier signs hold exactly is returned (rounded to double), None if none."""
import itertools
from fractions import Fraction as F
import numpy as np

def solve_exact(D, c, lo, hi):
    n = len(c)
    Df = [[F(float(D[i][j])) for j in range(n)] for i in range(n)]
    cf = [F(float(x)) for x in c]
    los = [None if not np.isfinite(x) else F(float(x)) for x in np.broadcast_to(lo, (n,))]
    his = [None if not np.isfinite(x) else F(float(x)) for x in np.broadcast_to(hi, (n,))]
    for pat in itertools.product((0, -1, 1), repeat=n):
        if any(p == -1 and los[i] is None or p == 1 and his[i] is None for i, p in enumerate(pat)):
            continue
        lam = [los[i] if p == -1 else his[i] if p == 1 else None for i, p in enumerate(pat)]
        Fr = [i for i in range(n) if pat[i] == 0]
        if Fr:
            A = [[Df[i][j] for j in Fr] + [-(cf[i] + sum(Df[i][j] * lam[j] for j in range(n) if pat[j] != 0))] for i in Fr]
            m = len(Fr)
            ok = True
            for col in range(m):
                piv = next((r for r in range(col, m) if A[r][col] != 0), None)
                if piv is None:
                    ok = False; break
                A[col], A[piv] = A[piv], A[col]
                for r in range(m):
                    if r != col and A[r][col] != 0:
                        f = A[r][col] / A[col][col]
                        A[r] = [a - f * b for a, b in zip(A[r], A[col])]
            if not ok:
                continue
            for k, i in enumerate(Fr):
                lam[i] = A[k][m] / A[k][k]
        w = [cf[i] + sum(Df[i][j] * lam[j] for j in range(n)) for i in range(n)]
        good = all((los[i] is None or lam[i] >= los[i]) and (his[i] is None or lam[i] <= his[i]) for i in range(n))
        good = good and all(w[i] >= 0 for i in range(n) if pat[i] == -1) and all(w[i] <= 0 for i in range(n) if pat[i] == 1)
        if good:
            return np.array([float(x) for x in lam])
    return None
