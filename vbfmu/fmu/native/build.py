"""From a scenario (or an FMU structure) to a cached native FMU.

The structures are those of the pythonfmu build (:mod:`vbfmu.fmu.structure`), so both
backends are built for the same thing; the generator's inputs (variable table, unit data)
come from :mod:`._standin` until the model registry provides them.

Files: ``<out_dir>/<pythonfmu file stem>_native.fmu`` (``vehicle_rigid_2dof_native.fmu``,
...), model identifiers as the pythonfmu FMUs'. An FMU is rebuilt only when its cache key
(structure, generator and runtime sources, compiler) differs from the one stored in it.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path

from . import _standin
from .generate import C_DIR, GENERATOR_VERSION, RUNTIME_FILES, build_fmu

KEY_FILE = "resources/vbfmu_native.json"

#: the native kernels exist for these vehicle types (more when the registry lands)
NATIVE_VEHICLES = tuple(sorted(_standin.VEHICLES))


def native_inputs(structure: dict):
    """The generator's inputs for an FMU structure of :mod:`vbfmu.fmu.structure`.

    Returns
    -------
    model_identifier : str
    variables : list of generate.Variable
    unit : generate.VehicleUnit, BridgeUnit or RoadUnit
    """
    from vbfmu.fmu.registry import BRIDGE_MODEL, ROAD_MODEL, VEHICLE_MODELS

    kind = structure.get("kind")
    if kind == "vehicle":
        vtype = structure["vehicle_type"]
        if vtype not in _standin.VEHICLES:
            raise ValueError(f"vehicle type {vtype!r} has no native FMU yet; native: "
                             f"{list(NATIVE_VEHICLES)}")
        unit = _standin.vehicle_unit(vtype)
        if list(unit.dofs) != list(structure["dofs"]) or list(unit.contacts) != list(
                structure["contacts"]):
            raise ValueError(f"vehicle {vtype}: stand-in DOFs/contacts {unit.dofs}/"
                             f"{unit.contacts} differ from the structure's")
        stem = VEHICLE_MODELS[vtype]
    elif kind == "bridge":
        unit, stem = _standin.bridge_unit(structure), BRIDGE_MODEL
    elif kind == "road":
        unit, stem = _standin.road_unit(structure), ROAD_MODEL
    else:
        raise ValueError(f"unknown FMU kind {kind!r}")
    variables = _standin.pythonfmu_variables(stem, structure)
    return structure["model_identifier"], variables, unit


def native_key(structure: dict) -> str:
    """Cache key of a native FMU: the structure, the generator and the runtime sources."""
    h = hashlib.sha256()
    h.update(json.dumps({k: v for k, v in structure.items() if k != "key"},
                        sort_keys=True).encode())
    h.update(GENERATOR_VERSION.encode())
    for f in RUNTIME_FILES + ("../generate.py", "../_standin.py"):
        h.update((C_DIR / f).read_bytes())
    return h.hexdigest()


def build_native_fmu(structure: dict, dest, **options) -> Path:
    """Build the native FMU of ``structure`` into ``dest`` (options: see
    :func:`generate.build_fmu`, e.g. ``win64=False``)."""
    mid, variables, unit = native_inputs(structure)
    path = build_fmu(dest, mid, variables, unit,
                     description=structure.get("description", ""),
                     default_experiment=structure.get("default_experiment"),
                     version=native_key(structure)[:12], **options)
    _store_key(path, native_key(structure))
    return path


def _store_key(path: Path, key: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.key")
    with zipfile.ZipFile(path) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            zout.writestr(item, zin.read(item.filename))
        zout.writestr(KEY_FILE, json.dumps({"key": key}))
    os.replace(tmp, path)


def stored_key(path) -> str | None:
    """The cache key stored in a native FMU (None if missing or unreadable)."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read(KEY_FILE)).get("key")
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def _ensure(structure: dict, path: Path, force: bool, **options) -> Path:
    if not force and path.is_file() and stored_key(path) == native_key(structure):
        return path
    return build_native_fmu(structure, path, **options)


def native_fmu_name(pythonfmu_name: str) -> str:
    """``vehicle_rigid_2dof.fmu`` -> ``vehicle_rigid_2dof_native.fmu``."""
    return pythonfmu_name[:-4] + "_native.fmu"


def ensure_native_vehicle_fmu(scenario, out_dir="fmus", force: bool = False,
                              **options) -> Path:
    """The scenario's native vehicle FMU, built unless an up-to-date one exists."""
    from vbfmu.fmu.build import vehicle_fmu_name
    from vbfmu.fmu.structure import vehicle_structure

    structure, _ = vehicle_structure(scenario)
    return _ensure(structure, Path(out_dir) / native_fmu_name(vehicle_fmu_name(scenario)),
                   force, **options)


def ensure_native_bridge_fmu(scenario, out_dir="fmus", force: bool = False,
                             **options) -> Path | None:
    """The scenario's native bridge FMU (None without a bridge)."""
    from vbfmu.fmu.build import bridge_fmu_name
    from vbfmu.fmu.structure import bridge_structure

    if scenario.bridge is None:
        return None
    structure, _ = bridge_structure(scenario)
    return _ensure(structure, Path(out_dir) / native_fmu_name(bridge_fmu_name(scenario)),
                   force, **options)


def ensure_native_road_fmu(scenario, out_dir="fmus", force: bool = False,
                           **options) -> Path:
    """The scenario's native rigid-road FMU (its profile, or flat)."""
    from vbfmu.fmu.build import road_fmu_name
    from vbfmu.fmu.structure import road_structure

    structure, _ = road_structure(scenario)
    return _ensure(structure, Path(out_dir) / native_fmu_name(road_fmu_name(scenario)),
                   force, **options)


def ensure_native_fmus(scenario, out_dir="fmus", force: bool = False, **options) -> dict:
    """``{"vehicle": Path, "bridge": Path or None}`` as :func:`vbfmu.fmu.ensure_fmus`."""
    return {"vehicle": ensure_native_vehicle_fmu(scenario, out_dir, force, **options),
            "bridge": ensure_native_bridge_fmu(scenario, out_dir, force, **options)}
