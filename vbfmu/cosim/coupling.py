"""The two units of a vehicle-ground co-simulation and the signals between them.

The contact interface (docs/ARCHITECTURE.md) fixes what flows:

* ground -> vehicle: ``w_j``, ``wd_j`` with their rates ``der_w_j``, ``der_wd_j``
  (and second rates ``der2_w_j``, ``der2_wd_j`` when extrapolating to order 2);
* vehicle -> ground: ``x_j``, ``v_j`` (exact: the contact moves at constant speed) and
  ``F_j`` with its rate ``der_F_j`` (and ``der2_F_j``).

:class:`Coupling` owns one fast port per direction and unit, the latest outputs of both
units, and one :class:`~vbfmu.cosim.extrapolation.SignalHistory` per direction. Layouts of
the output vectors (``nc`` contacts, ``nv`` vehicle DOFs, ``n`` bridge coordinates)::

    vehicle: [x (nc), v (nc), F (nc), der_F (nc), u (nv), u_dot (nv)]
    ground:  [w (nc), wd (nc), der_w (nc), der_wd (nc), q (n), qd (n)]
"""

from __future__ import annotations

import numpy as np

from .extrapolation import SignalHistory
from .slave import SlaveBase


class Coupling:
    """Ports, latest outputs and input histories of a vehicle and a ground slave.

    Parameters
    ----------
    vehicle, ground : SlaveBase
    dofs : sequence of str
        Vehicle DOF names.
    nc : int
        Number of contacts.
    n : int
        Number of bridge coordinates the ground outputs (0 for a rigid road).
    order : int
        Extrapolation order (0, 1, 2).
    use_rates : bool
        Use the rates the FMUs output (True) or finite differences of past outputs.
    """

    def __init__(self, vehicle: SlaveBase, ground: SlaveBase, dofs, nc: int, n: int,
                 order: int = 1, use_rates: bool = True):
        self.vehicle, self.ground = vehicle, ground
        self.nc, self.n, self.nv = nc, n, len(dofs)
        self.order = order
        J = range(1, nc + 1)

        def names(prefixes):
            return [f"{p}_{j}" for p in prefixes for j in J]

        vin = names(("w", "wd"))
        if order >= 1:
            vin += names(("der_w", "der_wd"))
        if order >= 2:
            vin += names(("der2_w", "der2_wd"))
        gin = names(("x", "v", "F"))
        if order >= 1:
            gin += names(("der_F",))
        if order >= 2:
            gin += names(("der2_F",))
        for unit, needed in ((vehicle, vin), (ground, gin)):
            missing = [x for x in needed if not unit.has(x)]
            if missing and order == 2 and all(m.startswith("der2_") for m in missing):
                from ..errors import FmuCallError

                raise FmuCallError(unit.name, "variable lookup",
                                   "no second-rate inputs (der2_*): extrapolation order 2 "
                                   "needs them; use master.extrapolation <= 1")
        self.veh_in = vehicle.real_port(vin)
        self.veh_out = vehicle.real_port(
            names(("x", "v", "F", "der_F")) + list(dofs) + [f"{d}_dot" for d in dofs])
        self.gnd_in = ground.real_port(gin)
        self.gnd_out = ground.real_port(
            names(("w", "wd", "der_w", "der_wd")) + [f"q{i}" for i in range(1, n + 1)]
            + [f"qd{i}" for i in range(1, n + 1)])
        self.impulse = vehicle.real_port(names(("impulse",))) if vehicle.has("impulse_1") \
            else None
        # histories: ground -> vehicle (w, wd) and vehicle -> ground (F)
        self.hist_g = SignalHistory(2 * nc, order, use_rates)
        self.hist_f = SignalHistory(nc, order, use_rates)
        self.co = np.zeros(4 * nc + 2 * self.nv)  # latest vehicle outputs
        self.go = np.zeros(4 * nc + 2 * n)  # latest ground outputs
        self.nvin = len(vin)

    # -- reading ------------------------------------------------------------------------
    def read_vehicle(self) -> np.ndarray:
        self.co = self.veh_out.get().copy()
        return self.co

    def read_ground(self) -> np.ndarray:
        self.go = self.gnd_out.get().copy()
        return self.go

    def push_vehicle(self, t: float, replace: bool = False) -> None:
        nc, co = self.nc, self.co
        (self.hist_f.replace_newest if replace else self.hist_f.push)(
            t, co[2 * nc:3 * nc], co[3 * nc:4 * nc])

    def push_ground(self, t: float, replace: bool = False) -> None:
        nc, go = self.nc, self.go
        (self.hist_g.replace_newest if replace else self.hist_g.push)(
            t, go[:2 * nc], go[2 * nc:4 * nc])

    # -- writing ------------------------------------------------------------------------
    def send_vehicle(self, tk: float) -> None:
        """Vehicle inputs for the step from ``tk``: the ground's motion polynomial."""
        v, r, c = self.hist_g.poly(tk)
        b, m = self.veh_in.buffer, 2 * self.nc
        b[:m] = v
        if self.order >= 1:
            b[m:2 * m] = r
        if self.order >= 2:
            b[2 * m:] = c
        self.veh_in.send()

    def send_ground(self, tk: float, co_k: np.ndarray) -> None:
        """Ground inputs for the step from ``tk``: positions and speeds at ``tk`` (from the
        vehicle outputs ``co_k`` at ``tk``) and the contact-force polynomial."""
        nc = self.nc
        v, r, c = self.hist_f.poly(tk)
        b = self.gnd_in.buffer
        b[:2 * nc] = co_k[:2 * nc]
        b[2 * nc:3 * nc] = v
        if self.order >= 1:
            b[3 * nc:4 * nc] = r
        if self.order >= 2:
            b[4 * nc:] = c
        self.gnd_in.send()

    def send_static(self) -> None:
        """Zero-rate inputs from the latest outputs (initialization)."""
        nc = self.nc
        b = self.veh_in.buffer
        b[:] = 0.0
        b[:2 * nc] = self.go[:2 * nc]
        if self.order >= 1:
            b[2 * nc:4 * nc] = self.go[2 * nc:4 * nc]
        self.veh_in.send()

    def send_ground_static(self) -> None:
        nc = self.nc
        b = self.gnd_in.buffer
        b[:] = 0.0
        b[:3 * nc] = self.co[:3 * nc]
        if self.order >= 1:
            b[3 * nc:4 * nc] = self.co[3 * nc:4 * nc]
        self.gnd_in.send()

    def reset(self, t: float, vehicle_valid: bool = True) -> None:
        """Forget the histories at an event at ``t`` and restart them from the present
        outputs (the vehicle's only if they stay valid after the event)."""
        self.hist_g.reset()
        self.hist_f.reset()
        self.push_ground(t)
        if vehicle_valid:
            self.push_vehicle(t)

    # -- views ---------------------------------------------------------------------------
    def vehicle_states(self, co=None):
        co = self.co if co is None else co
        o, nv = 4 * self.nc, self.nv
        return co[o:o + nv], co[o + nv:o + 2 * nv]

    def ground_states(self, go=None):
        go = self.go if go is None else go
        o, n = 4 * self.nc, self.n
        return go[o:o + n], go[o + n:o + 2 * n]
