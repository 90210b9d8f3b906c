"""The experiment's ``fmu:`` section: which backend builds the FMUs of a co-simulation."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field, Strict
from pydantic.dataclasses import dataclass

#: backends that are not builders of FMU files (the models driven in process)
RUNTIME_BACKENDS = ("inprocess",)


def _registered_backend(name: str) -> str:
    from . import BACKENDS

    allowed = ["auto", *sorted(BACKENDS), *RUNTIME_BACKENDS]
    if name not in allowed:
        raise ValueError(f"unknown FMU backend {name!r}; allowed: {', '.join(allowed)}")
    return name


@dataclass(frozen=True, config=ConfigDict(extra="forbid"))
class FmuSettings:
    """FMU settings.

    Parameters
    ----------
    backend : str
        ``"auto"`` (default: ``"native"`` when a C compiler is installed, else
        ``"pythonfmu"``), a key of :data:`vbfmu.fmu.BACKENDS` (``"native"``,
        ``"pythonfmu"``), or ``"inprocess"`` (the FMU models driven in this process, no
        FMU files).
    """

    backend: Annotated[str, Strict(), AfterValidator(_registered_backend), Field(
        description="FMU backend: auto (native if a C compiler is installed, else "
                    "pythonfmu), native, pythonfmu, or inprocess")] = "auto"
