"""Vehicle sections of an experiment: one model per registered vehicle ``type``.

Keys are the seed's symbols; units are SI (see each field's description).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from .common import Finite, NonNegative, Positive, Strict


class VehicleBase(Strict):
    """Keys every vehicle has."""

    speed: Positive = Field(description="constant forward speed v0 [m/s]")
    x0: Finite = Field(0.0, description="initial position of the rear-most contact [m]")
    initial: dict[str, Finite] = Field(
        default_factory=dict,
        description="initial displacement (DOF name) and velocity (DOF name + '_dot') [SI]",
    )


class Rigid2DofConfig(VehicleBase):
    """The seed's Task 2 car (rigid body on two spring-damper contacts)."""

    type: Literal["rigid_2dof"]
    m: Positive = Field(description="mass [kg]")
    I: Positive = Field(description="pitch moment of inertia [kg m^2]")
    a: Positive = Field(description="distance between rear and front contact [m]")
    k1: NonNegative = Field(description="rear spring stiffness [N/m]")
    k2: NonNegative = Field(description="front spring stiffness [N/m]")
    c1: NonNegative = Field(description="rear damping [N s/m]")
    c2: NonNegative = Field(description="front damping [N s/m]")

    def build(self):
        from ..physics.vehicle import rigid_2dof

        return rigid_2dof(self.m, self.I, self.a, self.k1, self.k2, self.c1, self.c2)


class MovingForceConfig(VehicleBase):
    """Constant moving forces (no vehicle DOFs)."""

    type: Literal["moving_force"]
    forces: list[Finite] = Field(min_length=1, description="force per contact [N], downward +")
    offsets: list[Finite] = Field(min_length=1, description="contact offsets ahead [m]")

    @model_validator(mode="after")
    def _same_length(self):
        if len(self.forces) != len(self.offsets):
            raise ValueError("forces and offsets must have the same length")
        return self

    def build(self):
        from ..physics.vehicle import moving_force

        return moving_force(self.forces, self.offsets)


class HalfCar5DofConfig(VehicleBase):
    """The seed's Task 1 half car with engine (DOFs x1, x2, xb, theta_b, xe)."""

    type: Literal["halfcar_5dof"]
    m: Positive = Field(description="wheel (tire-rim) mass [kg]")
    Mb: Positive = Field(description="body mass [kg]")
    Ib: Positive = Field(description="body pitch inertia [kg m^2]")
    me: Positive = Field(description="engine mass [kg]")
    k: NonNegative = Field(description="tire stiffness [N/m]")
    c: NonNegative = Field(description="tire damping [N s/m]")
    k1: NonNegative = Field(description="suspension stiffness [N/m]")
    c1: NonNegative = Field(description="suspension damping [N s/m]")
    k2: NonNegative = Field(description="engine mount stiffness [N/m]")
    c2: NonNegative = Field(description="engine mount damping [N s/m]")
    d: Finite = Field(description="engine mount position ahead of the body centre [m]")
    l1: Positive = Field(description="rear wheel distance behind the body centre [m]")
    l2: Positive = Field(description="front wheel distance ahead of the body centre [m]")

    def params(self):
        from ..physics.halfcar import HalfCarParams

        keys = ("m", "Mb", "Ib", "me", "k", "c", "k1", "c1", "k2", "c2", "d", "l1", "l2")
        return HalfCarParams(**{k: getattr(self, k) for k in keys})

    def build(self):
        from ..physics.halfcar import halfcar_vehicle

        return halfcar_vehicle(self.params())


VehicleConfig = Annotated[
    Rigid2DofConfig | MovingForceConfig | HalfCar5DofConfig,
    Field(discriminator="type"),
]
