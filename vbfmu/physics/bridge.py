"""Euler-Bernoulli bridge by assumed modes: w(x, t) = phi(x) q(t).

Mass, stiffness and (modal) damping matrices of the bridge alone, its modal decomposition
(computed once per bridge, :attr:`Bridge.modes`, and used by every solver and FMU), and
its deflection at given points, for any registered basis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .basis import Basis, make_basis
from .params import Param

#: the bridge's physical parameters (FMU parameter names; the experiment calls zeta
#: ``damping_ratio``)
BRIDGE_PARAMS = (
    Param("L", "m", "span", gt=0),
    Param("rho", "kg/m", "mass per unit length", gt=0),
    Param("EI", "N.m2", "bending stiffness", gt=0),
    Param("zeta", "", "modal damping ratio of every mode", ge=0, lt=1, default=0.0),
)


@dataclass(frozen=True)
class BridgeModes:
    """Mass-normalized undamped modes of the bridge alone: ``q = V eta``,
    ``V^T M_b V = I``, ``V^T K_b V = diag(omega2)``, damping ``diag(two_zeta_omega)``.

    Attributes
    ----------
    omega2 : ndarray, shape (n,)
        Squared natural circular frequencies [rad^2/s^2], clipped at 0.
    V : ndarray, shape (n, n)
        Mode shapes in the basis coordinates.
    vdiag : ndarray, shape (n,) or None
        The diagonal of V when M_b and K_b are diagonal (the ``sine`` and ``eigen``
        bases: the modes are the basis functions, and every product with V is O(n)).
    two_zeta_omega : ndarray, shape (n,)
        ``2 zeta omega_i`` [1/s].
    """

    omega2: np.ndarray
    V: np.ndarray
    vdiag: np.ndarray | None
    two_zeta_omega: np.ndarray

    def to_basis(self, eta) -> np.ndarray:
        """``q = V eta`` (last axis n)."""
        eta = np.asarray(eta, dtype=float)
        return eta * self.vdiag if self.vdiag is not None else eta @ self.V.T

    def project(self, r) -> np.ndarray:
        """``r V`` for basis-coordinate loads ``r`` (last axis n): the modal loads."""
        r = np.asarray(r, dtype=float)
        return r * self.vdiag if self.vdiag is not None else r @ self.V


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
        if p.zeta == 0.0:
            self.C = np.zeros((p.n, p.n))
        else:  # C = M V diag(2 zeta omega) V^T M: the same ratio in every mode
            MV = self.M @ self.modes.V
            self.C = (MV * self.modes.two_zeta_omega) @ MV.T

    @property
    def n(self) -> int:
        return self.params.n

    @cached_property
    def modes(self) -> BridgeModes:
        """The modal decomposition (once per bridge; see :class:`BridgeModes`): exact
        where the basis provides its normalized eigenpairs (``normalized_modes``, the
        cosine basis), closed form for diagonal integrals, else :func:`generalized_eigh`."""
        Mb, Kb = self.M, self.K
        exact = getattr(self.basis, "normalized_modes", None)
        if exact is not None:  # the basis knows its modes exactly (the cosine basis)
            p = self.params
            lam, Vh = exact()
            omega2 = lam * (p.EI / (p.rho * p.L**4))
            V = Vh / math.sqrt(p.rho * p.L)
            omega2 = np.clip(omega2, 0.0, None)
            return BridgeModes(omega2, V, None, 2.0 * p.zeta * np.sqrt(omega2))
        if (np.count_nonzero(Mb - np.diag(np.diag(Mb))) == 0
                and np.count_nonzero(Kb - np.diag(np.diag(Kb))) == 0):
            vdiag = 1.0 / np.sqrt(np.diag(Mb))
            V, omega2 = np.diag(vdiag), np.diag(Kb) / np.diag(Mb)
        else:
            vdiag = None
            omega2, V = generalized_eigh(Kb, Mb)
        omega2 = np.clip(omega2, 0.0, None)
        return BridgeModes(omega2, V, vdiag, 2.0 * self.params.zeta * np.sqrt(omega2))

    def natural_frequencies(self) -> np.ndarray:
        """Natural circular frequencies of the bridge alone [rad/s], ascending."""
        return np.sort(np.sqrt(self.modes.omega2))

    def deflection(self, x, q):
        """Deflection w(x) = phi(x) q [m] at ``x`` [m] for coordinates ``q``."""
        return self.basis.phi(x) @ q


def generalized_eigh(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of K v = lambda M v, ascending, eigenvectors mass-normalized (V^T M V = I)."""
    Lc = np.linalg.cholesky(M)
    Li = np.linalg.inv(Lc)
    A = Li @ K @ Li.T
    lam, Y = np.linalg.eigh(0.5 * (A + A.T))
    return lam, Li.T @ Y
