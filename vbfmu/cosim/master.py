"""The co-simulation master: communication grid, events, initialization, the step loop,
stability watch, progress and interruption.

Communication points lie on the drift-free grid ``t_k = t0 + k h`` (computed, never
accumulated) and exactly on every event time: the impulse, a contact entering or leaving
the span, a contact reaching a road breakpoint, and the end time. A grid point closer
than ``1e-6 h`` to an event moves onto the event rather than leaving a sliver of a step;
output times not on the grid become extra communication points (without any reset).

At an event the input histories restart (:meth:`Coupling.reset`): a polynomial through
samples on both sides of a jump is wrong. The impulse is written to the vehicle's
``impulse_j`` input at ``t_imp``; it acts at the start of the next step, so the vehicle's
outputs at ``t_imp`` are pre-impulse and are not used to extrapolate across it.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time as _time

import numpy as np

from ..errors import ConfigError, CouplingError, FmuCallError, UnstableStepError
from .algorithms import make_algorithm
from .coupling import Coupling
from .settings import MasterSettings

# kinds of communication point (bit flags)
RESET = 1      # restart the input histories here
IMPULSE = 2    # deliver the impulse at the start of the step from here
STOP = 4       # the run cannot go past this point (a contact leaves the ground)

#: grid points closer than this fraction of h to an event are moved onto it
MERGE = 1e-6


def communication_points(t0: float, t_end: float, h: float, events=(), outputs=(),
                         stops=()):
    """Communication points of a run.

    Parameters
    ----------
    t0, t_end : float
        Time span [s].
    h : float
        Communication step [s].
    events : sequence of (float, int)
        ``(time, kind)`` with kind a combination of :data:`RESET` and :data:`IMPULSE`.
    outputs : sequence of float
        Output times [s], each mapped onto a communication point.
    stops : sequence of float
        Times the run must stop at (:data:`STOP`).

    Returns
    -------
    tc : ndarray
        Communication points, strictly increasing, ``tc[0] = t0``, ``tc[-1] <= t_end``.
    kinds : ndarray of int
        Kind flags per point.
    record : dict[int, list[int]]
        Point index -> indices of the output times sampled there.
    """
    if not (h > 0 and math.isfinite(h)):
        raise ValueError(f"communication step must be > 0, got {h}")
    eps = MERGE * h
    n = int(math.floor((t_end - t0) / h + MERGE))
    grid = t0 + h * np.arange(n + 1)
    # candidates: (time, priority, kind, output index); priority: 0 fixed ends, 1 event,
    # 2 grid, 3 output
    cand = [(float(t), 2, 0, -1) for t in grid[1:]]
    cand.append((float(t0), 0, 0, -1))
    cand.append((float(t_end), 0, 0, -1))
    for t, kind in events:
        if t0 + eps < t < t_end - eps:
            cand.append((float(t), 1, int(kind), -1))
    for t in stops:
        if t0 < t < t_end:
            cand.append((float(t), 1, STOP, -1))
    for j, t in enumerate(outputs):
        cand.append((float(t), 3, 0, j))
    cand.sort(key=lambda c: (c[0], c[1]))
    tc, kinds, record = [], [], {}
    cluster = []

    def flush():
        best = min(cluster, key=lambda c: c[1])
        i = len(tc)
        tc.append(best[0])
        kinds.append(int(np.bitwise_or.reduce([c[2] for c in cluster])))
        outs = [c[3] for c in cluster if c[3] >= 0]
        if outs:
            record[i] = outs

    for c in cand:
        if cluster and c[0] - cluster[0][0] > eps:
            flush()
            cluster = []
        cluster.append(c)
    flush()
    tc = np.array(tc)
    keep = tc <= t_end + eps
    return tc[keep], np.array(kinds, dtype=int)[keep], record


def ground_leave_times(scenario) -> list[tuple[float, int, float]]:
    """Times a contact leaves the ground: ``(t, contact index, x)``.

    The ground is the bridge span [0, L] and whatever the road covers: a road profile
    may declare a finite ``extent = (x_min, x_max)`` [m]; without one, or with a bridge
    and no road, the ground off the span is rigid and unbounded (docs/ARCHITECTURE.md).
    """
    road = scenario.road
    extent = getattr(road, "extent", None) if road is not None else None
    if extent is None:
        return []
    lo, hi = (float(e) for e in extent)
    spans = [(lo, hi)]
    if scenario.bridge is not None:
        spans.append((0.0, float(scenario.bridge.params.L)))
    spans.sort()
    merged = [list(spans[0])]
    for a, b in spans[1:]:
        if a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    out = []
    v = scenario.speed
    for j, off in enumerate(scenario.vehicle.offsets):
        x0 = scenario.x_ref0 + off + v * scenario.t_start
        for a, b in merged:
            if a <= x0 <= b:
                tl = scenario.t_start + (b - x0) / v
                if tl < scenario.t_end:
                    out.append((tl, j, b))
                break
        else:
            out.append((scenario.t_start, j, x0))
    return sorted(out)


class EnergyMonitor:
    """Mechanical energy of the coupled system from the units' outputs, sampled every
    ``window`` steps, and the rules that call a run unstable.

    ``E = 1/2 u'.M_v.u' + 1/2 u.K_v.u + sum_j 1/2 k_j (u_dj - w_j)^2
    + 1/2 q'.M_b.q' + 1/2 q.K_b.q``. A passive system only gains energy from its
    excitation, which is bounded or at most polynomial in time. Unstable coupling grows
    it exponentially. Rules (checked at every sample since the last event):

    * non-finite outputs or energy;
    * a monotone rise by more than 1e3 over the last 8 samples;
    * a rise above 1e6 times the largest energy before the last 64 samples.
    """

    def __init__(self, scenario, coupling: Coupling, window: int = 32):
        veh = scenario.vehicle
        self.window = window
        self.c = coupling
        self.Mv, self.Kv = veh.M, veh.K
        self.S, self.k = veh.contact_selector(), veh.k_tire
        br = scenario.bridge
        self.Mb = br.M if br is not None else None
        self.Kb = br.K if br is not None else None
        self.reset()

    def reset(self):
        self.samples: list[float] = []

    def energy(self) -> float:
        c = self.c
        u, ud = c.vehicle_states()
        q, qd = c.ground_states()
        w = c.go[:c.nc]
        E = 0.0
        if u.size:
            E += 0.5 * (ud @ self.Mv @ ud + u @ self.Kv @ u)
            E += 0.5 * float(np.sum(self.k * (self.S @ u - w) ** 2))
        if self.Mb is not None and q.size:
            E += 0.5 * (qd @ self.Mb @ qd + q @ self.Kb @ q)
        return float(E)

    def check(self) -> str | None:
        """Sample the energy; a reason string if the run looks unstable, else None."""
        c = self.c
        E = self.energy()
        if not (math.isfinite(E) and np.all(np.isfinite(c.co)) and np.all(np.isfinite(c.go))
                and np.all(np.isfinite(c.vstate)) and np.all(np.isfinite(c.gstate))):
            return "outputs became non-finite (NaN or inf)"
        s = self.samples
        s.append(E)
        if len(s) > 9:
            last = s[-9:]
            if last[0] > 0 and all(b > a for a, b in zip(last[:-1], last[1:], strict=True)) \
                    and last[-1] > 1e3 * last[0]:
                return (f"energy rose monotonically by x{last[-1] / last[0]:.3g} "
                        f"in {8 * self.window} steps")
        if len(s) > 65:
            before = max(s[:-64])
            if before > 0 and E > 1e6 * before:
                return f"energy grew x{E / before:.3g} in {64 * self.window} steps"
        if len(s) > 1000:
            del s[:-200]
        return None


class _Interrupt:
    """SIGINT sets a flag the loop polls (so Ctrl-C never lands inside an FMU call)."""

    def __init__(self):
        self.requested = False
        self._old = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            try:
                self._old = signal.signal(signal.SIGINT, self._handler)
            except (ValueError, OSError):
                self._old = None
        return self

    def _handler(self, signum, frame):
        if self.requested:  # second Ctrl-C: give up at once
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


def _progress_bar(enabled, total):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=round(total, 6), unit="s", desc="cosim", file=sys.stderr,
                mininterval=0.25, leave=False,
                bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]")


class Master:
    """Runs one co-simulation of a vehicle unit and a ground unit.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
    vehicle, ground : SlaveBase
        Instantiated slaves (the caller owns and closes them).
    vehicle_start, ground_start : dict
        Start values (parameters, initial states) by variable name.
    settings : MasterSettings
    progress : bool or None
        Progress bar on stderr; None: only when stderr is a terminal.
    """

    def __init__(self, scenario, vehicle, ground, vehicle_start: dict, ground_start: dict,
                 settings: MasterSettings, progress=None):
        self.sc = scenario
        self.settings = s = settings
        self.vehicle, self.ground = vehicle, ground
        self.vehicle_start, self.ground_start = vehicle_start, ground_start
        n = scenario.bridge.n if scenario.bridge is not None else 0
        self.coupling = Coupling(vehicle, ground, scenario.vehicle.dofs,
                                 scenario.vehicle.nc, n, s.extrapolation, s.use_rates)
        opts = {}
        if s.algorithm == "iterative":
            opts = {"max_iter": s.iterations, "tol": s.iteration_tol}
        self.algorithm = make_algorithm(s.algorithm, self.coupling, **opts)
        self.progress = progress
        self._build_points()
        window = int(min(32, max(1, (len(self.tc) - 1) // 256)))
        self.monitor = EnergyMonitor(scenario, self.coupling, window)

    # -- set-up --------------------------------------------------------------------------
    def _build_points(self):
        sc, h = self.sc, self.settings.step
        if h > sc.t_end - sc.t_start:
            raise ConfigError(f"communication step {h:g} s is longer than the run "
                              f"({sc.t_end - sc.t_start:g} s)",
                              sc.source, "master.step")
        events = [(float(t), RESET) for t in sc.events]
        imp = sc.impulse
        self.impulse_vec = None
        if imp is not None:
            events.append((float(imp.t), RESET | IMPULSE))
            self.impulse_vec = np.zeros(sc.vehicle.nc)
            self.impulse_vec[imp.contact] = imp.I0
        road = sc.road
        if road is not None:
            bps = np.asarray(road.breakpoints(), dtype=float)
            for xb in bps:
                for off in sc.vehicle.offsets:
                    tb = (xb - sc.x_ref0 - off) / sc.speed
                    if sc.t_start < tb < sc.t_end:
                        events.append((float(tb), RESET))
        self.leaves = ground_leave_times(sc)
        stops = [t for t, _, _ in self.leaves]
        self.tc, self.kinds, self.record = communication_points(
            sc.t_start, sc.t_end, h, events, sc.t_out, stops)
        if self.leaves and self.leaves[0][0] <= sc.t_start:
            _, j, x = self.leaves[0]
            raise CouplingError(f"contact {sc.vehicle.contacts[j].name!r} starts at "
                                f"x = {x:g} m, off every ground (no bridge or road there)")

    def _initialize(self):
        """Start values, initialization mode and consistent coupled outputs at t0."""
        c, sc = self.coupling, self.sc
        self.vehicle.setup(sc.t_start, self.vehicle_start, sc.t_end)
        self.ground.setup(sc.t_start, self.ground_start, sc.t_end)
        t0 = sc.t_start
        c.sync_positions()  # x, v do not depend on inputs
        for _ in range(2):  # ground needs positions, vehicle the ground, ground the force
            c.send_ground_static()
            c.gring.read(t0, replace=True)
            c.send_static()
            c.vring.read(t0, replace=True)
        self.vehicle.exit_initialization()
        self.ground.exit_initialization()
        c.sync_positions()
        for _ in range(2):
            c.send_ground_static()
            c.gring.read(t0, replace=True)
            c.send_static()
            c.vring.read(t0, replace=True)
        c.read_states()
        c.reset(t0)

    # -- the run ---------------------------------------------------------------------------
    def run(self):
        """Run to the end (or the first fault) and return a SimulationResult.

        Raises
        ------
        UnstableStepError
            The coupling diverged (nothing is returned as a result).
        FmuCallError
            A fault before the first step (loading, start values, initialization).
        """
        sc, c, algo = self.sc, self.coupling, self.algorithm
        t_out = np.asarray(sc.t_out, dtype=float)
        nt = t_out.size
        nv, n = c.nv, c.n
        U = np.full((nt, 2 * nv), np.nan)
        Q = np.full((nt, 2 * n), np.nan)
        filled = -1
        wall0 = _time.perf_counter()
        self._initialize()

        def record(i):
            nonlocal filled
            outs = self.record.get(i)
            if outs:
                c.read_states()
                c.sync_positions()
                for j in outs:
                    U[j] = c.vstate
                    Q[j] = c.gstate
                filled = max(filled, outs[-1])

        record(0)
        tc, kinds = self.tc.tolist(), self.kinds.tolist()
        npts = len(tc)
        rec = self.record
        step = algo._step_impl
        regular = self._regular()
        links = (c.to_vehicle, c.to_ground)
        is_regular = False
        status, message = "success", "co-simulation finished"
        bar = _progress_bar(self.progress, sc.t_end - sc.t_start)
        shown = sc.t_start
        window = self.monitor.window
        zero_imp = np.zeros(c.nc)
        i = 0
        t = tc[0]
        try:
            with _Interrupt() as intr:
                for i in range(npts - 1):
                    t = tc[i]
                    kind = kinds[i]
                    if regular[i] is not is_regular:
                        is_regular = regular[i]
                        for lk in links:
                            lk.regular = is_regular
                    imp = None
                    if kind:
                        if kind & STOP:
                            _, j, x = next(lv for lv in self.leaves if lv[0] >= t - 1e-12)
                            raise CouplingError(
                                f"contact {sc.vehicle.contacts[j].name!r} leaves the ground "
                                f"at x = {x:g} m (t = {t:.6g} s): there is no bridge or road "
                                "beyond it")
                        if kind & IMPULSE:
                            imp = self.impulse_vec
                        c.sync_positions()
                        c.reset(t, vehicle_valid=imp is None)
                        self.monitor.reset()
                    step(t, tc[i + 1], imp)
                    if imp is not None:
                        c.impulse.set(zero_imp)
                    if i + 1 in rec:
                        record(i + 1)
                    if (i + 1) % window == 0:
                        if i + 1 not in rec:
                            c.read_states()
                        why = self.monitor.check()
                        if why is not None:
                            raise UnstableStepError(self._unstable(why, tc[i + 1]))
                        if bar is not None:
                            bar.update(round(tc[i + 1] - shown, 9))
                            shown = tc[i + 1]
                    if intr.requested:
                        raise KeyboardInterrupt
                else:
                    i = npts - 1
            c.read_states()
            why = self.monitor.check() if npts > 1 else None
            if why is not None:
                raise UnstableStepError(self._unstable(why, tc[-1]))
            if tc[-1] < sc.t_end - MERGE * self.settings.step:
                status, message = "partial", "stopped before the end time"
        except KeyboardInterrupt:
            status = "partial"
            message = f"interrupted by the user at t = {tc[i]:.6g} s"
        except FmuCallError as exc:
            if not (np.all(np.isfinite(c.co)) and np.all(np.isfinite(c.go))):
                raise UnstableStepError(self._unstable(
                    f"outputs became non-finite ({exc})", tc[i])) from None
            status = "partial"
            message = f"stopped at t = {tc[i]:.6g} s: {exc}"
        except CouplingError as exc:
            if isinstance(exc, UnstableStepError):
                raise
            status = "partial"
            message = str(exc)
        finally:
            if bar is not None:
                bar.close()
        wall = _time.perf_counter() - wall0
        keep = nt if status == "success" else filled + 1
        return self._result(t_out[:keep], U[:keep], Q[:keep], status, message, wall, i)

    def _regular(self) -> list[bool]:
        """Per step i: the points i-2 .. i+1 are spaced by h (to 1e-9 h)."""
        tc, h = self.tc, self.settings.step
        d = np.abs(np.diff(tc) - h) <= 1e-9 * h  # d[i]: step i from tc[i] to tc[i+1]
        ok = d.copy()
        ok[1:] &= d[:-1]
        ok[2:] &= d[:-2]
        ok[:2] = False
        return [bool(x) for x in ok]

    def _unstable(self, why: str, t: float) -> str:
        s = self.settings
        return (f"co-simulation unstable at t = {t:.6g} s: {why} (algorithm {s.algorithm}, "
                f"h = {s.step:g} s, extrapolation order {s.extrapolation}); nothing was "
                f"written. Try a smaller master.step (e.g. {s.step / 4:g} s), the "
                "'iterative' algorithm, or a lower master.extrapolation")

    def _result(self, t, U, Q, status, message, wall, steps_done):
        from ..channels import make_channels
        from ..results import SimulationResult

        c = self.coupling
        nv, n = c.nv, c.n
        sc = self.sc
        q = Q[:, :n] if n else None
        qd = Q[:, n:] if n else None
        channels = make_channels(sc, t, q, qd, U[:, :nv], U[:, nv:])
        s = self.settings
        counters = {"steps": int(steps_done), "communication_points": int(len(self.tc)),
                    "events": int(np.count_nonzero(self.kinds & (RESET | IMPULSE))),
                    **self.algorithm.counts()}
        info = {
            "algorithm": s.algorithm,
            "step": s.step,
            "extrapolation": s.extrapolation,
            "use_rates": s.use_rates,
            "iterations": s.iterations if s.algorithm == "iterative" else None,
            "wall_time_s": wall,
            "units": {"vehicle": self.vehicle.name, "ground": self.ground.name},
            "events": [float(e) for e in sc.events],
        }
        if status == "partial":
            info["partial"] = True
        return SimulationResult(t, channels, solver="cosim", status=status, message=message,
                                counters=counters, info=info)
