"""Build the vbfmu FMUs (pythonfmu) and give their start values.

Public API (used by the co-simulation master)::

    ensure_fmus(scenario, out_dir="fmus", force=False) -> {"vehicle": Path, "bridge": Path | None}
    vehicle_start_values(scenario) -> {variable name: value}
    bridge_start_values(scenario) -> {variable name: value}

See docs/ARCHITECTURE.md ("FMU variable contract") for the variables and README "FMUs".
"""

from .build import (
    bridge_fmu_name,
    build_fmu,
    cache_key,
    ensure_bridge_fmu,
    ensure_fmus,
    ensure_road_fmu,
    ensure_vehicle_fmu,
    fmu_key,
    road_fmu_name,
    vehicle_fmu_name,
)
from .structure import bridge_start_values, vehicle_start_values

__all__ = [
    "bridge_fmu_name",
    "bridge_start_values",
    "build_fmu",
    "cache_key",
    "ensure_bridge_fmu",
    "ensure_fmus",
    "ensure_road_fmu",
    "ensure_vehicle_fmu",
    "fmu_key",
    "road_fmu_name",
    "vehicle_fmu_name",
    "vehicle_start_values",
]
