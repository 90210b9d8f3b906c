"""Steady-state response of a linear vehicle driven over a sine road (seed Task 1, 1d).

The road ``r(x) = y0 sin(x / Lr)`` driven at speed ``v`` is a harmonic excitation of
circular frequency ``omega = v / Lr``. Contact j, ``offset_j`` ahead of the vehicle's
reference point, sees the road ``(offset_ref - offset_j) / v`` seconds after the front-most
contact (offset ``offset_ref``)::

    r_j(t) = y0 sin(omega t + psi_j),   psi_j = omega (offset_j - offset_ref) / v

For the half car that is the seed's reading: ``y1 = y0 sin(omega t)`` at the front wheel
and ``y2 = y0 sin(omega (t - t0))`` at the rear, ``t0 = (l1 + l2) / v``. With complex
amplitudes (``r_j = Im(y0 exp(i psi_j) exp(i omega t))``) the tire of contact j on DOF
``d_j`` gives the force amplitude ``(k_j + i omega c_j) y0 exp(i psi_j)`` and

    (K - omega^2 M + i omega C) X = F(omega),   x(t) = Im(X exp(i omega t)) = A sin(omega t + phi)

with ``A = |X|``, ``phi = arg X`` (M, C, K on rigid ground, tires included). The whole grid
is solved without a Python loop over frequencies: either the modal expansion of the state
matrix (``"modal"``: one eigen-decomposition, then a few array products) or batched LAPACK
solves of the (N, n, n) stack (``"direct"``). Both work through the grid in blocks of
:data:`CHUNK` frequencies so that the temporaries stay in cache.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.vehicle import LinearVehicle

METHODS = ("direct", "modal")
CHUNK = 1024  # frequencies per block of the modal expansion


@dataclass
class FrequencyResponse:
    """Complex steady-state amplitudes on a grid of frequencies.

    Attributes
    ----------
    omega : ndarray, shape (N,)
        Circular frequency [rad/s].
    speed : ndarray, shape (N,)
        Vehicle speed [m/s] at each frequency.
    dofs : tuple of str
        DOF names (columns of ``X``).
    X : ndarray, complex, shape (N, n)
        Complex amplitude of each DOF: ``x(t) = Im(X exp(i omega t))`` [m or rad].

    Unpacks like python-control's response: ``amplitude, phase, omega = frf``.
    """

    omega: np.ndarray
    speed: np.ndarray
    dofs: tuple
    X: np.ndarray

    @property
    def amplitude(self) -> np.ndarray:
        """``A = |X|`` [m or rad], shape (N, n)."""
        return np.abs(self.X)

    @property
    def phase(self) -> np.ndarray:
        """``phi = arg X`` in (-pi, pi] [rad]: ``x = A sin(omega t + phi)``."""
        return np.angle(self.X)

    def __iter__(self):
        return iter((self.amplitude, self.phase, self.omega))

    def __getitem__(self, dof: str) -> np.ndarray:
        """Complex amplitude of one DOF, shape (N,)."""
        return self.X[:, self.dofs.index(dof)]

    def peaks(self, dof: str) -> np.ndarray:
        """Indices of the local maxima of the amplitude of ``dof`` (interior points)."""
        a = np.abs(self[dof])
        if a.size < 3:
            return np.zeros(0, dtype=int)
        i = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
        return i


def road_forcing(vehicle: LinearVehicle, omega, speed, y0: float = 1.0) -> np.ndarray:
    """Complex force amplitudes ``F(omega)`` on the vehicle DOFs, shape (N, n) [N].

    Parameters
    ----------
    vehicle : LinearVehicle
    omega : array_like, shape (N,)
        Circular frequency [rad/s].
    speed : array_like, shape (N,) or scalar
        Vehicle speed [m/s], > 0 (it sets the delay between the contacts).
    y0 : float
        Road amplitude [m].
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    speed = np.broadcast_to(np.asarray(speed, dtype=float), omega.shape)
    if np.any(speed <= 0):
        raise ValueError("speed must be > 0 m/s")
    offs = vehicle.offsets
    psi = np.outer(omega / speed, offs - offs.max())                  # (N, nc)
    a = (vehicle.k_tire + 1j * np.outer(omega, vehicle.c_tire)) * y0 * np.exp(1j * psi)
    return a @ vehicle.contact_selector()                              # (N, n)


