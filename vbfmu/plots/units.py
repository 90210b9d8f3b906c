"""Axis labels with SI units for result channels."""

from __future__ import annotations


def channel_unit(name: str, dof_units: dict | None = None) -> str:
    """SI unit of a result channel (``vehicle.<dof>[_dot]``, ``bridge.*``, ``contact.*``);
    ``dof_units`` (the vehicle's, DOF -> ``"m"`` or ``"rad"``) for the vehicle DOFs."""
    part = name.split(".")
    if part[0] == "vehicle":
        dof = part[1]
        rate = dof.endswith("_dot")
        base = (dof_units or {}).get(dof[:-4] if rate else dof, "m")
        return f"{base}/s" if rate else base
    if part[0] == "contact":
        return "N" if part[-1] == "F" else "m"
    return "m"


def channel_label(name: str, dof_units: dict | None = None) -> str:
    """``name [unit]``."""
    return f"{name} [{channel_unit(name, dof_units)}]"
