"""High-precision oracles shared by the tests (mpmath, independent of vbfmu's numerics)."""

from __future__ import annotations

import mpmath as mp


def cosine_secular_modes_mp(n: int):
    """The clamped-clamped cosine basis' eigenpairs at mpmath's working precision: the
    roots ``mu_i`` of the secular equation ``sum_k 1 / (d_k - mu) = 1 / (2 mu)``,
    ``d_k = (2 pi k)^4 / 2``, by bisection between the poles, and the mass-normalized
    eigenvectors ``v_k ~ 1 / (d_k - mu)`` (mass matrix ``1 1^T + I / 2``); the
    dimensionless eigenvalues are ``2 mu``. Returns ``(mu, cols)`` as lists of mpf."""
    d = [(2 * mp.pi * k) ** 4 / 2 for k in range(1, n + 1)]
    mus, cols = [], []
    for i in range(n):
        lo, hi = (mp.mpf(0) if i == 0 else d[i - 1]), d[i]
        for _ in range(200):
            mid = (lo + hi) / 2
            if mp.fsum(1 / (dk - mid) for dk in d) - 1 / (2 * mid) < 0:
                lo = mid
            else:
                hi = mid
        mu = (lo + hi) / 2
        v = [1 / (dk - mu) for dk in d]
        nrm = mp.sqrt(mp.fsum(x * x for x in v) / 2 + mp.fsum(v) ** 2)
        mus.append(mu)
        cols.append([x / nrm for x in v])
    return mus, cols