def frequency_response(vehicle: LinearVehicle, omega, speed, y0: float = 1.0,
                       method: str = "direct") -> FrequencyResponse:
    """Steady-state response of every DOF to the sine road, whole grid at once.

    Parameters
    ----------
    vehicle : LinearVehicle
        Must have at least one DOF.
    omega : array_like, shape (N,)
        Circular frequencies [rad/s], >= 0.
    speed : array_like, shape (N,) or scalar
        Vehicle speed at each frequency [m/s], > 0.
    y0 : float
        Road amplitude [m].
    method : {"direct", "modal"}
        ``"direct"``: batched complex solves of ``(K - omega^2 M + i omega C) X = F``
        (robust for any system). ``"modal"``: expansion in the eigenvectors of the state
        matrix, ``X = sum_r u_r (w_r . b) / (i omega - lambda_r)`` (fastest; needs a
        well-conditioned eigenbasis, otherwise it falls back to ``"direct"``).

    Returns
    -------
    FrequencyResponse
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if vehicle.nv == 0:
        raise ValueError(f"vehicle {vehicle.name!r} has no DOFs: nothing responds")
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if omega.ndim != 1 or omega.size == 0:
        raise ValueError("omega must be a non-empty 1-D grid")
    if np.any(omega < 0) or not np.all(np.isfinite(omega)):
        raise ValueError("omega must be finite and >= 0 rad/s")
    speed = np.broadcast_to(np.asarray(speed, dtype=float), omega.shape).copy()
    if not np.all(speed > 0) or not np.all(np.isfinite(speed)):
        raise ValueError("speed must be finite and > 0 m/s (it sets the contact delays)")
    M, C, K = vehicle.rigid_ground_matrices()
    if method == "modal":
        X = _modal_solve(M, C, K, vehicle, omega, speed, y0)
        if X is not None:
            return FrequencyResponse(omega, speed, tuple(vehicle.dofs), X)
    F = road_forcing(vehicle, omega, speed, y0)
    X = np.empty_like(F)
    for s in range(0, omega.size, CHUNK):  # one batched LAPACK call per block
        w = omega[s:s + CHUNK, None, None]
        Z = K - w**2 * M + 1j * w * C
        X[s:s + CHUNK] = np.linalg.solve(Z, F[s:s + CHUNK, :, None])[..., 0]
    return FrequencyResponse(omega, speed, tuple(vehicle.dofs), X)


def _modal_solve(M, C, K, vehicle, omega, speed, y0, max_cond: float = 1e8):
    """Modal expansion of the state-space response; ``None`` if the basis is ill-conditioned.

    ``z' = A z + B u``: the tire forces enter as ``u_j = (k_j + i omega c_j) y0 e^{i psi_j}``
    on DOF ``d_j``, ``B = [0; M^-1 S^T]``. With ``A = V diag(lambda) V^-1``,
    ``x = V_top diag(1 / (i omega - lambda)) V^-1 B u``.
    """
    from .modal import state_matrix

    n = M.shape[0]
    lam, V = np.linalg.eig(state_matrix(M, C, K))
    if np.linalg.cond(V) > max_cond:
        return None
    B = np.vstack([np.zeros((n, vehicle.nc)), np.linalg.solve(M, vehicle.contact_selector().T)])
    Gt = np.linalg.solve(V, B).T.copy()                                # (nc, 2n)
    Vt = V[:n].T.copy()                                                # (2n, n)
    d = vehicle.offsets - vehicle.offsets.max()
    kt, ct = vehicle.k_tire, vehicle.c_tire
    X = np.empty((omega.size, n), dtype=complex)
    for s in range(0, omega.size, CHUNK):  # blocks that stay in cache
        w, v = omega[s:s + CHUNK], speed[s:s + CHUNK]
        u = (kt + 1j * np.outer(w, ct)) * (y0 * np.exp(1j * np.outer(w / v, d)))
        X[s:s + CHUNK] = ((u @ Gt) / (1j * w[:, None] - lam)) @ Vt
    return X


def sine_road_response(vehicle: LinearVehicle, y0: float, Lr: float, omega=None, speed=None,
                       method: str = "direct") -> FrequencyResponse:
    """Response to the road ``y0 sin(x / Lr)`` over a grid of ``omega`` or of ``speed``.

    Exactly one of ``omega`` [rad/s] and ``speed`` [m/s] is given; the other follows from
    ``omega = speed / Lr``. ``Lr`` [m] is the road's length scale (wavelength 2 pi Lr).
    """
    if (omega is None) == (speed is None):
        raise ValueError("give exactly one of omega and speed")
    if not Lr > 0:
        raise ValueError(f"Lr must be > 0 m, got {Lr}")
    if omega is None:
        speed = np.atleast_1d(np.asarray(speed, dtype=float))
        omega = speed / Lr
    else:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        speed = omega * Lr
    if np.any(speed <= 0):
        raise ValueError("the grid must be > 0 (speed = omega Lr sets the contact delay)")
    return frequency_response(vehicle, omega, speed, y0=y0, method=method)
