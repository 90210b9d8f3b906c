"""FMU of the seed's Task 2 car: a rigid body on two spring-damper contacts.

DOFs ``y1`` (above the rear contact, contact 1) and ``y2`` (above the front contact,
contact 2); parameters ``m, I, a, k1, k2, c1, c2`` as in the experiment file. All the
FMU machinery is in :class:`LinearVehicleSlave`; this file only names the vehicle.
"""

from __future__ import annotations

from models.vbfmu_linear_vehicle import LinearVehicleSlave
from vbfmu.physics.vehicle import rigid_2dof


class VbfmuVehicleRigid2Dof(LinearVehicleSlave):
    """The rigid two-contact car as an FMI 2.0 co-simulation FMU."""

    vehicle_type = "rigid_2dof"

    @staticmethod
    def make_vehicle(p):
        return rigid_2dof(p["m"], p["I"], p["a"], p["k1"], p["k2"], p["c1"], p["c2"])
