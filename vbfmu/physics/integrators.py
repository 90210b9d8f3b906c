"""Numpy-only time integrators used inside the FMUs.

Both FMUs integrate linear systems whose input is known inside a communication step as a
polynomial in the local time ``tau`` in [0, h]::

    z'(tau) = A z(tau) + B p(tau),     p(tau) = p0 + p1 tau + p2 tau^2 / 2 (+ p3 tau^3 / 6)

For such inputs the step is *exact* (to round-off) through the matrix exponential of an
augmented matrix (a chain of integrators generates the polynomial)::

          | A  B  0  0 |                 | Phi  G0  G1  G2 |
    Aug = | 0  0  I  0 |,  expm(Aug h) = |  0    .   .   . |,
          | 0  0  0  I |
          | 0  0  0  0 |

    z(h) = Phi z(0) + G0 p0 + G1 p1 + G2 p2.

:func:`expm` is Higham's scaling-and-squaring with the degree-13 Pade approximant (numpy
only: no scipy inside an FMU). It accepts a stack of matrices ``(..., m, m)`` so the bridge
can discretize all its modes at once.
"""

from __future__ import annotations

import numpy as np

# Pade [13/13] coefficients and the 1-norm bound up to which it is accurate to unit
# round-off (Higham 2005, "The scaling and squaring method for the matrix exponential
# revisited", Table 2.3).
_B13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
        1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
        33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152


def expm(A) -> np.ndarray:
    """Matrix exponential of ``A`` (shape ``(m, m)`` or a stack ``(..., m, m)``).

    Scaling and squaring with the [13/13] Pade approximant. Each matrix of a stack gets
    its own scaling ``2^-s`` from its own 1-norm (and ``s`` squarings), exactly what it
    would get alone: a stack of bridge modes is then as accurate per mode as one mode at a
    time (one common scaling, set by the stiffest mode, would cost the soft modes ``2^s``
    in rounding error).

    Parameters
    ----------
    A : array_like
        Square matrix or stack of square matrices (finite entries).

    Returns
    -------
    ndarray
        ``exp(A)``, same shape as ``A``.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim < 2 or A.shape[-1] != A.shape[-2]:
        raise ValueError(f"expm needs square matrices, got shape {A.shape}")
    m = A.shape[-1]
    if m == 0 or A.size == 0:
        return A.copy()
    if not np.all(np.isfinite(A)):
        raise ValueError("expm: matrix has non-finite entries")
    norm1 = np.max(np.sum(np.abs(A), axis=-2), axis=-1)          # one per matrix
    s = np.zeros(norm1.shape, dtype=int)
    big = norm1 > _THETA13
    s[big] = np.ceil(np.log2(norm1[big] / _THETA13)).astype(int)
    As = A / (2.0 ** s)[..., None, None]
    Id = np.broadcast_to(np.eye(m), A.shape)
    A2 = As @ As
    A4 = A2 @ A2
    A6 = A4 @ A2
    b = _B13
    U = As @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2)
              + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * Id)
    V = (A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2)
         + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * Id)
    R = np.linalg.solve(V - U, V + U)
    smax = int(s.max())
    if smax and np.all(s == smax):
        for _ in range(smax):
            R = R @ R
    else:
        for k in range(smax):          # square only the matrices that still need it
            more = s > k
            R[more] = R[more] @ R[more]
    return R


def poly_input_propagator(A, B, h: float, order: int = 2):
    """Exact one-step map of ``z' = A z + B p(tau)`` for a polynomial input of ``order``.

    Parameters
    ----------
    A : array_like, shape (..., m, m)
        System matrix (a stack is discretized at once).
    B : array_like, shape (..., m, p)
        Input matrix.
    h : float
        Step [s], h >= 0.
    order : int
        Polynomial degree of the input inside the step (0 = constant).

    Returns
    -------
    Phi : ndarray, shape (..., m, m)
        ``expm(A h)``.
    G : list of ndarray, each (..., m, p)
        ``G[i]`` multiplies the i-th input rate ``p_i`` (``p(tau) = sum p_i tau^i / i!``)::

            z(h) = Phi z(0) + sum_i G[i] p_i
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    m, p = A.shape[-1], B.shape[-1]
    k = order + 1
    N = m + k * p
    aug = np.zeros(A.shape[:-2] + (N, N))
    aug[..., :m, :m] = A
    aug[..., :m, m:m + p] = B
    for i in range(order):
        r = m + i * p
        aug[..., r:r + p, r + p:r + 2 * p] = np.eye(p)
    E = expm(aug * float(h))
    Phi = E[..., :m, :m].copy()
    G = [E[..., :m, m + i * p:m + (i + 1) * p].copy() for i in range(k)]
    return Phi, G


def quadratic_rates(f0, fm, f1, h: float):
    """Rates ``(p0, p1, p2)`` of the quadratic through ``f(0), f(h/2), f(h)``.

    The quadratic is ``p0 + p1 tau + p2 tau^2 / 2`` (the form :func:`poly_input_propagator`
    takes).
    """
    f0, fm, f1 = (np.asarray(f, dtype=float) for f in (f0, fm, f1))
    p1 = (-3.0 * f0 + 4.0 * fm - f1) / h
    p2 = 4.0 * (f0 - 2.0 * fm + f1) / (h * h)
    return f0, p1, p2


def lti_state_matrices(M, C, K):
    """First-order form of ``M u'' + C u' + K u = f``: ``z = [u; u']``.

    Returns
    -------
    A : ndarray, shape (2n, 2n)
        ``[[0, I], [-M^-1 K, -M^-1 C]]``.
    Minv : ndarray, shape (n, n)
        ``M^-1`` (input matrix of f is ``[0; M^-1]``).
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ np.asarray(K, dtype=float)
    A[n:, n:] = -Minv @ np.asarray(C, dtype=float)
    return A, Minv
