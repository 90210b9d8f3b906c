"""From a Scenario to what an FMU is built for (structure) and started with (values).

* :func:`vehicle_structure` / :func:`bridge_structure`: the ``vbfmu_structure.json`` a
  model reads at instantiation (DOF and contact names, parameter list with units and
  bounds, number of modes, ...) and the part of it that goes into the cache key;
* :func:`vehicle_start_values` / :func:`bridge_start_values`: parameter and start values
  of an experiment by FMU variable name, for a master to set before initialization.
"""

from __future__ import annotations

import re

from ..config.vehicles import VehicleBase
from ..errors import ConfigError
from .registry import VEHICLE_MODELS, dof_unit

_UNIT_RE = re.compile(r"\[([^\]]+)\]\s*$")
_BOUND_KEYS = ("gt", "ge", "lt", "le")


def _unit_of(description: str) -> str | None:
    m = _UNIT_RE.search(description or "")
    if not m:
        return None
    u = m.group(1).strip().replace(" ", ".").replace("^", "")
    return None if u in ("-", "") else u


def vehicle_param_specs(vcfg) -> list[dict]:
    """Scalar physical parameters of a vehicle config: name, start, unit, bounds."""
    base = set(VehicleBase.model_fields) | {"type"}
    specs = []
    for name, f in type(vcfg).model_fields.items():
        if name in base:
            continue
        v = getattr(vcfg, name)
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        spec = {"name": name, "start": float(v), "description": f.description or name}
        unit = _unit_of(f.description or "")
        if unit:
            spec["unit"] = unit
        for meta in f.metadata:
            for key in _BOUND_KEYS:
                b = getattr(meta, key, None)
                if b is not None:
                    spec[key] = float(b)
        specs.append(spec)
    return specs


def _default_experiment(scenario) -> dict:
    exp = scenario.exp
    return {"start_time": float(scenario.t_start), "stop_time": float(scenario.t_end),
            "step_size": float(exp.master.step)}


def vehicle_model(scenario) -> str:
    """Model script stem of the scenario's vehicle; ConfigError if it has no FMU."""
    vtype = scenario.exp.vehicle.type
    try:
        return VEHICLE_MODELS[vtype]
    except KeyError:
        raise ConfigError(f"vehicle type {vtype!r} has no FMU; FMUs exist for "
                          f"{sorted(VEHICLE_MODELS)}", scenario.exp.source,
                          "vehicle.type") from None


def vehicle_structure(scenario) -> tuple[dict, dict]:
    """``(structure, structural_key_part)`` of the scenario's vehicle FMU."""
    veh = scenario.vehicle
    vcfg = scenario.exp.vehicle
    dofs = list(veh.dofs)
    structural = {"kind": "vehicle", "vehicle_type": vcfg.type, "dofs": dofs,
                  "contacts": [c.name for c in veh.contacts], "nc": veh.nc}
    if vcfg.type == "linear":  # its matrices and tires are build inputs (no scalar keys)
        structural["linear"] = {
            "M": veh.M.tolist(), "C": veh.C.tolist(), "K": veh.K.tolist(),
            "gravity_load": veh.gravity_load.tolist(),
            "contacts": [{"name": c.name, "offset": c.offset, "dof": c.dof, "k": c.k,
                          "c": c.c} for c in veh.contacts]}
    structure = dict(structural)
    structure.update(
        model_identifier=f"vbfmu_vehicle_{vcfg.type}",
        description=f"vbfmu vehicle '{vcfg.type}' on the vbfmu contact interface "
                    f"({veh.nc} contacts; DOFs {', '.join(dofs)})",
        params=vehicle_param_specs(vcfg),
        offsets=[float(o) for o in veh.offsets],
        dof_units={d: dof_unit(d) for d in dofs},
        start=vehicle_start_values(scenario),
        default_experiment=_default_experiment(scenario),
    )
    return structure, structural


def bridge_structure(scenario) -> tuple[dict, dict]:
    """``(structure, structural_key_part)`` of the scenario's bridge FMU."""
    if scenario.bridge is None:
        raise ValueError("scenario has no bridge")
    p = scenario.bridge.params
    nc = scenario.vehicle.nc
    structural = {"kind": "bridge", "n": int(p.n), "support": p.support, "basis": p.basis,
                  "nc": int(nc)}
    structure = dict(structural)
    structure.update(
        model_identifier="vbfmu_bridge",
        description=f"vbfmu Euler-Bernoulli bridge, {p.support}, {p.n} '{p.basis}' "
                    f"assumed modes, {nc} moving contacts",
        start=bridge_start_values(scenario),
        default_experiment=_default_experiment(scenario),
    )
    return structure, structural


def road_structure(scenario) -> tuple[dict, dict]:
    """``(structure, structural_key_part)`` of the scenario's rigid-road FMU: the number
    of contacts and the profile (``RoadProfile.spec()``; flat without a road)."""
    from ..physics.road import FlatRoad

    road = scenario.road if scenario.road is not None else FlatRoad()
    nc = scenario.vehicle.nc
    structural = {"kind": "road", "nc": int(nc), "road": road.spec()}
    structure = dict(structural)
    structure.update(
        model_identifier="vbfmu_road",
        description=f"vbfmu rigid road, profile '{structural['road']['profile']}', {nc} "
                    "moving contacts",
        default_experiment=_default_experiment(scenario),
    )
    return structure, structural


def vehicle_start_values(scenario) -> dict:
    """Parameter and start values of the vehicle FMU by variable name.

    Physical parameters under their config key names, ``speed``, ``x_ref0``, ``gravity``
    and ``<dof>_0``, ``<dof>_dot_0`` from the scenario's initial state.
    """
    vals = {s["name"]: s["start"] for s in vehicle_param_specs(scenario.exp.vehicle)}
    vals["speed"] = float(scenario.speed)
    vals["x_ref0"] = float(scenario.x_ref0)
    vals["gravity"] = bool(scenario.gravity)
    for i, d in enumerate(scenario.vehicle.dofs):
        vals[f"{d}_0"] = float(scenario.u0[i])
        vals[f"{d}_dot_0"] = float(scenario.ud0[i])
    return vals


def bridge_start_values(scenario) -> dict:
    """Parameter values of the bridge FMU by variable name (``L, rho, EI, zeta,
    convective``); structural choices (n, support, basis, nc) are fixed by the build."""
    if scenario.bridge is None:
        raise ValueError("scenario has no bridge")
    p = scenario.bridge.params
    return {"L": float(p.L), "rho": float(p.rho), "EI": float(p.EI), "zeta": float(p.zeta),
            "convective": bool(scenario.convective)}
