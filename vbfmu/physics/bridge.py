"""Euler-Bernoulli bridge by assumed modes: w(x, t) = phi(x) q(t).

Mass, stiffness and (modal) damping matrices of the bridge alone, and its deflection and
velocity at given points, for any registered basis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .basis import Basis, make_basis


@dataclass(frozen=True)
class BridgeParams:
    """Bridge data.

    Parameters
    ----------
    L : float
        Span [m].
    rho : float
        Mass per unit length [kg/m].
    EI : float
        Bending stiffness [N m^2].
    n : int
        Number of assumed-mode terms.
    support : str
        ``"clamped-clamped"`` (seed) or ``"simply-supported"``.
    basis : str
        Basis name registered for the support (``"cosine"`` is the seed's).
    zeta : float
        Modal damping ratio applied to every mode of the bridge alone [-] (default 0).
    """

    L: float
    rho: float
    EI: float
    n: int = 3
    support: str = "clamped-clamped"
    basis: str = "cosine"
    zeta: float = 0.0

    def __post_init__(self):
        for name in ("L", "rho", "EI"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"bridge {name} must be > 0, got {v}")
        if not (0.0 <= self.zeta < 1.0):
            raise ValueError(f"bridge damping ratio zeta must be in [0, 1), got {self.zeta}")


@dataclass
class Bridge:
    """Assembled bridge model.

    Attributes
    ----------
    params : BridgeParams
    basis : Basis
    M, K, C : ndarray, shape (n, n)
        Mass [kg], stiffness [N/m] and damping [N s/m] matrices in the basis coordinates.
    """

    params: BridgeParams
    basis: Basis = field(init=False)
    M: np.ndarray = field(init=False)
    K: np.ndarray = field(init=False)
    C: np.ndarray = field(init=False)

    def __post_init__(self):
        p = self.params
        self.basis = make_basis(p.support, p.basis, p.n, p.L)
        self.M = p.rho * self.basis.mass_integrals()
        self.K = p.EI * self.basis.stiffness_integrals()
        self.C = modal_damping(self.M, self.K, p.zeta)

    @property
    def n(self) -> int:
        return self.params.n

    def natural_frequencies(self) -> np.ndarray:
        """Natural circular frequencies of the bridge alone [rad/s], ascending."""
        lam = generalized_eigvalsh(self.K, self.M)
        return np.sqrt(np.clip(lam, 0.0, None))

    def deflection(self, x, q):
        """Deflection w(x) = phi(x) q [m] at ``x`` [m] for coordinates ``q``."""
        return self.basis.phi(x) @ q


def generalized_eigvalsh(K: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Eigenvalues of K v = lambda M v for symmetric K and SPD M (numpy only), ascending."""
    Lc = np.linalg.cholesky(M)
    Li = np.linalg.inv(Lc)
    A = Li @ K @ Li.T
    return np.linalg.eigvalsh(0.5 * (A + A.T))


def generalized_eigh(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of K v = lambda M v, ascending, eigenvectors mass-normalized (V^T M V = I)."""
    Lc = np.linalg.cholesky(M)
    Li = np.linalg.inv(Lc)
    A = Li @ K @ Li.T
    lam, Y = np.linalg.eigh(0.5 * (A + A.T))
    return lam, Li.T @ Y


def modal_damping(M: np.ndarray, K: np.ndarray, zeta: float) -> np.ndarray:
    """Damping matrix with the same ratio ``zeta`` in every undamped mode.

    ``C = M V diag(2 zeta omega_i) V^T M`` with mass-normalized modes V.
    """
    n = M.shape[0]
    if zeta == 0.0:
        return np.zeros((n, n))
    lam, V = generalized_eigh(K, M)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    MV = M @ V
    return MV @ np.diag(2.0 * zeta * omega) @ MV.T
