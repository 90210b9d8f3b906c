"""Native FMU backend: FMI 2.0 co-simulation FMUs whose binaries are C, no Python inside.

The builder of :data:`vbfmu.fmu.BACKENDS` ``["native"]``: from an
:class:`~vbfmu.fmu.specs.FmuSpec` (the same one the pythonfmu backend builds) it generates
``model.c`` (the FMU model's variable table, the vehicle type's matrices printed from its
registry definition, the bridge's or road's data) and compiles it with the C runtime in
``c/``; the modelDescription comes from :mod:`vbfmu.fmu.model_description`. Use it through
``vbfmu.fmu.ensure_fmus(scenario, backend="native")``.
"""

from .build import build_native, file_name, native_sources, unit_of
from .generate import BridgeUnit, ImpulseUnit, NativeBuildError, RoadUnit, VehicleUnit

__all__ = ["BridgeUnit", "ImpulseUnit", "NativeBuildError", "RoadUnit", "VehicleUnit",
           "build_native",
           "file_name", "native_sources", "unit_of"]
