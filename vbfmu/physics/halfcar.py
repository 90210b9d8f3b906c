"""The seed's Task 1 vehicle: a 5-DOF half car with an engine on its own mount.

::

                           d
                  |<------------->|
                                  xe  [me]        engine on mount k2, c2 at +d
                                   |
                                 [k2][c2]
         rear  -l1       xb, theta_b  |       +l2  front
          o=====================[Mb, Ib]===========o        body (rigid, pitch theta_b)
          |                                        |
        [k1][c1]                                 [k1][c1]   suspension
          |                                        |
          x2 [m]                                   x1 [m]   wheels (tire-rim)
          |                                        |
        [k ][c ]                                 [k ][c ]   tires
          |                                        |
    ----- y2 ------------------------------------ y1 -----> road, vehicle moves to +x

DOFs, in this order (shared/seed/NOTES.md): ``x1`` front wheel, ``x2`` rear wheel, ``xb``
body heave at the body centre, ``theta_b`` body pitch (positive nose up), ``xe`` engine.
All are vertical displacements [m] (pitch [rad]) from static equilibrium, upward positive.
The front wheel sits ``l2`` ahead of the body centre, the rear wheel ``l1`` behind it and
the engine mount ``d`` ahead of it; linearized geometry (small theta_b)::

    x_f = xb + l2 theta_b,   x_r = xb - l1 theta_b,   x_t = xb + d theta_b

Equations of motion on a road with elevations y1 (front) and y2 (rear)::

    M x'' + C x' + K x = f,    f = Ky [y1, y2] + Cy [y1', y2']

The seed prints C and K with their labels swapped (NOTES.md); here K holds stiffnesses
[N/m] and C damping coefficients [N s/m]. The symbolic derivation from the energies
(:mod:`vbfmu.halfcar.derivation`) is tested equal to these hand-assembled matrices.

This module imports numpy only (it is bundled into FMUs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .vehicle import Contact, G, LinearVehicle

#: DOF names in matrix order
DOFS = ("x1", "x2", "xb", "theta_b", "xe")


@dataclass(frozen=True)
class HalfCarParams:
    """Parameters of the 5-DOF half car (seed Task 1 symbols).

    Parameters
    ----------
    m : float
        Mass of one wheel (tire-rim assembly) [kg], > 0.
    Mb : float
        Body mass [kg], > 0.
    Ib : float
        Body pitch moment of inertia about its centre [kg m^2], > 0.
    me : float
        Engine mass [kg], > 0.
    k : float
        Tire stiffness [N/m], >= 0.
    c : float
        Tire damping [N s/m], >= 0.
    k1 : float
        Suspension stiffness (each wheel) [N/m], >= 0.
    c1 : float
        Suspension damping (each wheel) [N s/m], >= 0.
    k2 : float
        Engine mount stiffness [N/m], >= 0.
    c2 : float
        Engine mount damping [N s/m], >= 0.
    d : float
        Engine mount position ahead of the body centre [m] (any finite value).
    l1 : float
        Rear wheel distance behind the body centre [m], > 0.
    l2 : float
        Front wheel distance ahead of the body centre [m], > 0.

    Raises
    ------
    ValueError
        A value is not finite or outside the range above.

    Examples
    --------
    >>> p = HalfCarParams(m=75, Mb=1650, Ib=2330, me=200, k=2.5e5, c=1.48e3, k1=2.5e5,
    ...                   c1=2.73e3, k2=1.3e5, c2=1.02e3, d=1.65, l1=1.4, l2=1.3)
    >>> p.wheelbase
    2.7
    """

    m: float
    Mb: float
    Ib: float
    me: float
    k: float
    c: float
    k1: float
    c1: float
    k2: float
    c2: float
    d: float
    l1: float
    l2: float

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"half car {f.name} must be a number, got {v!r}")
            if not math.isfinite(float(v)):
                raise ValueError(f"half car {f.name} must be finite, got {v!r}")
            object.__setattr__(self, f.name, float(v))
        for name in ("m", "Mb", "Ib", "me", "l1", "l2"):
            if not getattr(self, name) > 0:
                raise ValueError(f"half car {name} must be > 0, got {getattr(self, name)}")
        for name in ("k", "c", "k1", "c1", "k2", "c2"):
            if getattr(self, name) < 0:
                raise ValueError(f"half car {name} must be >= 0, got {getattr(self, name)}")

    @property
    def wheelbase(self) -> float:
        """Distance between the wheels l1 + l2 [m]."""
        return self.l1 + self.l2

    @classmethod
    def seed(cls) -> HalfCarParams:
        """The seed's values (Task 1, section 1.3)."""
        return cls(m=75.0, Mb=1650.0, Ib=2330.0, me=200.0, k=2.5e5, c=1.48e3, k1=2.5e5,
                   c1=2.73e3, k2=1.3e5, c2=1.02e3, d=1.65, l1=1.4, l2=1.3)


