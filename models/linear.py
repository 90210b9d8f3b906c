"""Any linear vehicle: bring your own ``M``, ``C``, ``K`` and contacts.

::

       +---------------------------------------+
       |  M u'' + C u' + K u = sum_j e_dj f_j  |   internal matrices, tires excluded
       +---------------------------------------+
          | dof d_1           | dof d_2   ...
         [k_1] [c_1]         [k_2] [c_2]          tire elements of the contacts
    ------o------------------o---------------> x_j = x0 + offset_j + v t

DOFs: ``dofs`` (default ``q1``, ``q2``, ...), from static equilibrium, in the order of the
matrices (names starting with ``theta``, ``phi`` or ``psi`` are angles [rad]). Contact j's
tire spring ``k_j`` and damper ``c_j`` join DOF ``d_j`` to the ground, ``offset_j`` metres
ahead of the reference point. The matrices and contacts are the structure (build inputs):
every set of them is its own FMU.
"""

from pydantic import Field, ValidationInfo, field_validator

from vbfmu.config.common import Finite, NonNegative, Strict
from vbfmu.physics.vehicle import check_definite, check_square, check_symmetric, resolve_dof
from vbfmu.vehicles import Tyre, VehicleMatrices, VehicleType, register_vehicle

ANGULAR_PREFIXES = ("theta", "phi", "psi")


class LinearContact(Strict):
    """One contact of a ``linear`` vehicle: its tire joins DOF ``dof`` to the ground."""

    name: str | None = Field(None, description="contact name (default c1, c2, ...)")
    dof: int | str = Field(description="DOF the tire acts on: 0-based index or DOF name")
    offset: Finite = Field(0.0, description="position ahead of the reference point [m]")
    k: NonNegative = Field(description="tire stiffness [N/m]")
    c: NonNegative = Field(0.0, description="tire damping [N s/m]")


class LinearStructure(Strict):
    """M, C, K (tires excluded), DOF names, gravity load and contacts of a linear vehicle."""

    dofs: list[str] | None = Field(None, description="DOF names (default q1, q2, ...)")
    M: list[list[Finite]] = Field(description="mass matrix [kg, kg m^2], rows")
    C: list[list[Finite]] = Field(description="damping matrix [N s/m], rows, tires excluded")
    K: list[list[Finite]] = Field(description="stiffness matrix [N/m], rows, tires excluded")
    gravity_load: list[Finite] | None = Field(
        None, description="gravity force on each DOF [N], up + (default 0)")
    contacts: list[LinearContact] = Field(description="contacts (at least one)")

    @field_validator("M")
    @classmethod
    def _check_M(cls, v):
        A = check_square(v, "M")
        check_symmetric(A, "M")
        check_definite(A, "M", strict=True)
        return v

    @field_validator("C", "K")
    @classmethod
    def _check_CK(cls, v, info: ValidationInfo):
        M = info.data.get("M")
        A = check_square(v, info.field_name, len(M) if M is not None else None)
        check_symmetric(A, info.field_name)
        check_definite(A, info.field_name, strict=False)
        return v

    @field_validator("gravity_load")
    @classmethod
    def _check_len(cls, v, info: ValidationInfo):
        M = info.data.get("M")
        if v is not None and M is not None and len(v) != len(M):
            raise ValueError(f"gravity_load needs {len(M)} entries (one per DOF), got {len(v)}")
        return v

    @field_validator("dofs")
    @classmethod
    def _check_dofs(cls, v):
        if v is not None and len(set(v)) != len(v):
            raise ValueError(f"dofs names must be unique, got {v}")
        return v

    @field_validator("contacts")
    @classmethod
    def _check_contacts(cls, v, info: ValidationInfo):
        if not v:
            raise ValueError("a vehicle needs at least one contact")
        M = info.data.get("M")
        if M is None:
            return v
        dofs = info.data.get("dofs") or [f"q{i + 1}" for i in range(len(M))]
        if len(dofs) != len(M):
            raise ValueError(f"dofs needs {len(M)} names (one per DOF), got {len(dofs)}")
        for j, c in enumerate(v):
            resolve_dof(c.dof, list(dofs), f"contacts[{j}].dof")
        names = [c.name or f"c{j + 1}" for j, c in enumerate(v)]
        if len(set(names)) != len(names):
            raise ValueError(f"contact names must be unique, got {names}")
        return v


def dofs(s: LinearStructure) -> tuple[str, ...]:
    return tuple(s.dofs) if s.dofs else tuple(f"q{i + 1}" for i in range(len(s.M)))


def angular_dofs(s: LinearStructure) -> tuple[str, ...]:
    return tuple(d for d in dofs(s) if d.startswith(ANGULAR_PREFIXES))


def matrices(p, s: LinearStructure) -> VehicleMatrices:
    names = dofs(s)
    tyres = tuple(Tyre(c.name or f"c{j + 1}", resolve_dof(c.dof, names, f"contacts[{j}].dof"),
                       c.offset, c.k, c.c) for j, c in enumerate(s.contacts))
    g = s.gravity_load if s.gravity_load is not None else [0.0] * len(s.M)
    return VehicleMatrices(M=s.M, C=s.C, K=s.K, tyres=tyres, gravity_load=g)


TYPE = register_vehicle(VehicleType(
    name="linear",
    doc="any linear vehicle: M, C, K (tires excluded) and its contacts",
    params=(),
    dofs=dofs,
    matrices=matrices,
    angular_dofs=angular_dofs,
    structure=LinearStructure,
    sketch=__doc__,
    module=__name__,
))
