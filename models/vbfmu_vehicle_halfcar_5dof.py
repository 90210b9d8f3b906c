"""FMU of the seed's Task 1 half car with engine (5 DOFs, two tire contacts).

DOFs ``x1`` (front wheel), ``x2`` (rear wheel), ``xb``, ``theta_b`` (body heave and pitch),
``xe`` (engine); contacts ``front`` (1) and ``rear`` (2); parameters are the seed's symbols
as in the experiment file. All the FMU machinery is in :class:`LinearVehicleSlave`; this
file only names the vehicle.
"""

from __future__ import annotations

from models.vbfmu_linear_vehicle import LinearVehicleSlave
from vbfmu.physics.halfcar import HalfCarParams, halfcar_vehicle

_KEYS = ("m", "Mb", "Ib", "me", "k", "c", "k1", "c1", "k2", "c2", "d", "l1", "l2")


class VbfmuVehicleHalfcar5Dof(LinearVehicleSlave):
    """The 5-DOF half car as an FMI 2.0 co-simulation FMU."""

    vehicle_type = "halfcar_5dof"

    @staticmethod
    def make_vehicle(p):
        return halfcar_vehicle(HalfCarParams(**{k: p[k] for k in _KEYS}))
