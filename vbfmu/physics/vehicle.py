"""Linear vehicles on the common contact interface.

A vehicle is ``M u'' + C u' + K u = sum_j e_dj f_j`` with its *internal* matrices (tires
excluded) plus a list of :class:`Contact` s. Contact j sits ``offset`` metres ahead of the
vehicle reference point, carries a tire spring ``k`` and damper ``c`` between vehicle DOF
``dof`` and the ground, and transmits the contact force (positive in compression)::

    F_j = preload_j + [gravity] weight_j - k_j (u_dj - w_j) - c_j (u_dj' - w_j')

A moving force is a contact with ``dof=None`` (no tire, no DOF) and a constant preload.
The factories at the bottom build the registered vehicles; every consumer (monolithic
solver, FMUs, analyses) takes its matrices from here.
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


@dataclass
class LinearVehicle:
    """A linear vehicle on the contact interface.

    Parameters
    ----------
    name : str
        Registry name (``"rigid_2dof"``, ...).
    dofs : tuple of str
        DOF names, in the order of the matrices.
    M, C, K : ndarray, shape (nv, nv)
        Internal mass [kg or kg m^2], damping [N s/m] and stiffness [N/m] matrices,
        tires excluded.
    contacts : tuple of Contact
        Contacts, in interface order (contact 1 first).
    gravity_load : ndarray, shape (nv,)
        Generalized force of gravity on each DOF [N or N m], upward positive.
    """

    name: str
    dofs: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    contacts: tuple[Contact, ...]
    gravity_load: np.ndarray = field(default=None)

    def __post_init__(self):
        nv = len(self.dofs)
        self.M = np.asarray(self.M, dtype=float).reshape(nv, nv)
        self.C = np.asarray(self.C, dtype=float).reshape(nv, nv)
        self.K = np.asarray(self.K, dtype=float).reshape(nv, nv)
        if self.gravity_load is None:
            self.gravity_load = np.zeros(nv)
        self.gravity_load = np.asarray(self.gravity_load, dtype=float).reshape(nv)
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
        wd = np.asarray(wd, dtype=float)
        St = self.contact_selector().T
        lead = w.shape[:-1]
        Su = np.asarray(u, dtype=float).reshape(*lead, self.nv) @ St if self.nv else 0.0
        Sud = np.asarray(ud, dtype=float).reshape(*lead, self.nv) @ St if self.nv else 0.0
        F = self.preloads() - self.k_tire * (Su - w) - self.c_tire * (Sud - wd)
        if gravity:
            F = F + self.static_weights()
        return F


# ---------------------------------------------------------------------------------------
# factories
# ---------------------------------------------------------------------------------------


def rigid_2dof(m, I, a, k1, k2, c1, c2) -> LinearVehicle:
    """The seed's Task 2 car: a rigid body on two spring-damper contacts.

    ::

              y1 (rear)                 y2 (front)
               |<---------- a ---------->|
               o=========== m, I ========o      body: y_c = (y1+y2)/2, theta = (y2-y1)/a
               |                         |
              [k1] [c1]               [k2] [c2]
        ------ x = v t ------------- x = v t + a -----> ground w(x, t)

    DOFs are the body's vertical displacements above the rear (y1) and front (y2)
    contacts. Reference point: the rear contact (offsets 0 and a).

    Parameters
    ----------
    m : float
        Mass [kg].
    I : float
        Pitch moment of inertia about the centre [kg m^2].
    a : float
        Distance between the contacts [m].
    k1, k2 : float
        Rear and front spring stiffness [N/m].
    c1, c2 : float
        Rear and front damping [N s/m].
    """
    for name, v in (("m", m), ("I", I), ("a", a)):
        if not v > 0:
            raise ValueError(f"rigid_2dof {name} must be > 0, got {v}")
    p, q = m / 4.0 + I / a**2, m / 4.0 - I / a**2
    M = np.array([[p, q], [q, p]])
    z = np.zeros((2, 2))
    contacts = (
        Contact("rear", 0.0, 0, k1, c1),
        Contact("front", float(a), 1, k2, c2),
    )
    return LinearVehicle("rigid_2dof", ("y1", "y2"), M, z, z, contacts,
                         gravity_load=-m * G / 2.0 * np.ones(2))


def moving_force(forces, offsets) -> LinearVehicle:
    """Constant forces moving with the vehicle: no DOFs, the classic moving-load case.

    Parameters
    ----------
    forces : sequence of float
        Force of each contact [N], compression (downward) positive.
    offsets : sequence of float
        Position of each force ahead of the reference point [m].
    """
    forces, offsets = list(forces), list(offsets)
    if len(forces) != len(offsets) or not forces:
        raise ValueError("moving_force needs as many offsets as forces (at least one)")
    contacts = tuple(Contact(f"p{j + 1}", float(o), None, 0.0, 0.0, float(f))
                     for j, (f, o) in enumerate(zip(forces, offsets, strict=True)))
    e = np.zeros((0, 0))
    return LinearVehicle("moving_force", (), e, e, e, contacts)
