"""``SystemStructure.ssd``: write a :class:`~vbfmu.ssp.model.SystemDescription` as SSP 1.0
XML and parse one back.

The parser reads the standard content by namespace and element name, in any order the
schema allows and with any namespace prefixes, so an SSD written by another tool for the
same FMUs reads as well as vbfmu's own. What it does not support (nested systems, signal
dictionaries, parameter mappings, connection transformations) is refused with a message
rather than ignored: each would change what the system computes.
"""

from __future__ import annotations

import dataclasses
import datetime

from lxml import etree

from .model import (
    Component,
    Connection,
    Connector,
    MasterAnnotation,
    ParameterBinding,
    SystemDescription,
)
from .ssv import parameter_set, read_parameter_set
from .xml import (
    BASE_UNITS,
    FMU_TYPE,
    MASTER,
    NS,
    SSV_TYPE,
    VBFMU_NS,
    fmt,
    parse_bool,
    parse_root,
    q,
    units_element,
)

#: ``type`` of the annotation with the step of a generic fixed-step master
FIXED_STEP = "vbfmu.fixed-step"


# -- writing ----------------------------------------------------------------------------
def _connectors(parent, connectors) -> None:
    if not connectors:
        return
    ce = etree.SubElement(parent, q("ssd", "Connectors"))
    for c in connectors:
        e = etree.SubElement(ce, q("ssd", "Connector"), name=c.name, kind=c.kind)
        etree.SubElement(e, q("ssc", c.type), {"unit": c.unit} if c.unit else {})


def _bindings(parent, bindings, units) -> None:
    if not bindings:
        return
    be = etree.SubElement(parent, q("ssd", "ParameterBindings"))
    for b in bindings:
        attrs = {"source": b.source} if b.source else {}
        if b.prefix:
            attrs["prefix"] = b.prefix
        e = etree.SubElement(be, q("ssd", "ParameterBinding"), attrs)
        if not b.source:
            pv = etree.SubElement(e, q("ssd", "ParameterValues"))
            pv.append(parameter_set("inline", b.values, units))


def _master(parent, m: MasterAnnotation) -> None:
    ann = etree.SubElement(parent, q("ssd", "Annotations"))
    a = etree.SubElement(ann, q("ssc", "Annotation"), type=MASTER)
    attrs = {k: fmt(v) for k, v in m.settings.items()}
    if m.output_dt is not None:
        attrs["output_dt"] = fmt(float(m.output_dt))
    etree.SubElement(a, q("vbfmu", "Master"), attrs)
    if m.generic_step is not None:
        a = etree.SubElement(ann, q("ssc", "Annotation"), type=FIXED_STEP)
        attrs = {"stepSize": fmt(float(m.generic_step))}
        if m.events:
            attrs["communicationPoints"] = " ".join(fmt(float(t)) for t in m.events)
        etree.SubElement(a, q("vbfmu", "FixedStepMaster"), attrs)


def write_ssd(d: SystemDescription) -> bytes:
    """The SSD of ``d`` (UTF-8 bytes)."""
    attrs = {"version": "1.0", "name": d.name}
    if d.description:
        attrs["description"] = d.description
    if d.generation_tool:
        attrs["generationTool"] = d.generation_tool
    attrs["generationDateAndTime"] = datetime.datetime.now(datetime.timezone.utc).strftime(
        "%Y-%m-%dT%H:%M:%SZ")
    root = etree.Element(q("ssd", "SystemStructureDescription"),
                         nsmap={**NS, "vbfmu": VBFMU_NS}, attrib=attrs)
    system = etree.SubElement(root, q("ssd", "System"), name=d.system)
    _bindings(system, d.bindings, d.units)
    elements = etree.SubElement(system, q("ssd", "Elements"))
    for c in d.components:
        ca = {"name": c.name, "type": FMU_TYPE, "source": c.source,
              "implementation": "CoSimulation"}
        if c.description:
            ca["description"] = c.description
        e = etree.SubElement(elements, q("ssd", "Component"), ca)
        _connectors(e, c.connectors)
        _bindings(e, c.bindings, d.units)
    if d.connections:
        ce = etree.SubElement(system, q("ssd", "Connections"))
        for k in d.connections:
            a = {"startElement": k.start_element, "startConnector": k.start_connector,
                 "endElement": k.end_element, "endConnector": k.end_connector}
            etree.SubElement(ce, q("ssd", "Connection"),
                             {n: v for n, v in a.items() if v is not None})
    if d.units:
        root.append(units_element(d.units, "ssd"))
    de = {}
    if d.start_time is not None:
        de["startTime"] = fmt(float(d.start_time))
    if d.stop_time is not None:
        de["stopTime"] = fmt(float(d.stop_time))
    if de or d.master is not None:
        dex = etree.SubElement(root, q("ssd", "DefaultExperiment"), de)
        if d.master is not None:
            _master(dex, d.master)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


# -- parsing ----------------------------------------------------------------------------
def _parse_connectors(e) -> list[Connector]:
    out = []
    for c in e.iterfind("ssd:Connectors/ssd:Connector", NS):
        tname, unit = "Real", None
        for child in c:
            if isinstance(child.tag, str) and child.tag.startswith(f"{{{NS['ssc']}}}"):
                tname = etree.QName(child).localname
                unit = child.get("unit")
                break
        out.append(Connector(c.get("name"), c.get("kind"), tname, unit))
    return out


