"""Native FMU backend: FMI 2.0 co-simulation FMUs whose binaries are C, no Python inside.

Same variables, value references, units, start values and step numerics as the pythonfmu
FMUs of :mod:`vbfmu.fmu`; the C runtime is in ``c/``, the generator in :mod:`.generate`.

Public API::

    ensure_native_fmus(scenario, out_dir="fmus", force=False)
        -> {"vehicle": Path, "bridge": Path | None}
    ensure_native_vehicle_fmu / _bridge_fmu / _road_fmu(scenario, out_dir, force) -> Path
    build_native_fmu(structure, dest, win64=None) -> Path   # a vbfmu.fmu.structure dict
    generate.build_fmu(dest, model_identifier, variables, unit, ...) -> Path   # explicit
"""

from .build import (
    build_native_fmu,
    ensure_native_bridge_fmu,
    ensure_native_fmus,
    ensure_native_road_fmu,
    ensure_native_vehicle_fmu,
    native_fmu_name,
    native_inputs,
)
from .generate import Bound, BridgeUnit, NativeBuildError, RoadUnit, Variable, VehicleUnit

__all__ = [
    "Bound",
    "BridgeUnit",
    "NativeBuildError",
    "RoadUnit",
    "Variable",
    "VehicleUnit",
    "build_native_fmu",
    "ensure_native_bridge_fmu",
    "ensure_native_fmus",
    "ensure_native_road_fmu",
    "ensure_native_vehicle_fmu",
    "native_fmu_name",
    "native_inputs",
]
