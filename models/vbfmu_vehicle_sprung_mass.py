"""FMU of a single sprung mass on one tire spring and damper.

DOF ``z``, contact ``wheel`` (contact 1); parameters ``m, k, c`` as in the experiment file.
All the FMU machinery is in :class:`LinearVehicleSlave`; this file only names the vehicle.
"""

from __future__ import annotations

from models.vbfmu_linear_vehicle import LinearVehicleSlave
from vbfmu.physics.vehicles_extra import sprung_mass


class VbfmuVehicleSprungMass(LinearVehicleSlave):
    """The sprung mass as an FMI 2.0 co-simulation FMU."""

    vehicle_type = "sprung_mass"

    @staticmethod
    def make_vehicle(p):
        return sprung_mass(p["m"], p["k"], p["c"])
