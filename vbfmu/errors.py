"""Exceptions a user can act on.

Every error that stems from user input derives from a built-in so callers can catch it
generically, and carries a message that names *what* and *where*.
"""

from __future__ import annotations


class VbfmuError(Exception):
    """Base class of all vbfmu errors."""


class ConfigError(VbfmuError, ValueError):
    """An experiment file or parameter is malformed, unknown or non-physical.

    Parameters
    ----------
    message : str
        What is wrong and what is allowed.
    source : str, optional
        The file the value came from.
    key : str, optional
        Dotted key of the offending value, e.g. ``vehicle.k1``.
    """

    def __init__(self, message: str, source: str | None = None, key: str | None = None):
        self.source = source
        self.key = key
        self.reason = message
        where = ": ".join(p for p in (source, key) if p)
        super().__init__(f"{where}: {message}" if where else message)


class CouplingError(VbfmuError, RuntimeError):
    """The coupled simulation cannot go on (a contact left the ground, unstable step, ...)."""


class FmuCallError(VbfmuError, RuntimeError):
    """An FMU call returned fmi2Discard, fmi2Error or fmi2Fatal, or the FMU could not be loaded.

    Parameters
    ----------
    fmu : str
        Instance or file name of the FMU.
    function : str
        The FMI function (``fmi2DoStep``, ...).
    detail : str
        What the FMU reported.
    """

    def __init__(self, fmu: str, function: str, detail: str = ""):
        self.fmu = fmu
        self.function = function
        msg = f"FMU {fmu!r}: {function} failed"
        super().__init__(f"{msg}: {detail}" if detail else msg)


class UnstableStepError(CouplingError):
    """The co-simulation diverged: the communication step is too large to be stable."""
