"""Constant forces moving with the vehicle: no DOFs, the classic moving-load case.

::

         P1        P2   ...     forces (downward +), constant
         |         |
         v         v
    -----*---------*-----------> x_j = x0 + offset_j + v t
     offset_1   offset_2

The forces and their offsets are the structure (build inputs) of this type: lists, one
entry per contact ``p1``, ``p2``, ...; a contact carries its force as a preload and has no
tire.
"""

from pydantic import Field, model_validator

from vbfmu.config.common import Finite, Strict
from vbfmu.vehicles import Tyre, VehicleMatrices, VehicleType, register_vehicle


class MovingForces(Strict):
    """Forces and offsets of a moving load."""

    forces: list[Finite] = Field(min_length=1, description="force per contact [N], downward +")
    offsets: list[Finite] = Field(min_length=1, description="contact offsets ahead [m]")

    @model_validator(mode="after")
    def _same_length(self):
        if len(self.forces) != len(self.offsets):
            raise ValueError("forces and offsets must have the same length")
        return self


def matrices(p, s: MovingForces) -> VehicleMatrices:
    tyres = tuple(Tyre(f"p{j + 1}", None, o, 0, 0, f)
                  for j, (f, o) in enumerate(zip(s.forces, s.offsets, strict=True)))
    return VehicleMatrices(M=[], C=[], K=[], tyres=tyres, gravity_load=[])


TYPE = register_vehicle(VehicleType(
    name="moving_force",
    doc="constant moving forces (no vehicle DOFs)",
    params=(),
    dofs=(),
    matrices=matrices,
    structure=MovingForces,
    sketch=__doc__,
    module=__name__,
))
