"""FMU of a ``linear`` vehicle: M, C, K and tires given in the experiment file.

The matrices, contacts and gravity loads are build inputs (``vbfmu_structure.json``, key
``linear``): every set of matrices is its own FMU (the build cache key covers them). The
FMU has no physical parameters of its own; ``speed``, ``x_ref0``, ``gravity`` and the start
values are set as for every vehicle FMU. All the FMU machinery is in
:class:`LinearVehicleSlave`.
"""

from __future__ import annotations

from models.vbfmu_linear_vehicle import LinearVehicleSlave
from vbfmu.physics.vehicles_extra import linear


class VbfmuVehicleLinear(LinearVehicleSlave):
    """A bring-your-own linear vehicle as an FMI 2.0 co-simulation FMU."""

    vehicle_type = "linear"

    def make_vehicle(self, p):
        s = self.structure["linear"]
        return linear(s["M"], s["C"], s["K"], s["contacts"], dofs=self.structure["dofs"],
                      gravity_load=s["gravity_load"])
