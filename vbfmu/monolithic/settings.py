"""Settings of the monolithic solver: the experiment's ``monolithic:`` section, and the
registry of integration methods.

Defined once: the experiment schema uses :class:`MonolithicSettings` as the section's
type and :func:`vbfmu.monolithic.solve_monolithic` takes an instance; it validates itself
on construction. :data:`METHODS` names the methods; a method is imported only when a run
uses it.
"""

from __future__ import annotations

import importlib
from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field, Strict
from pydantic.dataclasses import dataclass

#: method name -> ``"module:class"`` of its integrator (``LSODA`` runs through
#: ``scipy.integrate.odeint``, the others are scipy ``OdeSolver`` classes)
METHODS = {
    "DOP853": "scipy.integrate:DOP853",
    "RK45": "scipy.integrate:RK45",
    "Radau": "scipy.integrate:Radau",
    "LSODA": "scipy.integrate:LSODA",
}


def register_method(name: str, target: str) -> None:
    """Register an ``OdeSolver`` subclass as ``name`` (``target``: ``"module:class"``)."""
    METHODS[name] = target


def method_class(name: str):
    """The integrator class of method ``name`` (imported now)."""
    module, attr = METHODS[name].split(":")
    return getattr(importlib.import_module(module), attr)


def _registered_method(name: str) -> str:
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; allowed: {', '.join(sorted(METHODS))}")
    return name


#: a method name, checked against :data:`METHODS`
MethodName = Annotated[str, Strict(), AfterValidator(_registered_method)]


@dataclass(frozen=True, config=ConfigDict(extra="forbid"))
class MonolithicSettings:
    """Monolithic solver settings.

    Parameters
    ----------
    method : str
        A key of :data:`METHODS`: ``"DOP853"`` (default), ``"RK45"``, ``"Radau"`` or
        ``"LSODA"``.
    rtol : float
        Relative tolerance of the local error control, in (0, 1).
    atol : float
        Absolute tolerance [m, m/s on bridge basis coordinates and vehicle DOFs], > 0.
    """

    method: Annotated[MethodName, Field(
        description="integration method (vbfmu.monolithic.settings.METHODS)")] = "DOP853"
    rtol: Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False,
                                 description="relative tolerance")] = 1e-9
    atol: Annotated[float, Field(gt=0, allow_inf_nan=False,
                                 description="absolute tolerance [m, m/s]")] = 1e-12
