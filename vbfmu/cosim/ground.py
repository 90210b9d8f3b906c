"""Grounds the master evaluates itself: a rigid road, and a road profile on a bridge deck.

Both follow the ground side of the FMU variable contract (docs/ARCHITECTURE.md): inputs
``x_j``, ``v_j``, ``F_j``, ``der_F_j``, ``der2_F_j``; outputs ``w_j``, ``wd_j``, ``der_w_j``,
``der_wd_j`` under each contact. A road profile ``r(x)`` seen by a contact moving at
constant speed v gives::

    w = r(x),   wd = der_w = v r'(x),   der_wd = v^2 r''(x).
"""

from __future__ import annotations

import numpy as np

from .slave import RealPort, SlaveBase


def _road_motion(road, x, v):
    """``(w, wd, der_w, der_wd)`` of a road profile under contacts at ``x`` [m]."""
    if road is None:
        z = np.zeros_like(x)
        return z, z, z, z
    r = np.asarray(road.elevation(x), dtype=float)
    rd = v * np.asarray(road.slope(x), dtype=float)
    rdd = v * v * np.asarray(road.curvature(x), dtype=float)
    return r, rd, rd, rdd


class RoadGround(SlaveBase):
    """A rigid road under the contacts (``road=None``: flat), as a slave.

    Parameters
    ----------
    road : RoadProfile or None
    nc : int
        Number of contacts.
    """

    can_get_set_state = True

    def __init__(self, road, nc: int, name: str = "road"):
        super().__init__()
        self.name = name
        self.road = road
        self.nc = nc
        J = range(1, nc + 1)
        self._in_names = [f"{p}_{j}" for p in ("x", "v", "F", "der_F", "der2_F") for j in J]
        self._out_names = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in J]
        self.variables = {**{n: "input" for n in self._in_names},
                          **{n: "output" for n in self._out_names}}
        self._x = np.zeros(nc)
        self._v = np.zeros(nc)
        self._register()

    def setup(self, t_start, start_values, t_stop=None):
        self.require(list(start_values))

    def exit_initialization(self):
        pass

    def setReal(self, names, values):
        for n, val in zip(names, values, strict=True):
            kind, j = n.rsplit("_", 1)
            if kind == "x":
                self._x[int(j) - 1] = val
            elif kind == "v":
                self._v[int(j) - 1] = val

    def getReal(self, names):
        w, wd, dw, dwd = _road_motion(self.road, self._x, self._v)
        table = {"w": w, "wd": wd, "der_w": dw, "der_wd": dwd}
        out = []
        for n in names:
            kind, j = n.rsplit("_", 1)
            if kind in table:
                out.append(table[kind][int(j) - 1])
            else:
                out.append({"x": self._x, "v": self._v}.get(kind, np.zeros(self.nc))
                           [int(j) - 1])
        return np.array(out, dtype=float)

    def doStep(self, t, h):
        self._x = self._x + self._v * h

    def getFMUstate(self):
        return (self._x.copy(), self._v.copy())

    def setFMUstate(self, state):
        self._x, self._v = state[0].copy(), state[1].copy()


class RoadOnDeck(SlaveBase):
    """A bridge slave with a road profile on its deck: the ground under contact j is the
    bridge deflection plus ``r(x_j)`` (and the rates likewise).

    Everything is delegated to ``bridge``; the ground outputs gain the road's motion at
    the contact positions, which this wrapper tracks from the ``x_j``, ``v_j`` inputs.
    """

    def __init__(self, bridge: SlaveBase, road, nc: int):
        super().__init__()
        self.inner = bridge
        self.name = bridge.name
        self.road = road
        self.nc = nc
        self.variables = bridge.variables
        self.can_get_set_state = bridge.can_get_set_state
        self._x = np.zeros(nc)
        self._v = np.zeros(nc)
        self._register()

    def setup(self, t_start, start_values, t_stop=None):
        self.inner.setup(t_start, start_values, t_stop)

    def exit_initialization(self):
        self.inner.exit_initialization()

    def _track(self, names, values):
        for n, val in zip(names, values, strict=True):
            kind, _, j = n.rpartition("_")
            if kind == "x":
                self._x[int(j) - 1] = val
            elif kind == "v":
                self._v[int(j) - 1] = val

    def setReal(self, names, values):
        self.inner.setReal(names, values)
        self._track(names, values)

    def _add_road(self, names, vals):
        w, wd, dw, dwd = _road_motion(self.road, self._x, self._v)
        table = {"w": w, "wd": wd, "der_w": dw, "der_wd": dwd}
        for i, n in enumerate(names):
            kind, _, j = n.rpartition("_")
            if kind in table and j.isdigit():
                vals[i] += table[kind][int(j) - 1]
        return vals

    def getReal(self, names):
        return self._add_road(names, np.array(self.inner.getReal(names), dtype=float))

    def doStep(self, t, h):
        self.inner.doStep(t, h)
        self._x = self._x + self._v * h

    def getFMUstate(self):
        return (self.inner.getFMUstate(), self._x.copy(), self._v.copy())

    def setFMUstate(self, state):
        self.inner.setFMUstate(state[0])
        self._x, self._v = state[1].copy(), state[2].copy()

    def freeFMUstate(self, state):
        self.inner.freeFMUstate(state[0])

    def real_port(self, names):
        return _DeckPort(self, list(names))

    def _close(self):
        self.inner.close()


class _DeckPort(RealPort):
    def __init__(self, deck: RoadOnDeck, names):
        self.slave = deck
        self.names = names
        self.inner = deck.inner.real_port(names)
        self.buffer = self.inner.buffer

    def get(self):
        self.inner.get()
        self.slave._add_road(self.names, self.buffer)
        return self.buffer

    def send(self):
        self.inner.send()
        self.slave._track(self.names, self.buffer)
