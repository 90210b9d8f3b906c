"""The SSP system of a scenario: its FMU components, their connectors and parameter
values, the connections and the default experiment, all derived from what vbfmu defines
once:

* components and their variables: the FMU specs (:mod:`vbfmu.fmu.specs`) and their models'
  variable tables (types, units, causalities);
* parameter values: the specs' start values (``vehicle_start_values``, ...);
* connections: :func:`vbfmu.cosim.coupling.connections`, what the master couples;
* units: the SI definitions of :data:`vbfmu.fmu.model_description.UNITS`.
"""

from __future__ import annotations

import dataclasses

from ..cosim.coupling import connections
from ..fmu.model_description import UNITS
from .model import (
    Component,
    Connection,
    Connector,
    MasterAnnotation,
    ParameterBinding,
    ParameterValue,
    SystemDescription,
)

#: name of the top-level system
SYSTEM = "root"
#: where the FMUs and parameter sets sit in the archive
RESOURCES = "resources"


def generic_step(t_start: float, step: float, points=()) -> float:
    """The communication step [s] of a fixed-step master, ``t_k = t_start + k h``, that
    puts a communication point on the time in ``points`` (at most one: the impulse):
    ``step`` if it already does (to 1e-9 of a step), else the nearest step that does.

    Raises
    ------
    ValueError
        More than one point, or a point not after ``t_start``.
    """
    pts = [float(p) for p in points]
    if not pts:
        return float(step)
    if len(pts) > 1:
        raise ValueError(f"one fixed step cannot land on each of {pts}")
    d = pts[0] - float(t_start)
    if not d > 0:
        raise ValueError(f"communication point {pts[0]} s is not after the start")
    k = max(1, round(d / step))
    if abs(d - k * step) <= 1e-9 * step:
        return float(step)
    return d / k


def role_components(specs: dict) -> dict[str, str]:
    """Coupling role (``vehicle``, ``ground``, ``impulse``) -> component name (the FMU
    kind: ``vehicle``, ``bridge`` or ``road``, ``impulse``)."""
    ground = "bridge" if "bridge" in specs else "road"
    return {"vehicle": "vehicle", "ground": ground, "impulse": "impulse"}


def describe_system(scenario, specs: dict, files: dict, settings, output_dt: float,
                    exposed: dict | None = None) -> SystemDescription:
    """The system of ``scenario`` co-simulated with the FMUs ``files``.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
    specs : dict
        Component name (``vehicle``, ``bridge`` or ``road``, ``impulse``) -> FmuSpec.
    files : dict
        Component name -> the FMU's file name in the archive's ``resources/``.
    settings : vbfmu.cosim.MasterSettings
        The experiment's master settings (the annotation vbfmu's master reads back).
    output_dt : float
        The experiment's output interval [s].
    exposed : dict, optional
        Component name -> the variable names its FMU file has (default: its whole
        variable table); an FMU built without its rate inputs gets no rate connections
        (it takes the rates through fmi2SetRealInputDerivatives).
    """
    roles = role_components(specs)
    nc = scenario.vehicle.nc
    tables = {name: spec.model().variables for name, spec in specs.items()}
    names = {name: {v.name for v in variables} for name, variables in tables.items()}
    if exposed is not None:
        names = {name: names[name] & set(exposed[name]) for name in names}

    def links_of(rates):
        return [Connection(roles[c.source], c.output, roles[c.dest], c.input)
                for c in connections(nc, rates=rates, impulse="impulse" in specs)]

    # the rates where both FMUs have them as variables
    links = links_of(True)
    if not all(k.start_connector in names[k.start_element]
               and k.end_connector in names[k.end_element] for k in links):
        links = links_of(False)
    connected = {(k.start_element, k.start_connector) for k in links} | {
        (k.end_element, k.end_connector) for k in links}
    used_units: set[str] = set()
    components = []
    for name, spec in specs.items():
        variables = tables[name]
        start = spec.start_values
        conns, values = [], []
        for v in variables:
            unit = v.unit or None
            if v.name not in names[name]:
                continue
            if v.causality == "input" and (name, v.name) not in connected:
                continue  # an SSD connector is a promise to connect it (FMPy requires it)
            conns.append(Connector(v.name, v.causality, v.type, unit))
            if v.causality == "parameter" and v.name in start:
                value = bool(start[v.name]) if v.type == "Boolean" else float(start[v.name])
                values.append(ParameterValue(v.name, v.type, value, unit))
            if unit:
                used_units.add(unit)
        bindings = [ParameterBinding(f"{RESOURCES}/{name}.ssv", values=values)] if values \
            else []
        components.append(Component(name, f"{RESOURCES}/{files[name]}", conns, bindings,
                                    spec.structure.get("description")))
    events = (float(scenario.impulse.t),) if scenario.impulse is not None else ()
    master = MasterAnnotation(dataclasses.asdict(settings), float(output_dt),
                              generic_step(scenario.t_start, settings.step, events), events)
    return SystemDescription(
        name=scenario.name, system=SYSTEM, components=components, connections=links,
        units={u: UNITS[u] for u in sorted(used_units)}, start_time=float(scenario.t_start),
        stop_time=float(scenario.t_end), master=master,
        description=f"vbfmu co-simulation '{scenario.name}': "
                    + ", ".join(specs) + f" ({nc} contacts)")

