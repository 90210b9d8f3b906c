"""An experiment turned into what every solver needs: physics objects, time span, output
grid, event times and initial state. Defined once so that the monolithic solver and the
co-simulation master run *the same* problem.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .physics.bridge import Bridge
from .physics.road import RoadProfile
from .physics.vehicle import LinearVehicle


@dataclass
class Impulse:
    """An impulse ``I0`` [N s] on contact index ``contact`` (0-based) at time ``t`` [s]."""

    t: float
    contact: int
    I0: float


@dataclass
class Scenario:
    """Everything a solver needs, derived from an :class:`~vbfmu.config.Experiment`.

    Attributes
    ----------
    vehicle : LinearVehicle
    bridge : Bridge or None
        ``None``: the vehicle runs on rigid ground.
    speed : float
        Vehicle speed v [m/s].
    x_ref0 : float
        Position of the vehicle reference point at t = 0 [m]; contact j is at
        ``x_ref0 + offset_j + v t``.
    t_start, t_end : float
        Time span [s].
    t_out : ndarray
        Output grid, from t_start to t_end inclusive, step ``output_dt`` (last step
        shortened so t_end is on the grid).
    impulse : Impulse or None
    events : list of float
        Times in (t_start, t_end) where the dynamics change: the impulse, a contact
        entering or leaving the span, a contact reaching a road breakpoint (a jump or
        kink of the profile). Solvers restart (or place a communication point) exactly
        there.
    u0, ud0 : ndarray, shape (nv,)
        Vehicle initial displacements [m or rad] and velocities.
    gravity, convective : bool
        Physics options.
    road : RoadProfile or None
        Profile under the contacts: on rigid ground, or on the bridge deck (added to the
        deflection). ``None`` means flat.
    """

    exp: object
    vehicle: LinearVehicle
    bridge: Bridge | None
    speed: float
    x_ref0: float
    t_start: float
    t_end: float
    t_out: np.ndarray
    impulse: Impulse | None
    events: list = field(default_factory=list)
    u0: np.ndarray = None
    ud0: np.ndarray = None
    gravity: bool = False
    convective: bool = False
    road: RoadProfile | None = None

    @property
    def name(self) -> str:
        return self.exp.name

    def contact_positions(self, t) -> np.ndarray:
        """Contact positions [m] at time(s) ``t``: shape (nc,) or (len(t), nc)."""
        from .physics.contact import ContactKinematics

        kin = ContactKinematics(self.x_ref0, tuple(self.vehicle.offsets), self.speed)
        return kin.positions(t)

    def contact_index(self, name: str) -> int:
        return [c.name for c in self.vehicle.contacts].index(name)


def _grid(t0: float, t1: float, dt: float) -> np.ndarray:
    n = int(np.floor((t1 - t0) / dt + 1e-9))
    t = t0 + dt * np.arange(n + 1)
    if t1 - t[-1] > 1e-9 * max(1.0, abs(t1)):
        t = np.append(t, t1)
    else:
        t[-1] = t1
    return t


def build_scenario(exp) -> Scenario:
    """Derive a :class:`Scenario` from a validated experiment.

    Raises
    ------
    ConfigError
        Time span empty, impulse outside it, or no end time where none can be derived.
    """
    src = exp.source
    vc = exp.vehicle
    vehicle = vc.build()
    bridge = Bridge(exp.bridge.params()) if exp.bridge is not None else None
    v = float(vc.speed)
    offs = vehicle.offsets
    omin = float(offs.min()) if offs.size else 0.0
    span = float(offs.max() - omin) if offs.size else 0.0
    x_ref0 = float(vc.x0) - omin  # x0 is the rear-most contact position

    t_start = float(exp.time.t_start)
    if exp.time.t_end is not None:
        t_end = float(exp.time.t_end)
    elif bridge is not None:
        t_end = (bridge.params.L - span - vc.x0) / v  # front contact reaches x = L
    else:
        raise ConfigError("t_end is required when there is no bridge", src, "time.t_end")
    if not t_end > t_start:
        raise ConfigError(f"time span is empty: t_end = {t_end:g} s <= t_start = {t_start:g} s",
                          src, "time.t_end")
    if exp.time.output_dt > t_end - t_start:
        raise ConfigError("output_dt is longer than the time span", src, "time.output_dt")

    impulse = None
    ic = exp.events.impulse
    if ic is not None:
        j = [c.name for c in vehicle.contacts].index(ic.contact)
        if ic.t is not None:
            t_imp = float(ic.t)
        elif ic.x is not None:
            t_imp = (float(ic.x) - (x_ref0 + offs[j])) / v
        elif bridge is not None:
            t_imp = (bridge.params.L / 2.0 - vc.x0 - span / 2.0) / v  # centre at mid-span
        else:
            raise ConfigError("impulse needs 't' or 'x' when there is no bridge", src,
                              "events.impulse")
        if not (t_start < t_imp < t_end):
            raise ConfigError(f"impulse time {t_imp:g} s lies outside the run "
                              f"({t_start:g} s, {t_end:g} s)", src, "events.impulse")
        impulse = Impulse(t_imp, j, float(ic.I0))

    events = set()
    if impulse is not None:
        events.add(impulse.t)
    if bridge is not None:
        L = bridge.params.L
        for o in offs:
            for xe in (0.0, L):  # contact enters / leaves the span
                te = (xe - x_ref0 - o) / v
                if t_start < te < t_end and not np.isclose(te, t_start) \
                        and not np.isclose(te, t_end):
                    events.add(float(te))
    road = exp.road.build() if exp.road is not None else None
    if road is not None:  # a contact reaching a kink or jump of the road profile
        for xb in road.breakpoints():
            for o in offs:
                te = (float(xb) - x_ref0 - o) / v
                if t_start < te < t_end and not np.isclose(te, t_start) \
                        and not np.isclose(te, t_end):
                    events.add(float(te))

    u0 = np.zeros(vehicle.nv)
    ud0 = np.zeros(vehicle.nv)
    for i, d in enumerate(vehicle.dofs):
        u0[i] = vc.initial.get(d, 0.0)
        ud0[i] = vc.initial.get(d + "_dot", 0.0)

    return Scenario(
        exp=exp, vehicle=vehicle, bridge=bridge, speed=v, x_ref0=x_ref0,
        t_start=t_start, t_end=t_end, t_out=_grid(t_start, t_end, exp.time.output_dt),
        impulse=impulse, events=sorted(events), u0=u0, ud0=ud0,
        gravity=exp.options.gravity, convective=exp.options.convective_terms,
        road=road,
    )
