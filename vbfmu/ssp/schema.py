"""Validation of SSD and SSV files against the SSP 1.0 XML schemas shipped in
``vbfmu/schemas/ssp1.0`` (Modelica Association, BSD-2-Clause; see the LICENSE there)."""

from __future__ import annotations

import functools
from pathlib import Path

from lxml import etree

#: the folder of the SSP 1.0 schema files
SCHEMA_DIR = Path(__file__).resolve().parents[1] / "schemas" / "ssp1.0"
SSD_SCHEMA = "SystemStructureDescription.xsd"
SSV_SCHEMA = "SystemStructureParameterValues.xsd"


@functools.cache
def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(SCHEMA_DIR / name)))


def schema_errors(data: bytes, schema: str) -> list[str]:
    """The violations of ``schema`` (a file name in :data:`SCHEMA_DIR`) in the XML
    ``data``, each ``line N: message``; empty if it is valid.

    Raises
    ------
    ValueError
        ``data`` is not well-formed XML.
    """
    try:
        doc = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        raise ValueError(f"not well-formed XML: {exc}") from None
    s = _schema(schema)
    if s.validate(doc):
        return []
    return [f"line {e.line}: {e.message}" for e in s.error_log]


def check_ssd(data: bytes) -> None:
    """``ValueError`` with the first violation if ``data`` is not a valid SSP 1.0 SSD."""
    _check(data, SSD_SCHEMA)


def check_ssv(data: bytes) -> None:
    """``ValueError`` with the first violation if ``data`` is not a valid SSP 1.0 SSV."""
    _check(data, SSV_SCHEMA)


def _check(data: bytes, schema: str) -> None:
    errors = schema_errors(data, schema)
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise ValueError(f"not valid against the SSP 1.0 schema {schema}: {errors[0]}{more}")