def _mass(p: HalfCarParams) -> np.ndarray:
    return np.diag([p.m, p.m, p.Mb, p.Ib, p.me])


def _suspension(p: HalfCarParams, s1: float, s2: float) -> np.ndarray:
    """Matrix of the suspensions (coefficient s1 each) and the engine mount (s2).

    Each element of coefficient s between DOF displacements ``a . x`` and ``b . x`` adds
    ``s (a - b)(a - b)^T``; the same pattern gives stiffness and damping.
    """
    front = np.array([-1.0, 0.0, 1.0, p.l2, 0.0])   # x_f - x1
    rear = np.array([0.0, -1.0, 1.0, -p.l1, 0.0])   # x_r - x2
    mount = np.array([0.0, 0.0, -1.0, -p.d, 1.0])   # xe - x_t
    return s1 * (np.outer(front, front) + np.outer(rear, rear)) + s2 * np.outer(mount, mount)


def internal_matrices(p: HalfCarParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M, C, K)`` of the half car without its tires (5x5, DOF order :data:`DOFS`).

    Returns
    -------
    M : ndarray
        Mass matrix [kg; kg m^2 for theta_b].
    C : ndarray
        Damping of suspensions and engine mount [N s/m; N s for theta_b rows/columns].
    K : ndarray
        Stiffness of suspensions and engine mount [N/m; N for theta_b rows/columns].
    """
    return _mass(p), _suspension(p, p.c1, p.c2), _suspension(p, p.k1, p.k2)


def halfcar_matrices(p: HalfCarParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M, C, K)`` of the seed's eq. (30), tires included, on rigid ground.

    The tire springs ``k`` and dampers ``c`` add to the wheel diagonals::

        K[0, 0] = K[1, 1] = k + k1,   C[0, 0] = C[1, 1] = c + c1

    Returns
    -------
    M, C, K : ndarray, shape (5, 5)
        Mass [kg], damping [N s/m] and stiffness [N/m] (kg m^2, N m s/rad, N m/rad in the
        theta_b row and column; mixed entries in N s and N).
    """
    M, C, K = internal_matrices(p)
    tire = np.diag([1.0, 1.0, 0.0, 0.0, 0.0])
    return M, C + p.c * tire, K + p.k * tire


def road_input_matrices(p: HalfCarParams) -> tuple[np.ndarray, np.ndarray]:
    """How the road enters the forcing: ``f = Ky @ [y1, y2] + Cy @ [y1', y2']``.

    ``y1`` is the road elevation under the front wheel, ``y2`` under the rear wheel [m]
    (the seed's eq. (30): ``f = [c y1' + k y1, c y2' + k y2, 0, 0, 0]``).

    Returns
    -------
    Ky : ndarray, shape (5, 2)
        [N/m].
    Cy : ndarray, shape (5, 2)
        [N s/m].
    """
    E = np.zeros((5, 2))
    E[0, 0] = E[1, 1] = 1.0
    return p.k * E, p.c * E


def halfcar_vehicle(p: HalfCarParams) -> LinearVehicle:
    """The half car on the common contact interface (:class:`LinearVehicle`).

    Internal matrices (tires excluded); the tires are the contacts, in interface order
    1 = ``front`` (offset +l2, on ``x1``), 2 = ``rear`` (offset -l1, on ``x2``). The
    reference point is the body centre. Gravity loads every mass on its own DOF
    (``-g [m, m, Mb, 0, me]``; the body's centre of mass is its reference point).

    ``vehicle.rigid_ground_matrices()`` equals :func:`halfcar_matrices`.
    """
    M, C, K = internal_matrices(p)
    contacts = (
        Contact("front", +p.l2, 0, p.k, p.c),
        Contact("rear", -p.l1, 1, p.k, p.c),
    )
    gravity = -G * np.array([p.m, p.m, p.Mb, 0.0, p.me])
    return LinearVehicle("halfcar_5dof", DOFS, M, C, K, contacts, gravity_load=gravity)
