"""The FMU of the Euler-Bernoulli bridge (assumed modes) under moving contact forces.

Structure (fixed by the build): number of terms ``n``, ``support``, ``basis``, number of
contacts ``nc`` and, optionally, a road profile on the deck (``road``, a
:meth:`~vbfmu.physics.road.RoadProfile.spec`). Parameters: ``L``, ``rho``, ``EI``,
``zeta``, ``convective``. The step and the outputs are
:class:`~vbfmu.physics.bridge_step.BridgeStepper`.

Variables (contact index j = 1..nc)

* inputs: ``x_j`` [m], ``v_j`` [m/s], ``F_j`` [N] (compression positive), ``der_F_j``
  [N/s], ``der2_F_j`` [N/s2];
* outputs: ``w_j``, ``wd_j`` (ground displacement and its total time derivative under
  contact j, upward positive: deflection plus the deck's road profile), ``der_w_j``,
  ``der_wd_j`` (their rates), ``w_mid`` (deflection at L/2), ``q1..qN``, ``qd1..qdN``.

No output depends directly on an input: the outputs are computed at the end of each step
from the state and the inputs extrapolated to that time.
"""

from __future__ import annotations

import numpy as np

from ...physics.bridge import BRIDGE_PARAMS, Bridge, BridgeParams
from ...physics.bridge_step import BridgeStepper
from ...physics.road import road_from_spec
from .base import FmuModel, Variable, parameter


class BridgeModel(FmuModel):
    """The bridge as an FMU (see the module docstring)."""

    kind = "bridge"
    state_attrs = ("_eta",)
    feedthrough = False

    def __init__(self, structure: dict):
        self.n, self.nc = int(structure["n"]), int(structure["nc"])
        self.support, self.basis_name = structure["support"], structure["basis"]
        road = structure.get("road")
        self.road = road_from_spec(road) if road else None
        super().__init__(structure)
        self._eta = np.zeros((self.n, 2))
        self._stepper = None

    def declare(self, structure):
        st = structure.get("start", {})
        defaults = {"L": 1.0, "rho": 1.0, "EI": 1.0}
        for p in BRIDGE_PARAMS:
            yield parameter(p, st.get(p.name, defaults.get(p.name)))
        yield Variable("convective", "parameter", "Boolean", bool(st.get("convective", False)),
                       description="include v dw/dx in the ground velocity wd_j")
        nc, n = self.nc, self.n
        groups = (
            ("x", "position of contact {j} along the bridge [m]", "m", None),
            ("v", "speed of contact {j} [m/s]", "m/s", ("x", 1)),
            ("F", "force of contact {j} on the bridge, positive in compression (downward) "
                  "[N]", "N", None),
            ("der_F", "rate of F_{j} inside the step [N/s]", "N/s", ("F", 1)),
            ("der2_F", "second rate of F_{j} inside the step [N/s2]", "N/s2", ("F", 2)),
        )
        for prefix, desc, unit, of in groups:
            for j in range(1, nc + 1):
                yield Variable(f"{prefix}_{j}", "input", start=0.0, unit=unit,
                               description=desc.format(j=j),
                               derivative_of=(f"{of[0]}_{j}", of[1]) if of else None)
        road = " plus the road profile on the deck" if self.road is not None else ""
        outs = (
            ("w", f"ground displacement under contact {{j}}: bridge deflection (0 off the "
                  f"span){road}, upward positive [m]", "m"),
            ("wd", "total time derivative of w_{j} as the tire damper sees it (partial "
                   "dw/dt, plus v dw/dx if convective) [m/s]", "m/s"),
            ("der_w", "time derivative of w_{j} along the contact [m/s]", "m/s"),
            ("der_wd", "time derivative of wd_{j} along the contact [m/s2]", "m/s2"),
        )
        for prefix, desc, unit in outs:
            for j in range(1, nc + 1):
                yield Variable(f"{prefix}_{j}", "output", unit=unit,
                               description=desc.format(j=j))
        yield Variable("w_mid", "output", unit="m",
                       description="deflection at mid-span x = L/2, upward positive [m]")
        for i in range(1, n + 1):
            yield Variable(f"q{i}", "output", unit="m",
                           description=f"basis coordinate q{i} (w = phi(x) q) [m]")
        for i in range(1, n + 1):
            yield Variable(f"qd{i}", "output", unit="m/s", description=f"rate of q{i} [m/s]")

    def _setup(self):
        p = self.p
        bridge = Bridge(BridgeParams(L=p["L"], rho=p["rho"], EI=p["EI"], n=self.n,
                                     support=self.support, basis=self.basis_name,
                                     zeta=p["zeta"]))
        self._stepper = BridgeStepper(bridge, self.nc, bool(p["convective"]), self.road)

    def _init_state(self):
        self._eta = np.zeros((self.n, 2))

    def _step(self, h: float):
        st = self._stepper
        nc = self.nc
        u = self.u
        eta = st.step(self._eta, u, h)
        self._eta = eta
        self.u[:5 * nc] = st.advance(u, h)  # inputs not set again continue along their polynomial

    def _compute(self):
        o = self._stepper.outputs(self._eta, self.u)
        return np.concatenate((o["w"], o["wd"], o["der_w"], o["der_wd"], [o["w_mid"]],
                               o["q"], o["qd"]))
