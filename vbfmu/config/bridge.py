"""Bridge section of an experiment."""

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
