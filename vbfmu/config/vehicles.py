"""Vehicle section of an experiment, generated from the vehicle registry.

Every registered :class:`~vbfmu.vehicles.VehicleType` gets one schema class: the keys every
vehicle has (:class:`VehicleBase`), its scalar parameters with their units, bounds,
descriptions and defaults, and its structure model's keys (for ``linear`` and
``moving_force``). :func:`vehicle_union` is the discriminated union over ``type``; it is
rebuilt when a type is registered, so a new type needs no edit here.
"""

from __future__ import annotations

from functools import cache, lru_cache
from typing import Annotated, Literal

from pydantic import Field, create_model

from ..vehicles import VEHICLES, VehicleType
from .common import Finite, Positive, Strict


class VehicleBase(Strict):
    """Keys every vehicle has."""

    type: str = Field(description="vehicle type (a name registered in vbfmu.vehicles)")
    speed: Positive = Field(description="constant forward speed v0 [m/s]")
    x0: Finite = Field(0.0, description="initial position of the rear-most contact [m]")
    initial: dict[str, Finite] = Field(
        default_factory=dict,
        description="initial displacement (DOF name) and velocity (DOF name + '_dot') [SI]",
    )

    def vehicle_type(self) -> VehicleType:
        return VEHICLES[self.type]

    def param_values(self) -> dict[str, float]:
        """The type's scalar parameters by name."""
        return {p.name: float(getattr(self, p.name)) for p in self.vehicle_type().params}

    def structure(self):
        """The type's structure model (its non-scalar build inputs), or None."""
        model = self.vehicle_type().structure
        if model is None:
            return None
        return model.model_validate({k: getattr(self, k) for k in model.model_fields})

    def build(self):
        """The :class:`~vbfmu.physics.vehicle.LinearVehicle` of this section."""
        return self.vehicle_type().build(self.param_values(), self.structure())


def _unit_text(unit: str) -> str:
    return unit.replace(".", " ").replace("2", "^2") if unit else "-"


def _param_field(p):
    bounds = p.bounds()
    desc = f"{p.doc} [{_unit_text(p.unit)}]"
    typ = Annotated[float, Field(allow_inf_nan=False, **bounds)]
    return (typ, Field(description=desc) if p.default is None
            else Field(p.default, description=desc))


@cache
def vehicle_config_class(vt: VehicleType) -> type[VehicleBase]:
    """The schema class of one vehicle type."""
    bases = (VehicleBase,) if vt.structure is None else (VehicleBase, vt.structure)
    fields = {p.name: _param_field(p) for p in vt.params}
    camel = "".join(w.capitalize() for w in vt.name.split("_"))
    return create_model(f"{camel}VehicleConfig", __base__=bases,
                        __doc__=vt.doc, type=(Literal[vt.name], Field(description=vt.doc)),
                        **fields)


@lru_cache(maxsize=8)
def _union(version: int):
    classes = tuple(vehicle_config_class(VEHICLES[name]) for name in sorted(VEHICLES))
    if len(classes) == 1:
        return classes[0]
    from typing import Union

    return Annotated[Union[classes], Field(discriminator="type")]  # noqa: UP007


def vehicle_union():
    """The discriminated union of every registered vehicle type's schema class."""
    len(VEHICLES)  # load the built-in types before reading the version
    return _union(VEHICLES.version)
