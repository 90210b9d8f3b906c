"""FMU of a rigid road with a profile r(x) under the contacts (the ground side of the
contact interface, in place of the bridge).

Structure (fixed by the build, from ``vbfmu_structure.json``): number of contacts ``nc``
and the profile ``road`` (:meth:`vbfmu.physics.road.RoadProfile.spec`: flat, sine, step,
ramp, tabulated data or ISO 8608 class + seed, regenerated identically inside the FMU).

A contact at ``x_j`` moving at ``v_j`` sees::

    w_j = r(x_j),   wd_j = der_w_j = v_j r'(x_j),   der_wd_j = v_j^2 r''(x_j)

The outputs depend directly on the inputs ``x_j`` and ``v_j`` (declared in ModelStructure);
inputs that are not set again continue along ``x_j + v_j h`` over a step, so the outputs
after doStep are those at the end of the step. The forces ``F_j`` (and their rates) are
accepted and ignored: a rigid road does not move.
"""

from __future__ import annotations

import numpy as np

from models.vbfmu_slave import VbfmuSlave
from vbfmu.physics.road import road_from_spec


class VbfmuRoad(VbfmuSlave):
    """The rigid road as an FMI 2.0 co-simulation FMU (see module docstring).

    Variables (contact index j = 1..nc)

    * inputs: ``x_j`` [m], ``v_j`` [m/s], ``F_j`` [N], ``der_F_j`` [N/s],
      ``der2_F_j`` [N/s2] (forces ignored);
    * outputs: ``w_j`` [m], ``wd_j`` [m/s], ``der_w_j`` [m/s], ``der_wd_j`` [m/s2].
    """

    state_attrs = ()
    feedthrough = True

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        s = self.structure
        self.nc = nc = int(s["nc"])
        self.road = road_from_spec(s.get("road"))
        groups = (
            ("x", "position of contact {j} along the road [m]", "m"),
            ("v", "speed of contact {j} [m/s]", "m/s"),
            ("F", "force of contact {j} on the road (ignored: the road is rigid) [N]", "N"),
            ("der_F", "rate of F_{j} (ignored) [N/s]", "N/s"),
            ("der2_F", "second rate of F_{j} (ignored) [N/s2]", "N/s2"),
        )
        for prefix, desc, unit in groups:
            for j in range(1, nc + 1):
                self._input(f"{prefix}_{j}", desc.format(j=j), unit)
        for j in range(1, nc + 1):
            self._output(f"w_{j}", f"road elevation r(x_{j}) under contact {j}, upward "
                         "positive [m]", "m", depends_on=(f"x_{j}",))
        for j in range(1, nc + 1):
            self._output(f"wd_{j}", f"ground velocity v_{j} r'(x_{j}) under contact {j} [m/s]",
                         "m/s", depends_on=(f"x_{j}", f"v_{j}"))
        for j in range(1, nc + 1):
            self._output(f"der_w_{j}", f"rate of w_{j}: v_{j} r'(x_{j}) [m/s]", "m/s",
                         depends_on=(f"x_{j}", f"v_{j}"))
        for j in range(1, nc + 1):
            self._output(f"der_wd_{j}", f"rate of wd_{j}: v_{j}^2 r''(x_{j}) [m/s2]", "m/s2",
                         depends_on=(f"x_{j}", f"v_{j}"))

    def _setup(self):
        pass

    def _init_state(self):
        pass

    def _step(self, h: float):
        nc = self.nc
        # inputs not set again continue along their straight line
        self._in[:nc] = self._in[:nc] + self._in[nc:2 * nc] * h

    def _compute_outputs(self):
        nc = self.nc
        x, v = self._in[:nc], self._in[nc:2 * nc]
        r = np.asarray(self.road.elevation(x), dtype=float)
        rd = v * np.asarray(self.road.slope(x), dtype=float)
        rdd = v * v * np.asarray(self.road.curvature(x), dtype=float)
        out = self._out
        for j in range(nc):
            out[f"w_{j + 1}"] = float(r[j])
            out[f"wd_{j + 1}"] = float(rd[j])
            out[f"der_w_{j + 1}"] = float(rd[j])
            out[f"der_wd_{j + 1}"] = float(rdd[j])
