"""Bridge and road sections of an experiment."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import NonNegative, Positive, Strict


class BridgeConfig(Strict):
    """Euler-Bernoulli bridge by assumed modes."""

    L: Positive = Field(description="span [m]")
    rho: Positive = Field(description="mass per unit length [kg/m]")
    EI: Positive = Field(description="bending stiffness [N m^2]")
    n_modes: int = Field(3, ge=1, le=2000, description="number of assumed-mode terms")
    support: Literal["clamped-clamped", "simply-supported"] = "clamped-clamped"
    basis: str = Field("cosine", description="basis name registered for the support")
    damping_ratio: NonNegative = Field(0.0, lt=1.0, description="modal damping ratio [-]")

    def params(self):
        from ..physics.bridge import BridgeParams

        return BridgeParams(L=self.L, rho=self.rho, EI=self.EI, n=self.n_modes,
                            support=self.support, basis=self.basis, zeta=self.damping_ratio)


class SineRoadConfig(Strict):
    """Road profile r(x) = y0 sin(x / Lr) (the seed's Task 1 road)."""

    profile: Literal["sine"]
    y0: NonNegative = Field(description="amplitude [m]")
    Lr: Positive | None = Field(None, description="length scale: r = y0 sin(x / Lr) [m]")
    wavelength: Positive | None = Field(None, description="wavelength = 2 pi Lr [m]")

    def length_scale(self) -> float:
        """``Lr`` [m], from ``Lr`` or ``wavelength``."""
        import math

        if self.Lr is not None:
            return self.Lr
        if self.wavelength is not None:
            return self.wavelength / (2.0 * math.pi)
        return 10.0

    def build(self):
        from ..physics.road import SineRoad

        return SineRoad(self.y0, self.length_scale())


class FlatRoadConfig(Strict):
    """Flat rigid road."""

    profile: Literal["flat"]

    def build(self):
        from ..physics.road import FlatRoad

        return FlatRoad()
