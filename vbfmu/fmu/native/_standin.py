"""STAND-IN, to be replaced by main's model registry (one definition per model).

Until every model has one definition that both backends read, this module supplies the
native generator's inputs from what exists today:

* :func:`matrices` -- the vehicle matrices of ``rigid_2dof`` and ``quarter_car`` written
  in plain arithmetic that works on floats and on sympy Symbols, in the shape the
  registry will provide: ``M, C, K`` (internal, tires excluded), per contact ``offset``,
  ``k``, ``c``, ``preload`` and the DOF index, and the ``gravity_load``. They mirror
  ``vbfmu.physics.vehicle.rigid_2dof`` and ``vbfmu.physics.vehicles_extra.quarter_car``
  operation for operation (tested equal to them for random parameters);
* :func:`pythonfmu_variables` -- the variable table read from the pythonfmu model class
  the way ``vbfmu.fmu.build`` does (instantiate it with its structure; ``inst.vars``,
  ``inst.units()``, ``inst.model_structure()``), with the bounds the class checks;
* :func:`vehicle_unit`, :func:`bridge_unit`, :func:`road_unit` -- the unit data.

When the registry lands, :func:`vbfmu.fmu.native.build.native_inputs` is the only caller
to change: it passes the registry's variable table and ``matrices(p)`` instead.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager

from .generate import Bound, BridgeUnit, RoadUnit, Variable, VehicleUnit

G = 9.80665  # standard gravity [m/s^2], as vbfmu.physics.vehicle.G


def _rigid_2dof(p):
    m, I, a = p["m"], p["I"], p["a"]
    pp, qq = m / 4.0 + I / a**2, m / 4.0 - I / a**2
    z = [[0.0, 0.0], [0.0, 0.0]]
    return {
        "dofs": ("y1", "y2"),
        "M": [[pp, qq], [qq, pp]], "C": z, "K": z,
        "contacts": [
            {"name": "rear", "dof": 0, "offset": 0.0, "k": p["k1"], "c": p["c1"],
             "preload": 0.0},
            {"name": "front", "dof": 1, "offset": a, "k": p["k2"], "c": p["c2"],
             "preload": 0.0},
        ],
        "gravity_load": [-m * G / 2.0 * 1.0, -m * G / 2.0 * 1.0],
    }


def _quarter_car(p):
    ms, mu, ks, cs, kt, ct = p["ms"], p["mu"], p["ks"], p["cs"], p["kt"], p["ct"]
    return {
        "dofs": ("zu", "zs"),
        "M": [[mu, 0.0], [0.0, ms]],
        "C": [[cs * 1.0, cs * -1.0], [cs * -1.0, cs * 1.0]],
        "K": [[ks * 1.0, ks * -1.0], [ks * -1.0, ks * 1.0]],
        "contacts": [{"name": "wheel", "dof": 0, "offset": 0.0, "k": kt, "c": ct,
                      "preload": 0.0}],
        "gravity_load": [-mu * G, -ms * G],
    }


#: vehicle type -> (physical parameter names in FMU order, matrices(p))
VEHICLES = {
    "rigid_2dof": (("m", "I", "a", "k1", "k2", "c1", "c2"), _rigid_2dof),
    "quarter_car": (("ms", "mu", "ks", "cs", "kt", "ct"), _quarter_car),
}


def matrices(vehicle_type: str, p: dict) -> dict:
    """The vehicle's matrices for parameters ``p`` (floats or sympy Symbols by name)."""
    try:
        return VEHICLES[vehicle_type][1](p)
    except KeyError:
        raise ValueError(f"vehicle type {vehicle_type!r} has no native stand-in; known: "
                         f"{sorted(VEHICLES)}") from None


def vehicle_unit(vehicle_type: str) -> VehicleUnit:
    """The vehicle unit data: :func:`matrices` evaluated on sympy Symbols."""
    import sympy as sp

    names = VEHICLES[vehicle_type][0]
    mats = matrices(vehicle_type, {n: sp.Symbol(n) for n in names})
    cs = mats["contacts"]

    def tup(rows):
        return tuple(tuple(sp.sympify(x) for x in row) for row in rows)

    return VehicleUnit(
        dofs=tuple(mats["dofs"]), contacts=tuple(c["name"] for c in cs), params=names,
        M=tup(mats["M"]), C=tup(mats["C"]), K=tup(mats["K"]),
        offset=tuple(sp.sympify(c["offset"]) for c in cs),
        k=tuple(sp.sympify(c["k"]) for c in cs), c=tuple(sp.sympify(c["c"]) for c in cs),
        preload=tuple(sp.sympify(c["preload"]) for c in cs),
        contact_dof=tuple(c["dof"] for c in cs),
        gravity_load=tuple(sp.sympify(g) for g in mats["gravity_load"]))


