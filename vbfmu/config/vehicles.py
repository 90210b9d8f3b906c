"""Vehicle sections of an experiment: one model per registered vehicle ``type``.

Keys are the seed's symbols; units are SI (see each field's description).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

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


class SprungMassConfig(VehicleBase):
    """A single mass on one tire spring and damper (DOF z)."""

    type: Literal["sprung_mass"]
    m: Positive = Field(description="mass [kg]")
    k: NonNegative = Field(description="spring stiffness [N/m]")
    c: NonNegative = Field(0.0, description="damping [N s/m]")

    def build(self):
        from ..physics.vehicles_extra import sprung_mass

        return sprung_mass(self.m, self.k, self.c)


class QuarterCarConfig(VehicleBase):
    """Quarter car: body (sprung) and wheel (unsprung) mass; DOFs zu (wheel), zs (body)."""

    type: Literal["quarter_car"]
    ms: Positive = Field(description="body (sprung) mass [kg]")
    mu: Positive = Field(description="wheel (unsprung) mass [kg]")
    ks: NonNegative = Field(description="suspension stiffness [N/m]")
    cs: NonNegative = Field(description="suspension damping [N s/m]")
    kt: NonNegative = Field(description="tire stiffness [N/m]")
    ct: NonNegative = Field(0.0, description="tire damping [N s/m]")

    def build(self):
        from ..physics.vehicles_extra import quarter_car

        return quarter_car(self.ms, self.mu, self.ks, self.cs, self.kt, self.ct)


class LinearContactConfig(Strict):
    """One contact of a ``linear`` vehicle: its tire joins DOF ``dof`` to the ground."""

    name: str | None = Field(None, description="contact name (default c1, c2, ...)")
    dof: int | str = Field(description="DOF the tire acts on: 0-based index or DOF name")
    offset: Finite = Field(0.0, description="position ahead of the reference point [m]")
    k: NonNegative = Field(description="tire stiffness [N/m]")
    c: NonNegative = Field(0.0, description="tire damping [N s/m]")


class LinearVehicleConfig(VehicleBase):
    """Any linear vehicle: M, C, K (tires excluded) and its contacts."""

    type: Literal["linear"]
    dofs: list[str] | None = Field(None, description="DOF names (default q1, q2, ...)")
    M: list[list[Finite]] = Field(description="mass matrix [kg, kg m^2], rows")
    C: list[list[Finite]] = Field(description="damping matrix [N s/m], rows, tires excluded")
    K: list[list[Finite]] = Field(description="stiffness matrix [N/m], rows, tires excluded")
    gravity_load: list[Finite] | None = Field(
        None, description="gravity force on each DOF [N], up + (default 0)")
    contacts: list[LinearContactConfig] = Field(min_length=1, description="contacts")

    @field_validator("M")
    @classmethod
    def _check_M(cls, v):
        from ..physics.vehicles_extra import check_definite, check_square, check_symmetric

        A = check_square(v, "M")
        check_symmetric(A, "M")
        check_definite(A, "M", strict=True)
        return v

    @field_validator("C", "K")
    @classmethod
    def _check_CK(cls, v, info: ValidationInfo):
        from ..physics.vehicles_extra import check_definite, check_square, check_symmetric

        M = info.data.get("M")
        A = check_square(v, info.field_name, len(M) if M is not None else None)
        check_symmetric(A, info.field_name)
        check_definite(A, info.field_name, strict=False)
        return v

    @field_validator("dofs", "gravity_load")
    @classmethod
    def _check_len(cls, v, info: ValidationInfo):
        M = info.data.get("M")
        if v is not None and M is not None and len(v) != len(M):
            raise ValueError(f"{info.field_name} needs {len(M)} entries (one per DOF), "
                             f"got {len(v)}")
        if info.field_name == "dofs" and v is not None and len(set(v)) != len(v):
            raise ValueError(f"dofs names must be unique, got {v}")
        return v

    @field_validator("contacts")
    @classmethod
    def _check_contacts(cls, v, info: ValidationInfo):
        from ..physics.vehicles_extra import resolve_dof

        M = info.data.get("M")
        if M is None:
            return v
        dofs = info.data.get("dofs") or [f"q{i + 1}" for i in range(len(M))]
        for j, c in enumerate(v):
            resolve_dof(c.dof, list(dofs), f"contacts[{j}].dof")
        names = [c.name or f"c{j + 1}" for j, c in enumerate(v)]
        if len(set(names)) != len(names):
            raise ValueError(f"contact names must be unique, got {names}")
        return v

    def build(self):
        from ..physics.vehicles_extra import linear

        return linear(self.M, self.C, self.K, [c.model_dump() | {
            "name": c.name or f"c{j + 1}"} for j, c in enumerate(self.contacts)],
            dofs=self.dofs, gravity_load=self.gravity_load)


VehicleConfig = Annotated[
    Rigid2DofConfig | MovingForceConfig | HalfCar5DofConfig | SprungMassConfig
    | QuarterCarConfig | LinearVehicleConfig,
    Field(discriminator="type"),
]
