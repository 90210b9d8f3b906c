"""Which model script builds which FMU.

A new vehicle FMU needs a model file ``models/vbfmu_vehicle_<type>.py`` (a subclass of
``LinearVehicleSlave`` with ``make_vehicle``) and one line here. Its parameters (names,
units, bounds) are taken from the vehicle's experiment schema, its DOFs and contacts from
the LinearVehicle the experiment builds.
"""

from __future__ import annotations

from pathlib import Path

#: repository folder holding the pythonfmu model classes
MODELS_DIR = Path(__file__).resolve().parents[2] / "models"

#: vehicle type (experiment ``vehicle.type``) -> model script stem in models/
VEHICLE_MODELS = {
    "rigid_2dof": "vbfmu_vehicle_rigid_2dof",
    "sprung_mass": "vbfmu_vehicle_sprung_mass",
    "quarter_car": "vbfmu_vehicle_quarter_car",
    "halfcar_5dof": "vbfmu_vehicle_halfcar_5dof",
    "linear": "vbfmu_vehicle_linear",
}

#: the bridge model script stem
BRIDGE_MODEL = "vbfmu_bridge"

#: the rigid-road model script stem (the ground when there is no bridge)
ROAD_MODEL = "vbfmu_road"

#: DOF units that are not metres
ANGULAR_DOF_PREFIXES = ("theta", "phi", "psi")


def dof_unit(dof: str) -> str:
    """Unit of a vehicle DOF: ``rad`` for pitch/roll angles, else ``m``."""
    return "rad" if dof.startswith(ANGULAR_DOF_PREFIXES) else "m"