def bridge_unit(structure: dict) -> BridgeUnit:
    """The bridge unit data from a bridge FMU structure (``vbfmu.fmu.structure``)."""
    return BridgeUnit(n=int(structure["n"]), nc=int(structure["nc"]),
                      support=structure["support"], basis=structure["basis"])


def road_unit(structure: dict) -> RoadUnit:
    """The road unit data from a road FMU structure."""
    return RoadUnit(nc=int(structure["nc"]), spec=structure.get("road") or {"profile": "flat"})


# ---------------------------------------------------------------------------------------
# the variable table of the pythonfmu model classes
# ---------------------------------------------------------------------------------------

_OPS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}

#: what models/vbfmu_bridge.py checks in _setup, in its order and words
_BRIDGE_BOUNDS = {
    "L": (Bound("gt", 0.0, "must be > 0 (span [m])"),),
    "rho": (Bound("gt", 0.0, "must be > 0 (mass per unit length [kg/m])"),),
    "EI": (Bound("gt", 0.0, "must be > 0 (bending stiffness [N m2])"),),
    "zeta": (Bound("ge", 0.0, "must be in [0, 1) (modal damping ratio)"),
             Bound("lt", 1.0, "must be in [0, 1) (modal damping ratio)")),
}


def _vehicle_bounds(specs: list[dict]) -> dict[str, tuple[Bound, ...]]:
    """What LinearVehicleSlave._check_bounds checks: each spec's bounds in the order gt,
    ge, lt, le, with its message; then ``speed >= 0``."""
    out = {}
    for spec in specs:
        bs = []
        for key in ("gt", "ge", "lt", "le"):
            if key in spec:
                what = spec.get("description", "")
                bs.append(Bound(key, float(spec[key]),
                                f"must be {_OPS[key]} {spec[key]:g} ({what})"))
        out[spec["name"]] = tuple(bs)
    out["speed"] = (Bound("ge", 0.0, "must be >= 0 m/s"),)
    return out


@contextmanager
def _models_importable():
    from vbfmu.fmu.registry import MODELS_DIR

    root = str(MODELS_DIR.parent)
    added = root not in sys.path
    if added:
        sys.path.insert(0, root)
    try:
        yield
    finally:
        if added:
            sys.path.remove(root)


def pythonfmu_variables(stem: str, structure: dict) -> list[Variable]:
    """The variable table of the pythonfmu model ``models/<stem>.py`` for ``structure``.

    Names, value references (registration order), causalities, start values, units,
    descriptions and direct dependencies as the pythonfmu FMU declares them, plus the
    parameter bounds the class checks at initialization.
    """
    import importlib

    from pythonfmu import Boolean, Fmi2Slave, Real

    with _models_importable():
        module = importlib.import_module(f"models.{stem}")
    cls = None
    for obj in vars(module).values():
        if isinstance(obj, type) and issubclass(obj, Fmi2Slave) and obj.__module__ == \
                module.__name__:
            cls = obj
    if cls is None:
        raise ValueError(f"models/{stem}.py defines no pythonfmu model class")
    inst = cls(instance_name="vbfmu_native_build", structure=structure)
    units, deps = inst.units(), inst.model_structure()
    if structure.get("kind") == "vehicle":
        bounds = _vehicle_bounds(list(structure["params"]))
    elif structure.get("kind") == "bridge":
        bounds = _BRIDGE_BOUNDS
    else:
        bounds = {}
    out = []
    for vr, var in sorted(inst.vars.items()):
        causality = var.causality.name
        if not isinstance(var, (Real, Boolean)):
            raise ValueError(f"variable {var.name}: only Real and Boolean are supported")
        start = None
        if causality != "output":
            start = var.getter()
            start = bool(start) if isinstance(var, Boolean) else float(start)
        out.append(Variable(
            name=var.name, vr=int(vr), causality=causality,
            type="Boolean" if isinstance(var, Boolean) else "Real", start=start,
            unit=units.get(var.name), description=var.description or "",
            depends_on=tuple(deps.get(var.name, ())) if causality == "output" else (),
            bounds=bounds.get(var.name, ()) if causality == "parameter" else ()))
    return out
