"""The content of an SSP 1.0 system as plain data: what :mod:`vbfmu.ssp.ssd` writes and
parses, and what the exporter builds and the reader checks.

Only the part of SSP 1.0 a vehicle-ground system uses is modelled: one system of FMU
components, their connectors, parameter bindings (an SSV file or inline values),
connections without transformations, units, the default experiment and vbfmu's own
annotation of the master settings (:class:`MasterAnnotation`). Times in s.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Connector:
    """A connector of a component: an FMU variable by name.

    Attributes
    ----------
    name : str
    kind : str
        ``"input"``, ``"output"`` or ``"parameter"``.
    type : str
        ``"Real"``, ``"Integer"``, ``"Boolean"`` or ``"String"``.
    unit : str, optional
        Unit name (``ssd:Units``) of a Real.
    """

    name: str
    kind: str
    type: str = "Real"
    unit: str | None = None


@dataclass(frozen=True)
class ParameterValue:
    """One parameter of a parameter set: ``value`` is a float, int, bool or str by
    ``type``; ``unit`` for a Real."""

    name: str
    type: str
    value: float | int | bool | str
    unit: str | None = None


@dataclass
class ParameterBinding:
    """A parameter binding of a component or of the system.

    Attributes
    ----------
    source : str, optional
        The SSV file in the archive (``resources/vehicle.ssv``); None: inline values.
    prefix : str
        Prepended to every parameter name before name resolution.
    values : list of ParameterValue
        The parameter set (read from ``source``, or inline).
    """

    source: str | None
    prefix: str = ""
    values: list[ParameterValue] = field(default_factory=list)


@dataclass
class Component:
    """An FMU component: its name in the system, the FMU file in the archive
    (``source``), its connectors and parameter bindings."""

    name: str
    source: str
    connectors: list[Connector] = field(default_factory=list)
    bindings: list[ParameterBinding] = field(default_factory=list)
    description: str | None = None


@dataclass(frozen=True)
class Connection:
    """``start_element.start_connector -> end_element.end_connector`` (element None: a
    connector of the system itself)."""

    start_element: str | None
    start_connector: str
    end_element: str | None
    end_connector: str

    def text(self) -> str:
        def side(e, c):
            return f"{e}.{c}" if e else c

        return f"{side(self.start_element, self.start_connector)} -> " \
               f"{side(self.end_element, self.end_connector)}"


@dataclass(frozen=True)
class MasterAnnotation:
    """vbfmu's annotation of the default experiment (type :data:`vbfmu.ssp.xml.MASTER`).

    Attributes
    ----------
    settings : dict
        The experiment's master settings by field name of
        :class:`vbfmu.cosim.MasterSettings` (algorithm, step, extrapolation, ...).
    output_dt : float, optional
        The experiment's output interval [s].
    generic_step : float, optional
        The communication step [s] a fixed-step master (one that knows nothing of vbfmu)
        should use: the experiment's step, adjusted where needed so that the impulse time
        is a communication point.
    events : tuple of float
        Times [s] that must be communication points (the impulse).
    """

    settings: dict
    output_dt: float | None = None
    generic_step: float | None = None
    events: tuple[float, ...] = ()


@dataclass
class SystemDescription:
    """One ``SystemStructure.ssd``.

    Attributes
    ----------
    name : str
        The SSD's name (vbfmu: the experiment's).
    system : str
        Name of the top-level system.
    components : list of Component
    connections : list of Connection
    bindings : list of ParameterBinding
        Parameter bindings of the system (names ``component.variable``).
    units : dict
        Unit name -> SI base-unit exponents (``{"kg": 1, "m": 1, "s": -2}``).
    start_time, stop_time : float, optional
        The default experiment [s].
    master : MasterAnnotation, optional
    description : str, optional
    generation_tool : str, optional
    """

    name: str
    system: str
    components: list[Component] = field(default_factory=list)
    connections: list[Connection] = field(default_factory=list)
    bindings: list[ParameterBinding] = field(default_factory=list)
    units: dict[str, dict[str, int]] = field(default_factory=dict)
    start_time: float | None = None
    stop_time: float | None = None
    master: MasterAnnotation | None = None
    description: str | None = None
    generation_tool: str | None = None

    def component(self, name: str) -> Component | None:
        return next((c for c in self.components if c.name == name), None)
