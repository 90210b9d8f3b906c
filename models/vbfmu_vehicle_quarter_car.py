"""FMU of the quarter car: body (sprung) mass on the suspension, wheel on the tire.

DOFs ``zu`` (wheel) and ``zs`` (body), contact ``wheel`` (contact 1, tire on ``zu``);
parameters ``ms, mu, ks, cs, kt, ct`` as in the experiment file. All the FMU machinery is
in :class:`LinearVehicleSlave`; this file only names the vehicle.
"""

from __future__ import annotations

from models.vbfmu_linear_vehicle import LinearVehicleSlave
from vbfmu.physics.vehicles_extra import quarter_car


class VbfmuVehicleQuarterCar(LinearVehicleSlave):
    """The quarter car as an FMI 2.0 co-simulation FMU."""

    vehicle_type = "quarter_car"

    @staticmethod
    def make_vehicle(p):
        return quarter_car(p["ms"], p["mu"], p["ks"], p["cs"], p["kt"], p["ct"])
