"""Scalar physical parameters with units and bounds: what an experiment key, an FMU
parameter and its check are generated from (numpy-free, bundled into the FMUs)."""

from __future__ import annotations

import math
from dataclasses import dataclass

_BOUND_OPS = {"gt": (">", lambda v, b: v > b), "ge": (">=", lambda v, b: v >= b),
              "lt": ("<", lambda v, b: v < b), "le": ("<=", lambda v, b: v <= b)}


@dataclass(frozen=True)
class Param:
    """A scalar physical parameter of a vehicle type.

    Parameters
    ----------
    name : str
        Key in the experiment file and FMU variable name (the seed's symbol).
    unit : str
        SI unit as an FMI unit string (``"kg"``, ``"N/m"``, ``"N.s/m"``, ``"kg.m2"``,
        ``"m"``; ``""`` for none).
    doc : str
        What it is, without the unit.
    gt, ge, lt, le : float, optional
        Bounds (greater than, greater or equal, less than, less or equal).
    default : float, optional
        Value when the experiment leaves it out (``None``: required).
    """

    name: str
    unit: str
    doc: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    default: float | None = None

    def bounds(self) -> dict[str, float]:
        """The bounds that are set, e.g. ``{"gt": 0.0}``."""
        return {k: float(v) for k in ("gt", "ge", "lt", "le")
                if (v := getattr(self, k)) is not None}

    def check(self, value) -> str | None:
        """Why ``value`` is not a number in bounds, or None."""
        if isinstance(value, bool):
            return f"must be a number, got {value!r}"
        try:
            v = float(value)
        except (TypeError, ValueError):
            return f"must be a number, got {value!r}"
        if not math.isfinite(v):
            return f"must be finite, got {value!r}"
        for key, (op, ok) in _BOUND_OPS.items():
            bound = getattr(self, key)
            if bound is not None and not ok(v, bound):
                return f"must be {op} {bound:g}, got {v:g}"
        return None


    def spec(self) -> dict:
        """JSON-able form (what an FMU's structure file carries)."""
        return {"name": self.name, "unit": self.unit, "doc": self.doc, **self.bounds(),
                **({"default": float(self.default)} if self.default is not None else {})}

    @classmethod
    def from_spec(cls, spec: dict) -> Param:
        return cls(**spec)

    @property
    def description(self) -> str:
        """``doc [unit]``."""
        return f"{self.doc} [{self.unit or '-'}]"


def check_params(params, values: dict) -> None:
    """ValueError naming the first parameter of ``params`` whose value is out of bounds::

        parameter m = -1 must be > 0 (mass [kg])
    """
    for p in params:
        why = p.check(values[p.name])
        if why:
            raise ValueError(f"parameter {p.name} = {values[p.name]!r} {why.split(', got')[0]} "
                             f"({p.description})")
