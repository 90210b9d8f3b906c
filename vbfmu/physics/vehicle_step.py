"""The exact step of a linear vehicle under polynomial ground motion (numpy only).

Inside a communication step the vehicle on its tires is linear time-invariant::

    M u'' + (C + S^T c S) u' + (K + S^T k S) u = S^T (k w(tau) + c wd(tau))

with every ground input reconstructed as ``value + rate tau + rate2 tau^2 / 2``; the step
is the exact matrix-exponential discretization for such inputs
(:func:`~vbfmu.physics.integrators.poly_input_propagator`). An impulse ``I_j`` [N s] at
contact j is the velocity jump ``du' = M^-1 e_dj I_j``. The outputs (contact forces and
their rates, DOFs) are one affine map of state and inputs, built from the vehicle's
:meth:`~vbfmu.physics.vehicle.LinearVehicle.tyre_map`. This is what every vehicle FMU
runs (:mod:`vbfmu.fmu.core.vehicle`).
"""

from __future__ import annotations

import numpy as np

from .contact import ContactKinematics
from .integrators import lti_state_matrices, poly_input_propagator
from .vehicle import LinearVehicle


class VehicleStepper:
    """Exact steps and outputs of one vehicle (see the module docstring).

    The input vector, for nc contacts, is ``p = [w, wd, der_w, der_wd, der2_w, der2_wd]``
    (6 nc values); the state ``z = [u, u']`` (2 nv).

    Parameters
    ----------
    vehicle : LinearVehicle
    gravity : bool
        Contact forces include the static weight shares.
    speed, x_ref0 : float
        Vehicle speed [m/s] and reference point at t = 0 [m] (contact positions).
    """

    #: step sizes kept in the propagator cache (t_k+1 - t_k differ in the last bits)
    CACHE = 256

    def __init__(self, vehicle: LinearVehicle, gravity: bool, speed: float, x_ref0: float):
        self.vehicle = vehicle
        nv, nc = vehicle.nv, vehicle.nc
        self.nv, self.nc = nv, nc
        self.kinematics = ContactKinematics(x_ref0, tuple(vehicle.offsets), speed)
        M, Ct, Kt = vehicle.rigid_ground_matrices()
        S = vehicle.contact_selector()
        if nv:
            self.A, Minv = lti_state_matrices(M, Ct, Kt)
        else:
            self.A, Minv = np.zeros((0, 0)), np.zeros((0, 0))
        tm = vehicle.tyre_map(gravity)
        # the ground drives the vehicle through the tires: u'' += M^-1 S^T Hg [w; wd]
        drive = Minv @ S.T @ tm.Hg
        self.B = np.vstack([np.zeros((nv, 2 * nc)), drive])
        self.jump = Minv @ S.T  # velocity jump per unit impulse at each contact
        self._props: dict = {}
        # outputs [F, der_F, u, u'] = Y @ [u; u'; w; wd; der_w; der_wd] + y0
        Hu, Hv = tm.Hz[:, :nv], tm.Hz[:, nv:]
        Hw, Hwd = tm.Hg[:, :nc], tm.Hg[:, nc:]
        Z = np.zeros((nc, nc))
        F = np.hstack([tm.Hz, tm.Hg, Z, Z])
        # u'' = Uacc @ y (the equations of motion), F' = Hz [u'; u''] + Hg [der_w; der_wd]
        Uacc = np.hstack([-Minv @ Kt, -Minv @ Ct, drive, np.zeros((nv, 2 * nc))])
        dF = Hv @ Uacc
        dF[:, nv:2 * nv] += Hu
        dF[:, 2 * nv + 2 * nc:2 * nv + 3 * nc] += Hw
        dF[:, 2 * nv + 3 * nc:] += Hwd
        self.Y = np.vstack([F, dF, np.eye(2 * nv, 2 * nv + 4 * nc)])
        self.y0 = np.concatenate([tm.F0, np.zeros(nc + 2 * nv)])

    def propagator(self, h: float):
        """``(Phi, G)`` of one step ``h``: ``z(h) = Phi z + G [p0; p1; p2]`` (cached).

        ``p0 = [w; wd]``, ``p1 = [der_w; der_wd]``, ``p2 = [der2_w; der2_wd]``.
        """
        P = self._cached(h)
        return P[0], P[1]

    def _cached(self, h: float):
        P = self._props.get(h)
        if P is None:
            Phi, G = poly_input_propagator(self.A, self.B, h, order=2)
            nc = self.nc
            # inputs continue along their polynomials: [w, wd, dw, dwd] <- Adv [p0; p1; p2]
            Adv = np.zeros((4 * nc, 6 * nc))
            E = np.eye(2 * nc)
            Adv[:2 * nc] = np.hstack([E, h * E, 0.5 * h * h * E])
            Adv[2 * nc:] = np.hstack([0 * E, E, h * E])
            P = (Phi, np.hstack(G), np.hstack([Phi, *G]), Adv)
            if len(self._props) >= self.CACHE:
                del self._props[next(iter(self._props))]
            self._props[h] = P
        return P

    def kick(self, z: np.ndarray, impulse) -> np.ndarray:
        """The state after impulses ``impulse`` [N s] (shape (nc,)) on the vehicle."""
        z = z.copy()
        z[self.nv:] += self.jump @ np.asarray(impulse, dtype=float)
        return z

    def step(self, z: np.ndarray, p: np.ndarray, h: float):
        """One exact step: ``(z(h), inputs advanced to the step's end)``.

        ``p`` holds the 6 nc inputs; the first 4 nc of them continue along their
        polynomial (what an input not set again is at the next step).
        """
        _, _, PG, Adv = self._cached(h)
        return PG @ np.concatenate((z, p)), Adv @ p

    def outputs(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``[F (nc), der_F (nc), u (nv), u' (nv)]`` for state ``z`` and inputs ``p``."""
        return self.Y @ np.concatenate((z, p[:4 * self.nc])) + self.y0
