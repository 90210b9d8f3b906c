"""Read an SSP archive into checked parts: the parsed SSD, each component's FMU (its
model description and vbfmu structure file, extracted to a working folder) with its
parameter values, and the connections, every one resolved against the FMUs' variables.

Only standard SSP content decides what is read: components and their sources,
connectors, parameter bindings (SSV files or inline, component or system level, with
prefixes, later bindings over earlier, system over component), connections. Any bad
input is a :class:`~vbfmu.errors.ConfigError` whose one line names the archive, the file
in it and what is wrong.

Deliberately stricter than SSP 1.0 in one point: a parameter name that matches no
variable is an error, not ignored (a misspelt parameter would otherwise silently keep
the FMU's own value).
"""

from __future__ import annotations

import contextlib
import json
import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from ..errors import ConfigError
from .model import Connection, SystemDescription
from .schema import check_ssd, check_ssv
from .ssd import parse_ssd
from .ssv import parse_ssv
from .xml import SSD_FILE

#: the structure file inside every vbfmu FMU (both backends)
STRUCTURE_FILE = "resources/vbfmu_structure.json"
_KINDS = {"input": "input", "output": "output", "parameter": "parameter",
          "calculatedParameter": "calculatedParameter", "inout": None}


@dataclass
class LoadedComponent:
    """One FMU component of the system, read and checked.

    Attributes
    ----------
    name, source : str
        Its name in the system and its FMU in the archive.
    path : Path
        The FMU extracted to the working folder.
    kind : str
        The vbfmu model kind (``vehicle``, ``bridge``, ``road``, ``impulse``).
    structure : dict
        The FMU's ``vbfmu_structure.json``.
    variables : dict
        Variable name -> fmpy ``ScalarVariable``.
    values : dict
        Parameter name -> value: the FMU's start values, overridden by the bindings.
    bound : set
        The parameters a binding set.
    default_experiment : object
        fmpy's DefaultExperiment of the FMU (or None).
    """

    name: str
    source: str
    path: Path
    kind: str
    structure: dict
    variables: dict
    values: dict = field(default_factory=dict)
    bound: set = field(default_factory=set)
    default_experiment: object = None


@dataclass
class SspSystem:
    """An SSP read and checked (:func:`open_ssp`)."""

    path: Path
    description: SystemDescription
    components: dict[str, LoadedComponent]
    connections: list[Connection]

    def fail(self, message: str, where: str = SSD_FILE) -> ConfigError:
        return ConfigError(message, str(self.path), where)


