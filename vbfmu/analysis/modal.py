"""Modal analysis of a linear system ``M x'' + C x' + K x = f`` (seed Task 1, 1b and 1c).

* the proportional-damping test ``C M^-1 K = K M^-1 C`` (Caughey-O'Kelly), with a stated
  relative tolerance;
* damped eigenvalues and eigenvectors of the 2n x 2n state matrix
  ``A = [[0, I], [-M^-1 K, -M^-1 C]]``, with the natural frequency ``|lambda|`` and the
  damping ratio ``-Re(lambda) / |lambda|`` of each eigenvalue (the seed's eValDamp,
  eVecDamp);
* undamped modes from the symmetric generalized problem ``K v = omega^2 M v``, unit-norm and
  mass-normalized, with the matrices ``v_i^T M v_j`` and ``v_i^T K v_j`` (the seed's
  prodMat).

Works for any size n; nothing here is specific to the half car.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

#: relative tolerance of the proportional-damping test (see :func:`proportional_damping`)
PROPORTIONAL_RTOL = 1e-9


def proportional_damping(M, C, K, rtol: float = PROPORTIONAL_RTOL) -> tuple[bool, float]:
    """Is ``C`` a proportional (classical) damping matrix for ``M``, ``K``?

    The test is the commutation ``C M^-1 K = K M^-1 C``, judged by the relative residual
    ``||C M^-1 K - K M^-1 C||_F / max(||C M^-1 K||_F, ||K M^-1 C||_F)``. Rounding puts that
    residual near 1e-16 for a truly proportional C, and at order 1 for a non-proportional
    one; ``rtol`` (default 1e-9) separates the two.

    Returns
    -------
    proportional : bool
        ``residual <= rtol`` (also True when C = 0).
    residual : float
        The relative residual [-].
    """
    M, C, K = (np.asarray(a, dtype=float) for a in (M, C, K))
    CMK = C @ np.linalg.solve(M, K)
    KMC = K @ np.linalg.solve(M, C)
    scale = max(np.linalg.norm(CMK), np.linalg.norm(KMC))
    if scale == 0.0:
        return True, 0.0
    res = float(np.linalg.norm(CMK - KMC) / scale)
    return res <= rtol, res


def state_matrix(M, C, K) -> np.ndarray:
    """State matrix ``A`` of ``z' = A z`` with ``z = [x, x']``, shape (2n, 2n)."""
    M, C, K = (np.asarray(a, dtype=float) for a in (M, C, K))
    n = M.shape[0]
    return np.block([[np.zeros((n, n)), np.eye(n)],
                     [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])


@dataclass
class DampedModes:
    """Eigenpairs of the state matrix, ordered by natural frequency (then Im > 0 first).

    Attributes
    ----------
    eigenvalues : ndarray, complex, shape (2n,)
        ``lambda_r`` [1/s].
    vectors : ndarray, complex, shape (2n, 2n)
        State eigenvectors (columns), unit 2-norm: ``A vectors = vectors diag(lambda)``.
    natural_frequency : ndarray, shape (2n,)
        ``|lambda_r|`` [rad/s].
    damping_ratio : ndarray, shape (2n,)
        ``-Re(lambda_r) / |lambda_r|`` [-] (1 for a real, overdamped eigenvalue).
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    natural_frequency: np.ndarray
    damping_ratio: np.ndarray

    @property
    def mode_shapes(self) -> np.ndarray:
        """Displacement part of each state eigenvector, unit 2-norm, shape (n, 2n)."""
        n = self.vectors.shape[0] // 2
        X = self.vectors[:n]
        nrm = np.linalg.norm(X, axis=0)
        return X / np.where(nrm > 0, nrm, 1.0)

    def oscillatory(self) -> np.ndarray:
        """Indices of the eigenvalues with Im > 0: one per underdamped mode."""
        return np.flatnonzero(self.eigenvalues.imag > 0)


def damped_modes(M, C, K) -> DampedModes:
    """Damped eigenvalues and eigenvectors of the state matrix (see :class:`DampedModes`)."""
    A = state_matrix(M, C, K)
    lam, V = np.linalg.eig(A)
    wn = np.abs(lam)
    scale = wn.max() if wn.size and wn.max() > 0 else 1.0
    order = np.lexsort((-lam.imag, np.round(wn / scale, 10)))
    lam, V, wn = lam[order], V[:, order], wn[order]
    V = V / np.linalg.norm(V, axis=0)
    zeta = np.divide(-lam.real, wn, out=np.zeros_like(wn), where=wn > 0)
    return DampedModes(lam, V, wn, zeta)


