"""vbfmu's model definitions: one module per vehicle type.

Each module builds one :class:`vbfmu.vehicles.VehicleType` (its parameters, matrices,
DOFs, body DOF, sketch) and registers it; everything else - the experiment schema, the
``LinearVehicle`` of the solvers, the FMU variables and generated FMU code, the comfort
analysis - is derived from that entry. Importing this package registers them all.
"""

from . import halfcar_5dof, linear, moving_force, quarter_car, rigid_2dof, sprung_mass

__all__ = ["halfcar_5dof", "linear", "moving_force", "quarter_car", "rigid_2dof",
           "sprung_mass"]
