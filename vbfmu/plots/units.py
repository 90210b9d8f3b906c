"""Axis labels with SI units for result channels and vehicle DOFs."""

from __future__ import annotations

#: DOF name prefixes that are angles
ANGULAR_PREFIXES = ("theta", "phi", "psi")


def dof_unit(dof: str) -> str:
    """Unit of a vehicle DOF: ``rad`` for pitch/roll angles, else ``m``."""
    return "rad" if dof.startswith(ANGULAR_PREFIXES) else "m"


def channel_unit(name: str) -> str:
    """SI unit of a result channel (``vehicle.<dof>[_dot]``, ``bridge.*``, ``contact.*``)."""
    part = name.split(".")
    if part[0] == "vehicle":
        dof = part[1]
        rate = dof.endswith("_dot")
        base = dof_unit(dof[:-4] if rate else dof)
        return f"{base}/s" if rate else base
    if part[0] == "contact":
        return "N" if part[-1] == "F" else "m"
    return "m"


def channel_label(name: str) -> str:
    """``name [unit]``."""
    return f"{name} [{channel_unit(name)}]"
