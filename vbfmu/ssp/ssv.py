"""SSV parameter sets (``ssv:ParameterSet``): write one from parameter values, read one
back (from a file or inline in a parameter binding)."""

from __future__ import annotations

from lxml import etree

from .model import ParameterValue
from .xml import NS, fmt, parse_bool, parse_root, q, units_element

_TYPES = ("Real", "Integer", "Boolean", "String")


def parameter_set(name: str, values, units: dict | None = None) -> etree._Element:
    """The ``ssv:ParameterSet`` element of ``values`` (ParameterValue), with an
    ``ssv:Units`` section for the units they use (``units``: name -> base-unit
    exponents)."""
    root = etree.Element(q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version="1.0", name=name)
    params = etree.SubElement(root, q("ssv", "Parameters"))
    for v in values:
        p = etree.SubElement(params, q("ssv", "Parameter"), name=v.name)
        attrs = {"value": fmt(v.value)}
        if v.type == "Real" and v.unit:
            attrs["unit"] = v.unit
        etree.SubElement(p, q("ssv", v.type), attrs)
    used = sorted({v.unit for v in values if v.type == "Real" and v.unit})
    if used and units:
        root.append(units_element({u: units[u] for u in used}, "ssv"))
    return root


def write_ssv(name: str, values, units: dict | None = None) -> bytes:
    """An SSV file (UTF-8 bytes) holding ``values``."""
    return etree.tostring(parameter_set(name, values, units), xml_declaration=True,
                          encoding="UTF-8", pretty_print=True)


def read_parameter_set(element) -> list[ParameterValue]:
    """The parameters of an ``ssv:ParameterSet`` element.

    Raises
    ------
    ValueError
        A parameter without a value of a supported type (Real, Integer, Boolean, String).
    """
    out = []
    for p in element.iterfind("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        for t in _TYPES:
            e = p.find(f"ssv:{t}", NS)
            if e is None:
                continue
            raw = e.get("value")
            try:
                value = (float(raw) if t == "Real" else int(raw) if t == "Integer"
                         else parse_bool(raw) if t == "Boolean" else str(raw))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"parameter {name!r}: value {raw!r} is not a {t}: "
                                 f"{exc}") from None
            out.append(ParameterValue(name, t, value, e.get("unit") if t == "Real" else None))
            break
        else:
            raise ValueError(f"parameter {name!r} has no Real, Integer, Boolean or String "
                             "value (Enumeration and Binary are not supported)")
    return out


def parse_ssv(data: bytes) -> list[ParameterValue]:
    """The parameters of an SSV file (``ValueError`` if it is not one)."""
    return read_parameter_set(parse_root(data, "ssv", "ParameterSet"))