def _parse_bindings(e, where: str) -> list[ParameterBinding]:
    out = []
    for b in e.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        btype = b.get("type", SSV_TYPE)
        if btype != SSV_TYPE:
            raise ValueError(f"{where}: parameter binding of type {btype!r}; only "
                             f"{SSV_TYPE} is supported")
        if b.find("ssd:ParameterMapping", NS) is not None:
            raise ValueError(f"{where}: parameter mappings are not supported")
        if b.get("sourceBase", "SSD") != "SSD":
            raise ValueError(f"{where}: parameter binding with sourceBase="
                             f"{b.get('sourceBase')!r}; only 'SSD' is supported")
        binding = ParameterBinding(b.get("source"), b.get("prefix", "") or "")
        if binding.source is None:
            ps = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            if ps is None:
                raise ValueError(f"{where}: parameter binding with neither a source nor "
                                 "an inline ssv:ParameterSet")
            binding.values = read_parameter_set(ps)
        out.append(binding)
    return out


def _settings_value(field: dataclasses.Field, text: str):
    """An attribute of vbfmu:Master as the type of the MasterSettings field's default."""
    kind = type(field.default)
    if kind is bool:
        return parse_bool(text)
    return kind(text)


def _parse_master(de) -> MasterAnnotation | None:
    from ..cosim.settings import MasterSettings

    master = de.find(f"ssd:Annotations/ssc:Annotation[@type='{MASTER}']/{{{VBFMU_NS}}}Master",
                     NS)
    if master is None:
        return None
    fields = {f.name: f for f in dataclasses.fields(MasterSettings)}
    settings = {}
    for k, v in master.attrib.items():
        if k in fields:
            try:
                settings[k] = _settings_value(fields[k], v)
            except ValueError as exc:
                raise ValueError(f"vbfmu:Master {k}={v!r}: {exc}") from None
    out_dt = master.get("output_dt")
    fixed = de.find(f"ssd:Annotations/ssc:Annotation[@type='{FIXED_STEP}']/"
                    f"{{{VBFMU_NS}}}FixedStepMaster", NS)
    step = float(fixed.get("stepSize")) if fixed is not None else None
    points = tuple(float(t) for t in (fixed.get("communicationPoints") or "").split()) \
        if fixed is not None else ()
    return MasterAnnotation(settings, float(out_dt) if out_dt else None, step, points)


def parse_ssd(data: bytes) -> SystemDescription:
    """The system an SSD describes.

    Raises
    ------
    ValueError
        Not well-formed, not an SSD, or content vbfmu does not support (the message says
        which element).
    """
    root = parse_root(data, "ssd", "SystemStructureDescription")
    system = root.find("ssd:System", NS)
    if system is None:
        raise ValueError("no ssd:System")
    sname = system.get("name")
    d = SystemDescription(name=root.get("name"), system=sname,
                          description=root.get("description"),
                          generation_tool=root.get("generationTool"))
    if system.find("ssd:Connectors/ssd:Connector", NS) is not None:
        raise ValueError(f"system {sname!r}: system connectors are not supported (connect "
                         "the components directly)")
    d.bindings = _parse_bindings(system, f"system {sname!r}")
    for el in system.iterfind("ssd:Elements/*", NS):
        kind = etree.QName(el).localname
        if kind != "Component":
            raise ValueError(f"system {sname!r}: element {kind} {el.get('name')!r} is not "
                             "supported (only FMU components, no nested systems or signal "
                             "dictionaries)")
        name = el.get("name")
        ctype = el.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            raise ValueError(f"component {name!r}: type {ctype!r} is not an FMU "
                             f"({FMU_TYPE})")
        if el.get("implementation", "any") == "ModelExchange":
            raise ValueError(f"component {name!r}: implementation ModelExchange; vbfmu's "
                             "FMUs are co-simulation FMUs")
        d.components.append(Component(name, el.get("source"), _parse_connectors(el),
                                      _parse_bindings(el, f"component {name!r}"),
                                      el.get("description")))
    if system.find("ssd:SignalDictionaries", NS) is not None:
        raise ValueError(f"system {sname!r}: signal dictionaries are not supported")
    for c in system.iterfind("ssd:Connections/ssd:Connection", NS):
        k = Connection(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                       c.get("endConnector"))
        for t in ("LinearTransformation", "BooleanMappingTransformation",
                  "IntegerMappingTransformation", "EnumerationMappingTransformation"):
            tr = c.find(f"ssc:{t}", NS)
            if tr is None:
                continue
            identity = (t == "LinearTransformation" and float(tr.get("factor", 1.0)) == 1.0
                        and float(tr.get("offset", 0.0)) == 0.0)
            if not identity:
                raise ValueError(f"connection {k.text()}: {t} is not supported")
        d.connections.append(k)
    for u in root.iterfind("ssd:Units/ssc:Unit", NS):
        bu = u.find("ssc:BaseUnit", NS)
        d.units[u.get("name")] = {k: int(v) for k, v in (bu.attrib.items() if bu is not None
                                                            else ()) if k in BASE_UNITS}
    de = root.find("ssd:DefaultExperiment", NS)
    if de is not None:
        d.start_time = float(de.get("startTime")) if de.get("startTime") else None
        d.stop_time = float(de.get("stopTime")) if de.get("stopTime") else None
        d.master = _parse_master(de)
    return d
