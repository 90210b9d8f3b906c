"""The FMU of a rigid road with a profile r(x) under the contacts (the ground side of the
contact interface, in place of the bridge).

Structure (fixed by the build): number of contacts ``nc`` and the profile ``road``
(:meth:`vbfmu.physics.road.RoadProfile.spec`: flat, sine, step, ramp, tabulated data or
ISO 8608 class + seed, regenerated identically inside the FMU). A contact at ``x_j``
moving at ``v_j`` sees :meth:`~vbfmu.physics.road.RoadProfile.motion`::

    w_j = r(x_j),   wd_j = der_w_j = v_j r'(x_j),   der_wd_j = v_j^2 r''(x_j)

The outputs depend directly on the inputs ``x_j`` and ``v_j``; inputs that are not set
again continue along ``x_j + v_j h`` over a step. The forces ``F_j`` (and their rates) are
accepted and ignored: a rigid road does not move.
"""

from __future__ import annotations

import numpy as np

from ...physics.road import road_from_spec
from .base import FmuModel, Variable


class RoadModel(FmuModel):
    """The rigid road as an FMU (see the module docstring)."""

    kind = "road"
    feedthrough = True

    def __init__(self, structure: dict):
        self.nc = int(structure["nc"])
        self.road = road_from_spec(structure.get("road"))
        super().__init__(structure)

    def declare(self, structure):
        nc = self.nc
        groups = (
            ("x", "position of contact {j} along the road [m]", "m", None),
            ("v", "speed of contact {j} [m/s]", "m/s", ("x", 1)),
            ("F", "force of contact {j} on the road (ignored: the road is rigid) [N]", "N",
             None),
            ("der_F", "rate of F_{j} (ignored) [N/s]", "N/s", ("F", 1)),
            ("der2_F", "second rate of F_{j} (ignored) [N/s2]", "N/s2", ("F", 2)),
        )
        for prefix, desc, unit, of in groups:
            for j in range(1, nc + 1):
                yield Variable(f"{prefix}_{j}", "input", start=0.0, unit=unit,
                               description=desc.format(j=j),
                               derivative_of=(f"{of[0]}_{j}", of[1]) if of else None)
        outs = (
            ("w", "road elevation r(x_{j}) under contact {j}, upward positive [m]", "m",
             ("x",)),
            ("wd", "ground velocity v_{j} r'(x_{j}) under contact {j} [m/s]", "m/s",
             ("x", "v")),
            ("der_w", "rate of w_{j}: v_{j} r'(x_{j}) [m/s]", "m/s", ("x", "v")),
            ("der_wd", "rate of wd_{j}: v_{j}^2 r''(x_{j}) [m/s2]", "m/s2", ("x", "v")),
        )
        for prefix, desc, unit, deps in outs:
            for j in range(1, nc + 1):
                yield Variable(f"{prefix}_{j}", "output", unit=unit,
                               description=desc.format(j=j),
                               depends_on=tuple(f"{d}_{j}" for d in deps))

    def _setup(self):
        pass

    def _init_state(self):
        pass

    def _step(self, h: float):
        nc = self.nc
        self.u[:nc] = self.u[:nc] + self.u[nc:2 * nc] * h

    def _compute(self):
        nc = self.nc
        w, wd, wdd = self.road.motion(self.u[:nc], self.u[nc:2 * nc], order=2)
        return np.concatenate((w, wd, wd, wdd)).astype(float)
