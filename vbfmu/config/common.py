"""Shared schema pieces: strict models and physical-value types."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..monolithic.settings import MethodName


class Strict(BaseModel):
    """Base of every schema section: unknown keys are errors, values are immutable, and
    types are not converted (``m: true``, ``m: "2500"``, ``gravity: 1`` are errors; an
    integer is a valid float)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class CrossingRuns(Strict):
    """What a sweep and a study share: each run is one crossing of the bridge, its end
    time from its speed (``window`` ``on_span``: the front contact reaches x = L;
    ``exit``: the last contact leaves the span; plus ``free_vibration`` fundamental
    periods 1/f1 of the bridge), sampled and solved alike; ``responses`` must not
    repeat (each subclass lists the ones it knows)."""

    window: Literal["on_span", "exit"] = "on_span"
    free_vibration: NonNegative = Field(0.0, description="extra time after the window, "
                                        "in fundamental periods 1/f1 of the bridge [-]")
    points_per_period: int = Field(50, ge=8, le=100_000, description="output samples per "
                                   "shortest natural period (bridge model, vehicle)")
    method: MethodName = Field("LSODA", description="integration method "
                               "(vbfmu.monolithic.settings.METHODS)")
    rtol: Positive = Field(1e-8, lt=1.0)
    atol: Positive = Field(1e-12)

    @model_validator(mode="after")
    def _unique_responses(self):
        responses = getattr(self, "responses", [])
        if len(set(responses)) != len(responses):
            raise ValueError("responses must not repeat")
        return self
