"""Shared schema pieces: strict models and physical-value types."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Strict(BaseModel):
    """Base of every schema section: unknown keys are errors, values are immutable, and
    types are not converted (``m: true``, ``m: "2500"``, ``gravity: 1`` are errors; an
    integer is a valid float)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
