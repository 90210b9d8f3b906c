"""XML names of SSP 1.0 and of vbfmu's annotation, and the number formats both sides
use (floats written with ``repr``: they read back bit for bit)."""

from __future__ import annotations

#: SSP 1.0 namespaces by their usual prefixes
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
#: vbfmu's annotation namespace (content of an ``ssc:Annotation``)
VBFMU_NS = "urn:vbfmu:ssp:1"
#: ``type`` of the annotation carrying the master settings (on the DefaultExperiment)
MASTER = "vbfmu.master"
#: the SSD inside an SSP archive
SSD_FILE = "SystemStructure.ssd"
#: MIME type of an FMU component (SSP 1.0 default)
FMU_TYPE = "application/x-fmu-sharedlibrary"
#: MIME type of a parameter set (SSP 1.0 default)
SSV_TYPE = "application/x-ssp-parameter-set"


def q(prefix: str, tag: str) -> str:
    """Clark name ``{uri}tag`` of ``prefix:tag`` (``prefix`` a key of :data:`NS` or
    ``"vbfmu"``)."""
    uri = VBFMU_NS if prefix == "vbfmu" else NS[prefix]
    return f"{{{uri}}}{tag}"


def fmt(value) -> str:
    """An attribute value: ``true``/``false``, an int, or a float that reads back
    exactly."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_root(data: bytes, prefix: str, tag: str):
    """The root element of the XML ``data``, which must be ``prefix:tag``.

    Raises
    ------
    ValueError
        Not well-formed XML, or another root element.
    """
    from lxml import etree

    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        raise ValueError(f"not well-formed XML: {exc}") from None
    if root.tag != q(prefix, tag):
        raise ValueError(f"root element is {root.tag}, not {prefix}:{tag}")
    return root


def parse_bool(text: str) -> bool:
    """xs:boolean: ``true``/``1`` or ``false``/``0``."""
    t = text.strip()
    if t in ("true", "1"):
        return True
    if t in ("false", "0"):
        return False
    raise ValueError(f"{text!r} is not a boolean (true, false, 1, 0)")


#: the SI base units (and rad) an ``ssc:BaseUnit`` has exponents of
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def units_element(units: dict, prefix: str):
    """``<prefix>:Units`` with one ``ssc:Unit`` per entry (name -> base-unit exponents),
    for an SSD (``prefix`` ``"ssd"``) or a parameter set (``"ssv"``)."""
    from lxml import etree

    ue = etree.Element(q(prefix, "Units"))
    for name, exps in units.items():
        u = etree.SubElement(ue, q("ssc", "Unit"), name=name)
        etree.SubElement(u, q("ssc", "BaseUnit"),
                         {k: str(int(exps[k])) for k in BASE_UNITS if exps.get(k)})
    return ue