@dataclass
class UndampedModes:
    """Undamped modes ``K v = omega^2 M v``, ascending.

    Attributes
    ----------
    omega : ndarray, shape (n,)
        Natural circular frequencies [rad/s].
    modes_unit : ndarray, shape (n, n)
        Mode shapes as columns, unit 2-norm, largest component positive.
    modes_mass : ndarray, shape (n, n)
        The same, mass-normalized: ``modes_mass^T M modes_mass = I``.
    orthogonality_M, orthogonality_K : ndarray, shape (n, n)
        ``v_i^T M v_j`` and ``v_i^T K v_j`` of the unit-norm modes (diagonal up to
        rounding: modal masses [kg] and modal stiffnesses [N/m]).
    """

    omega: np.ndarray
    modes_unit: np.ndarray
    modes_mass: np.ndarray
    orthogonality_M: np.ndarray
    orthogonality_K: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies [Hz]."""
        return self.omega / (2.0 * np.pi)

    def max_offdiagonal(self) -> tuple[float, float]:
        """Largest ``|v_i^T M v_j|`` and ``|v_i^T K v_j|`` (i != j), each relative to the
        largest diagonal entry."""
        out = []
        for P in (self.orthogonality_M, self.orthogonality_K):
            off = P - np.diag(np.diag(P))
            out.append(float(np.abs(off).max() / np.abs(np.diag(P)).max()))
        return out[0], out[1]


def undamped_modes(M, K) -> UndampedModes:
    """Undamped modes of the symmetric generalized problem (see :class:`UndampedModes`)."""
    M, K = np.asarray(M, dtype=float), np.asarray(K, dtype=float)
    lam, V = scipy.linalg.eigh(K, M)  # ascending, V^T M V = I
    omega = np.sqrt(np.clip(lam, 0.0, None))
    idx = np.argmax(np.abs(V), axis=0)
    V = V * np.sign(V[idx, np.arange(V.shape[1])])
    U = V / np.linalg.norm(V, axis=0)
    return UndampedModes(omega, U, V, U.T @ M @ U, U.T @ K @ U)


@dataclass
class ModalAnalysis:
    """Everything the seed's Task 1 (1b, 1c) asks for, for one ``(M, C, K)``.

    Attributes
    ----------
    M, C, K : ndarray, shape (n, n)
    proportional : bool
    proportional_residual : float
        Relative residual of the commutation test [-].
    proportional_rtol : float
        The tolerance it was judged with.
    damped : DampedModes
    undamped : UndampedModes
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    proportional: bool
    proportional_residual: float
    proportional_rtol: float
    damped: DampedModes
    undamped: UndampedModes


def modal_analysis(M, C, K, rtol: float = PROPORTIONAL_RTOL) -> ModalAnalysis:
    """Proportional-damping test, damped and undamped modes of ``(M, C, K)``.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Symmetric positive definite mass matrix [kg].
    C : array_like, shape (n, n)
        Symmetric damping matrix [N s/m].
    K : array_like, shape (n, n)
        Symmetric positive semi-definite stiffness matrix [N/m].
    rtol : float
        Relative tolerance of the proportional-damping test.

    Raises
    ------
    ValueError
        Shapes differ, a matrix is not symmetric, or M is not positive definite.
    """
    M, C, K = (np.asarray(a, dtype=float) for a in (M, C, K))
    n = M.shape[0]
    for name, A in (("M", M), ("C", C), ("K", K)):
        if A.shape != (n, n):
            raise ValueError(f"{name} has shape {A.shape}, expected {(n, n)}")
        if not np.allclose(A, A.T, rtol=1e-12, atol=1e-12 * max(np.abs(A).max(), 1.0)):
            raise ValueError(f"{name} is not symmetric")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ValueError("M is not positive definite") from None
    prop, res = proportional_damping(M, C, K, rtol)
    return ModalAnalysis(M, C, K, prop, res, rtol, damped_modes(M, C, K),
                         undamped_modes(M, K))