@contextlib.contextmanager
def open_ssp(path):
    """Read the SSP ``path``; the FMUs are extracted to a temporary folder removed when
    the context ends.

    Yields
    ------
    SspSystem

    Raises
    ------
    ConfigError
        Not an SSP archive, an SSD or SSV that is not valid SSP 1.0, content vbfmu does
        not support, a missing FMU, a connector, connection or parameter naming a
        variable the FMU does not have.
    """
    work = Path(tempfile.mkdtemp(prefix="vbfmu-ssp-"))
    try:
        yield read_ssp(path, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def read_ssp(path, workdir) -> SspSystem:
    """Read the SSP ``path``, extracting its FMUs into ``workdir`` (see :func:`open_ssp`)."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise ConfigError("file not found", src)
    try:
        z = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        raise ConfigError(f"not an SSP archive (a zip file): {exc}", src) from None
    with z:
        names = set(z.namelist())
        if SSD_FILE not in names:
            raise ConfigError(f"no {SSD_FILE} at the root of the archive", src)
        data = z.read(SSD_FILE)
        try:
            check_ssd(data)
            d = parse_ssd(data)
        except ValueError as exc:
            raise ConfigError(str(exc), src, SSD_FILE) from None
        system = SspSystem(path, d, {}, [])
        if not d.components:
            raise system.fail("the system has no components")
        for i, c in enumerate(d.components):
            if c.name in system.components:
                raise system.fail(f"two components are named {c.name!r}")
            system.components[c.name] = _component(system, z, names, c,
                                                   Path(workdir) / f"component{i}.fmu")
        for c in d.components:
            for b in c.bindings:
                _bind(system, z, names, b, system.components[c.name])
        for b in d.bindings:
            _bind(system, z, names, b, None)
        system.connections = [_connection(system, k) for k in d.connections]
    return system


def _member(source: str) -> str:
    p = PurePosixPath(source)
    parts = [x for x in p.parts if x not in (".",)]
    return "/".join(parts)


def _component(system: SspSystem, z, names, c, fmu: Path) -> LoadedComponent:
    from fmpy import read_model_description

    src = c.source or ""
    if ":" in src.split("/")[0]:
        raise system.fail(f"component {c.name!r}: source {src!r} is not a file in the "
                          "archive (an absolute URI)")
    member = _member(src)
    if member not in names:
        raise system.fail(f"component {c.name!r}: its FMU {src} is not in the archive")
    fmu.write_bytes(z.read(member))
    try:
        md = read_model_description(str(fmu), validate=False)
    except Exception as exc:  # noqa: BLE001 - fmpy raises bare exceptions
        raise system.fail(f"component {c.name!r}: {src} is not a valid FMU: {exc}") from None
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise system.fail(f"component {c.name!r}: {src} is not an FMI 2.0 co-simulation FMU")
    try:
        with zipfile.ZipFile(fmu) as f:
            structure = json.loads(f.read(STRUCTURE_FILE))
    except (KeyError, ValueError, zipfile.BadZipFile):
        raise system.fail(f"component {c.name!r}: {src} is not a vbfmu FMU (no "
                          f"{STRUCTURE_FILE}); vbfmu's master runs vbfmu FMUs") from None
    variables = {v.name: v for v in md.modelVariables}
    for con in c.connectors:
        v = variables.get(con.name)
        if v is None:
            raise system.fail(f"component {c.name!r}: connector {con.name!r} is no variable "
                              f"of {src}")
        want = _KINDS.get(con.kind)
        if want is not None and v.causality != want:
            raise system.fail(f"component {c.name!r}: connector {con.name!r} has kind "
                              f"{con.kind!r} but the FMU's variable is {v.causality!r}")
    values = {v.name: _start(v) for v in md.modelVariables if v.causality == "parameter"}
    return LoadedComponent(c.name, src, fmu, structure.get("kind", ""), structure, variables,
                           values, set(), md.defaultExperiment)


def _start(v):
    if v.start is None:
        return None
    if v.type == "Boolean":
        return str(v.start) in ("true", "1", "True")
    if v.type == "Real":
        return float(v.start)
    return v.start


def _bind(system: SspSystem, z, names, b, comp: LoadedComponent | None) -> None:
    where = SSD_FILE
    values = b.values
    if b.source is not None:
        member = _member(b.source)
        where = member
        if member not in names:
            raise system.fail(f"parameter binding: {b.source} is not in the archive")
        data = z.read(member)
        try:
            check_ssv(data)
            values = parse_ssv(data)
        except ValueError as exc:
            raise system.fail(str(exc), member) from None
    for pv in values:
        name = b.prefix + pv.name
        target = comp
        if target is None:  # system level: component.variable
            cname, _, name = name.partition(".")
            target = system.components.get(cname)
            if target is None or not name:
                raise system.fail(f"parameter {b.prefix + pv.name!r} names no component "
                                  "variable (component.variable)", where)
        v = target.variables.get(name)
        if v is None or v.causality != "parameter":
            what = "no variable" if v is None else f"a {v.causality}, not a parameter"
            raise system.fail(f"parameter {name!r} is {what} of component "
                              f"{target.name!r} ({target.source})", where)
        value = pv.value
        if v.type == "Real" and pv.type in ("Real", "Integer"):
            value = float(value)
        elif v.type == "Boolean" and pv.type == "Boolean":
            value = bool(value)
        else:
            raise system.fail(f"parameter {name!r} of component {target.name!r} is a "
                              f"{v.type}, the binding gives a {pv.type}", where)
        target.values[name] = value
        target.bound.add(name)


def _connection(system: SspSystem, k: Connection) -> Connection:
    """``k`` checked against the components, as output -> input."""
    ends = []
    for element, connector in ((k.start_element, k.start_connector),
                               (k.end_element, k.end_connector)):
        if element is None:
            raise system.fail(f"connection {k.text()}: connections to the system's own "
                              "connectors are not supported")
        comp = system.components.get(element)
        if comp is None:
            raise system.fail(f"connection {k.text()}: no component {element!r}")
        declared = {c.name for c in system.description.component(element).connectors}
        v = comp.variables.get(connector)
        if v is None:
            raise system.fail(f"connection {k.text()}: {connector!r} is no variable of "
                              f"component {element!r} ({comp.source})")
        if connector not in declared:
            raise system.fail(f"connection {k.text()}: component {element!r} has no "
                              f"connector {connector!r}")
        ends.append(v.causality)
    if ends == ["input", "output"]:
        return Connection(k.end_element, k.end_connector, k.start_element, k.start_connector)
    if ends != ["output", "input"]:
        raise system.fail(f"connection {k.text()}: connects a {ends[0]} to a {ends[1]}; "
                          "a connection goes from an output to an input")
    return k
