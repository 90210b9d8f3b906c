"""Linear vehicles on the common contact interface, and the tyre law (defined here once).

A vehicle is ``M u'' + C u' + K u = sum_j e_dj f_j`` with its *internal* matrices (tires
excluded) plus a list of :class:`Contact` s. Contact j sits ``offset`` metres ahead of the
vehicle reference point, carries a tire spring ``k`` and damper ``c`` between vehicle DOF
``dof`` and the ground, and transmits the contact force (positive in compression)::

    F_j = P_j - k_j (u_dj - w_j) - c_j (u_dj' - w_j'),    P_j = preload_j + [gravity] weight_j

:meth:`LinearVehicle.tyre_map` is that law as one affine map of the vehicle state and the
ground motion; the forces of a run (:meth:`LinearVehicle.contact_forces`), the monolithic
right-hand side (:mod:`vbfmu.physics.coupled`) and the FMU output map
(:mod:`vbfmu.physics.vehicle_step`) all use it. A moving force is a contact with
``dof=None`` (no tire, no DOF) and a constant preload.

Vehicle *types* (their parameters and matrices) are defined in the registry,
:mod:`vbfmu.vehicles`, one module each in ``models/``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

G = 9.80665  # standard gravity [m/s^2]


@dataclass(frozen=True)
class Contact:
    """One contact point of a vehicle with the ground.

    Parameters
    ----------
    name : str
        Contact name (``"rear"``, ``"front"``, ...).
    offset : float
        Position ahead of the vehicle reference point [m].
    dof : int or None
        Index of the vehicle DOF the tire acts on; ``None`` for a pure moving force.
    k : float
        Tire stiffness [N/m].
    c : float
        Tire damping [N s/m].
    preload : float
        Constant force always applied to the ground [N], compression positive.
    """

    name: str
    offset: float
    dof: int | None = None
    k: float = 0.0
    c: float = 0.0
    preload: float = 0.0


@dataclass(frozen=True)
class TyreMap:
    """The tyre law as an affine map (shapes for nc contacts, nv DOFs)::

        F = F0 + Hz @ [u; u'] + Hg @ [w; w']          (contact forces, compression +)
        F' = Hz @ [u'; u''] + Hg @ [w'; w'']           (their rate)

    Attributes
    ----------
    F0 : ndarray, shape (nc,)
        ``P = preload + [gravity] weight`` [N].
    Hz : ndarray, shape (nc, 2 nv)
        ``[-diag(k) S, -diag(c) S]`` (S picks each contact's DOF).
    Hg : ndarray, shape (nc, 2 nc)
        ``[diag(k), diag(c)]``.
    """

    F0: np.ndarray
    Hz: np.ndarray
    Hg: np.ndarray

    def forces(self, z, g) -> np.ndarray:
        """F for states ``z = [u, u']`` (..., 2 nv) and ground ``g = [w, w']`` (..., 2 nc)."""
        F = np.asarray(g, dtype=float) @ self.Hg.T + self.F0
        if self.Hz.shape[1]:
            F = F + np.asarray(z, dtype=float) @ self.Hz.T
        return F


@dataclass
class LinearVehicle:
    """A linear vehicle on the contact interface.

    Parameters
    ----------
    name : str
        Vehicle type (registry name: ``"rigid_2dof"``, ...).
    dofs : tuple of str
        DOF names, in the order of the matrices.
    M, C, K : ndarray, shape (nv, nv)
        Internal mass [kg or kg m^2], damping [N s/m] and stiffness [N/m] matrices,
        tires excluded.
    contacts : tuple of Contact
        Contacts, in interface order (contact 1 first).
    gravity_load : ndarray, shape (nv,)
        Generalized force of gravity on each DOF [N or N m], upward positive.
    params : dict
        The parameter values the type was built from (FMU start values).
    structure : dict or None
        The type's non-scalar build inputs, JSON-able (an FMU's build input).
    dof_units : dict
        DOF name -> ``"m"`` or ``"rad"``.
    body_dof : str or None
        DOF whose acceleration is the ride-comfort signal.
    """

    name: str
    dofs: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    contacts: tuple[Contact, ...]
    gravity_load: np.ndarray = field(default=None)
    params: dict = field(default_factory=dict)
    structure: dict | None = None
    dof_units: dict = field(default_factory=dict)
    body_dof: str | None = None

    def __post_init__(self):
        nv = len(self.dofs)
        self.M = np.asarray(self.M, dtype=float).reshape(nv, nv)
        self.C = np.asarray(self.C, dtype=float).reshape(nv, nv)
        self.K = np.asarray(self.K, dtype=float).reshape(nv, nv)
        if self.gravity_load is None:
            self.gravity_load = np.zeros(nv)
        self.gravity_load = np.asarray(self.gravity_load, dtype=float).reshape(nv)
        self.dof_units = {d: self.dof_units.get(d, "m") for d in self.dofs}
        if self.body_dof is None and self.dofs:
            self.body_dof = self.dofs[-1]
        for c in self.contacts:
            if c.dof is not None and not (0 <= c.dof < nv):
                raise ValueError(f"contact {c.name!r}: dof {c.dof} out of range 0..{nv - 1}")
            if c.k < 0 or c.c < 0:
                raise ValueError(f"contact {c.name!r}: tire k and c must be >= 0")

    @property
    def nv(self) -> int:
        """Number of vehicle DOFs."""
        return len(self.dofs)

    @property
    def nc(self) -> int:
        """Number of contacts."""
        return len(self.contacts)

    @property
    def offsets(self) -> np.ndarray:
        """Contact offsets ahead of the reference point [m], shape (nc,)."""
        return np.array([c.offset for c in self.contacts], dtype=float)

    def contact_selector(self) -> np.ndarray:
        """Matrix S, shape (nc, nv): row j picks the DOF of contact j (zero row if none)."""
        S = np.zeros((self.nc, self.nv))
        for j, c in enumerate(self.contacts):
            if c.dof is not None:
                S[j, c.dof] = 1.0
        return S

    @property
    def k_tire(self) -> np.ndarray:
        """Tire stiffnesses [N/m], shape (nc,)."""
        return np.array([c.k for c in self.contacts], dtype=float)

    @property
    def c_tire(self) -> np.ndarray:
        """Tire damping coefficients [N s/m], shape (nc,)."""
        return np.array([c.c for c in self.contacts], dtype=float)

    def rigid_ground_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K)`` of the vehicle on rigid ground: internal matrices plus tires."""
        S = self.contact_selector()
        return (
            self.M,
            self.C + S.T @ np.diag(self.c_tire) @ S,
            self.K + S.T @ np.diag(self.k_tire) @ S,
        )

    def static_weights(self) -> np.ndarray:
        """Share of the weight carried by each contact [N] (compression positive).

        Static equilibrium on rigid flat ground: ``K_tot u_s = gravity_load``, then
        ``weight_j = -k_j u_s[d_j]``.
        """
        if self.nv == 0:
            return np.zeros(self.nc)
        _, _, Kt = self.rigid_ground_matrices()
        us = np.linalg.solve(Kt, self.gravity_load)
        S = self.contact_selector()
        return -self.k_tire * (S @ us)

    def preloads(self) -> np.ndarray:
        """Constant contact preloads [N], shape (nc,)."""
        return np.array([c.preload for c in self.contacts], dtype=float)

    def static_loads(self, gravity: bool) -> np.ndarray:
        """``P_j = preload_j + [gravity] weight_j`` [N]: what the vehicle puts on the
        ground at rest."""
        P = self.preloads()
        return P + self.static_weights() if gravity else P

    def tyre_map(self, gravity: bool = False) -> TyreMap:
        """The tyre law of this vehicle as a :class:`TyreMap` (see the module docstring)."""
        S = self.contact_selector()
        k, c = self.k_tire, self.c_tire
        return TyreMap(self.static_loads(gravity),
                       -np.hstack([k[:, None] * S, c[:, None] * S]),
                       np.hstack([np.diag(k), np.diag(c)]))

    def contact_forces(self, u, ud, w, wd, gravity: bool = False) -> np.ndarray:
        """Contact forces F_j [N] (compression positive) for vehicle state and ground motion.

        Parameters
        ----------
        u, ud : ndarray, shape (nv,) or (nt, nv)
            Vehicle displacements and velocities (``None`` for a vehicle without DOFs).
        w, wd : ndarray, shape (nc,) or (nt, nc)
            Ground displacement [m] and its total time derivative [m/s] under each contact.
        gravity : bool
            Add the static weight shares.

        Returns
        -------
        ndarray, shape of ``w``
        """
        w = np.asarray(w, dtype=float)
        lead = w.shape[:-1]
        g = np.concatenate([w, np.asarray(wd, dtype=float)], axis=-1)
        z = (np.concatenate([np.asarray(u, dtype=float).reshape(*lead, self.nv),
                             np.asarray(ud, dtype=float).reshape(*lead, self.nv)], axis=-1)
             if self.nv else np.zeros((*lead, 0)))
        return self.tyre_map(gravity).forces(z, g)


# ---------------------------------------------------------------------------------------
# checks: the experiment schema and every vehicle build report the same errors
# ---------------------------------------------------------------------------------------


def check_square(A, key: str, nv: int | None = None) -> np.ndarray:
    """``A`` as a finite square float matrix (of size ``nv`` if given), else ValueError."""
    try:
        A = np.array(A, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{key} must be a square matrix of numbers (list of rows)") from None
    if A.ndim == 0 and nv in (None, 1):
        A = A.reshape(1, 1)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"{key} must be a non-empty square matrix, got shape {A.shape}")
    if nv is not None and A.shape[0] != nv:
        raise ValueError(f"{key} is {A.shape[0]}x{A.shape[0]}, M is {nv}x{nv}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{key} must hold finite numbers")
    return A


def check_symmetric(A, key: str, rtol: float = 1e-9) -> None:
    """ValueError naming the largest asymmetric entry of ``A``."""
    scale = max(float(np.abs(A).max()), np.finfo(float).tiny)
    D = np.abs(A - A.T)
    if D.max() > rtol * scale:
        i, j = np.unravel_index(int(np.argmax(D)), D.shape)
        raise ValueError(f"{key} must be symmetric: {key}[{i}][{j}] = {A[i, j]:g} but "
                         f"{key}[{j}][{i}] = {A[j, i]:g}")


def check_definite(A, key: str, strict: bool, rtol: float = 1e-10) -> None:
    """ValueError if symmetric ``A`` is not positive (semi)definite."""
    ev = np.linalg.eigvalsh(A)
    scale = max(float(np.abs(ev).max()), np.finfo(float).tiny)
    lo = float(ev.min())
    if strict and not lo > rtol * scale:
        raise ValueError(f"{key} must be positive definite: smallest eigenvalue {lo:g}")
    if not strict and lo < -rtol * scale:
        raise ValueError(f"{key} must be positive semidefinite: smallest eigenvalue {lo:g}")


def check_matrices(M, C, K):
    """Validate a linear vehicle's ``M``, ``C``, ``K``; return them as float arrays.

    M symmetric positive definite; C, K symmetric positive semidefinite; same size.
    """
    M = check_square(M, "M")
    nv = M.shape[0]
    C = check_square(C, "C", nv)
    K = check_square(K, "K", nv)
    for A, key in ((M, "M"), (C, "C"), (K, "K")):
        check_symmetric(A, key)
    check_definite(M, "M", strict=True)
    check_definite(C, "C", strict=False)
    check_definite(K, "K", strict=False)
    return M, C, K


def check_vehicle_matrices(M, C, K, contacts, dofs, who: str = "vehicle") -> None:
    """The physics every vehicle must satisfy, whatever its type.

    Raises
    ------
    ValueError
        M, C, K not symmetric positive (semi)definite, repeated DOF or contact names, a
        contact DOF out of range, negative or non-finite tire data, or a free rigid-body
        motion on rigid ground (K plus the tire springs singular).
    """
    nv = len(dofs)
    if len(set(dofs)) != nv:
        raise ValueError(f"{who}: DOF names must be unique, got {list(dofs)}")
    names = [c.name for c in contacts]
    if not names:
        raise ValueError(f"{who}: a vehicle needs at least one contact")
    if len(set(names)) != len(names):
        raise ValueError(f"{who}: contact names must be unique, got {names}")
    for c in contacts:
        if c.dof is not None and not (0 <= c.dof < nv):
            raise ValueError(f"{who}: contact {c.name!r} DOF {c.dof} out of range 0..{nv - 1}")
        vals = (c.offset, c.k, c.c, c.preload)
        if not all(np.isfinite(v) for v in vals):
            raise ValueError(f"{who}: contact {c.name!r}: offset, k, c, preload must be finite")
        if c.k < 0 or c.c < 0:
            raise ValueError(f"{who}: contact {c.name!r}: tire k and c must be >= 0, got "
                             f"k = {c.k:g}, c = {c.c:g}")
    if nv == 0:
        return
    try:
        check_matrices(M, C, K)
    except ValueError as exc:
        raise ValueError(f"{who}: {exc}") from None
    S = np.zeros((len(contacts), nv))
    for j, c in enumerate(contacts):
        if c.dof is not None:
            S[j, c.dof] = 1.0
    Kt = np.asarray(K, float) + S.T @ np.diag([c.k for c in contacts]) @ S
    if np.linalg.matrix_rank(Kt, tol=1e-12 * max(1.0, np.abs(Kt).max())) < nv:
        raise ValueError(f"{who}: K plus the tire springs is singular: the vehicle has a "
                         "free rigid-body motion on rigid ground (add tire springs or "
                         "suspension stiffness)")


def resolve_dof(dof, dofs, key: str) -> int:
    """A contact's DOF given as 0-based index or DOF name, as an index (ValueError if bad)."""
    nv = len(dofs)
    if isinstance(dof, str):
        if dof not in dofs:
            raise ValueError(f"{key} = {dof!r} is not a DOF; allowed: {list(dofs)} or "
                             f"0..{nv - 1}")
        return dofs.index(dof)
    if isinstance(dof, bool) or dof is None or int(dof) != dof:
        raise ValueError(f"{key} must be a DOF index 0..{nv - 1} or name, got {dof!r}")
    if not (0 <= int(dof) < nv):
        raise ValueError(f"{key} = {dof} out of range 0..{nv - 1}")
    return int(dof)
