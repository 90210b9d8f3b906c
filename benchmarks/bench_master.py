"""Benchmark of the co-simulation master.

1. Master overhead per macro step: the master driving two *null* slaves (ports return a
   fixed buffer, doStep does nothing), so everything measured is the master's own work:
   extrapolation, port buffers, bookkeeping, recording, stability watch. Target < 15 us.
2. The seed case (experiments/seed_bridge.yaml, h = 1 ms, ~22,000 steps) end to end with
   the real FMUs (FMUs already built; instantiation, initialization, run and result
   channels included), and the split into time inside FMU calls (every fmi2DoStep,
   fmi2GetReal, fmi2SetReal timed) and the master's share. Target < 3 s.
3. Ratio to the monolithic solver at equal accuracy: the monolithic tolerance whose error
   (against a tight reference, max over y1, y2, w_mid of |error| / peak) just matches the
   co-simulation's, and the ratio of the wall times.

Run: ``.venv/bin/python benchmarks/bench_master.py [--quick]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _timing import machine_load

from vbfmu.config import load_experiment
from vbfmu.cosim import MasterSettings, run_cosim
from vbfmu.cosim.master import Master
from vbfmu.cosim.slave import RealPort, SlaveBase
from vbfmu.monolithic import solve_monolithic
from vbfmu.scenario import build_scenario

SEED = "experiments/seed_bridge.yaml"
KEYS = ("vehicle.y1", "vehicle.y2", "bridge.w_mid")


class _NullPort(RealPort):
    def get(self):
        return self.buffer

    def send(self):
        pass

    def into(self, row):
        row[:] = self.buffer

        def read():   # an FMU port writes the row itself: nothing left for the master
            pass
        return read


class NullSlave(SlaveBase):
    """A slave that costs nothing: every variable is a constant (outputs 1e-3)."""

    can_get_set_state = True

    def __init__(self, names, name):
        super().__init__()
        self.name = name
        self.variables = {n: "output" for n in names}
        self._register()

    def real_port(self, names):
        p = _NullPort(self, list(names))
        p.buffer[:] = 1e-3
        return p

    def setup(self, t_start, start_values, t_stop=None):
        pass

    def exit_initialization(self):
        pass

    def doStep(self, t, h):
        pass

    def getFMUstate(self):
        return None

    def setFMUstate(self, state):
        pass


def null_units(sc):
    nc, n = sc.vehicle.nc, sc.bridge.n
    J = range(1, nc + 1)
    veh = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd", "der2_w", "der2_wd", "impulse",
                                "x", "v", "F", "der_F") for j in J]
    veh += list(sc.vehicle.dofs) + [f"{d}_dot" for d in sc.vehicle.dofs]
    gnd = [f"{p}_{j}" for p in ("x", "v", "F", "der_F", "der2_F", "w", "wd", "der_w",
                                "der_wd") for j in J]
    gnd += [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
    return NullSlave(veh, "null-vehicle"), NullSlave(gnd, "null-bridge")


def calibration(repeat=5) -> float:
    """Time [us] of one small NumPy expression, ``a + b * dt`` on 4-vectors: a yardstick
    for how fast this machine runs Python right now (it is shared and often loaded)."""
    a, b = np.ones(4), np.ones(4)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(20000):
            a + b * 0.1
        best = min(best, (time.perf_counter() - t0) / 20000)
    return 1e6 * best


def master_overhead(sc, algorithm, order, repeat=5):
    best = np.inf
    for _ in range(repeat):
        v, g = null_units(sc)
        with v, g:
            m = Master(sc, v, g, {}, {}, MasterSettings(algorithm=algorithm, step=1e-3,
                                                        extrapolation=order), progress=False)
            t0 = time.perf_counter()
            res = m.run()
            dt = time.perf_counter() - t0
        best = min(best, dt / res.counters["steps"])
    return best


class _Timer:
    total = 0.0
    calls = 0


class _TimedPort(RealPort):
    def __init__(self, inner):
        self.inner, self.names, self.buffer = inner, inner.names, inner.buffer
        self.slave = inner.slave

    def get(self):
        t0 = time.perf_counter()
        b = self.inner.get()
        _Timer.total += time.perf_counter() - t0
        _Timer.calls += 1
        return b

    def send(self):
        t0 = time.perf_counter()
        self.inner.send()
        _Timer.total += time.perf_counter() - t0
        _Timer.calls += 1


class Timed:
    """Delegating slave that adds the time of every FMU call to :class:`_Timer`."""

    def __init__(self, inner):
        self.inner = inner

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def real_port(self, names):
        return _TimedPort(self.inner.real_port(names))

    def doStep(self, t, h):
        t0 = time.perf_counter()
        self.inner.doStep(t, h)
        _Timer.total += time.perf_counter() - t0
        _Timer.calls += 1


def rel_err(res, ref):
    e = res.compare(ref)
    return max(e[k]["rel_peak"] for k in KEYS), {k: e[k]["rel_peak"] for k in KEYS}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="first 3 s of the crossing only")
    ap.add_argument("--fmu-dir", default="fmus")
    args = ap.parse_args()
    from vbfmu.cosim.overrides import with_overrides
    from vbfmu.fmu import ensure_fmus

    exp = load_experiment(SEED)
    if args.quick:
        exp = with_overrides(exp, {"time.t_end": 3.0})
    sc = build_scenario(exp)

    cal = calibration()
    print(f"## yardstick: a + b*dt on 4-vectors takes {cal:.2f} us here now "
          f"(about 0.6-0.8 us on an idle modern core); {machine_load()}")
    print("## master overhead per macro step (null slaves, seed scenario, h = 1 ms, best of 5)")
    for alg in ("gauss-seidel", "jacobi", "iterative"):
        for p in (0, 1, 2):
            us = 1e6 * master_overhead(sc, alg, p)
            print(f"  {alg:<13} order {p}: {us:6.2f} us/step = {us / cal:5.1f} yardsticks")

    t0 = time.perf_counter()
    fmus = ensure_fmus(sc, out_dir=args.fmu_dir)
    print(f"\n## FMUs ready in {time.perf_counter() - t0:.2f} s (built or reused from cache)")
    print(f"\n## seed case end to end (real FMUs, {exp.master.algorithm}, h = "
          f"{exp.master.step:g} s, extrapolation {exp.master.extrapolation})")
    walls = []
    for _ in range(2):
        t0 = time.perf_counter()
        res = run_cosim(sc, exp.master, fmus=fmus, progress=False)
        walls.append(time.perf_counter() - t0)
    steps = res.counters["steps"]
    print(f"  steps {steps}, wall (best of 2) {min(walls):.2f} s "
          f"({1e6 * min(walls) / steps:.1f} us/step)")
    _Timer.total, _Timer.calls = 0.0, 0
    t0 = time.perf_counter()
    run_cosim(sc, exp.master, fmus=fmus, progress=False, wrap=lambda role, s: Timed(s))
    wall_t = time.perf_counter() - t0
    inside = _Timer.total
    print(f"  timed run: {wall_t:.2f} s, inside FMU calls {inside:.2f} s "
          f"({_Timer.calls} calls), master and set-up {wall_t - inside:.2f} s = "
          f"{1e6 * (wall_t - inside) / steps:.1f} us/step")

    print("\n## accuracy and ratio to the monolithic solver at equal accuracy")
    t0 = time.perf_counter()
    ref = solve_monolithic(sc, rtol=1e-12, atol=1e-15)
    print(f"  reference: monolithic rtol 1e-12 in {time.perf_counter() - t0:.2f} s")
    e_c, per = rel_err(res, ref)
    print("  co-simulation error / peak: " + ", ".join(f"{k} {v:.2e}" for k, v in per.items()))
    best = None
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        t0 = time.perf_counter()
        m = solve_monolithic(sc, rtol=rtol, atol=rtol * 1e-3)
        wall = time.perf_counter() - t0
        e_m, _ = rel_err(m, ref)
        print(f"  monolithic rtol {rtol:.0e}: error {e_m:.2e}, {wall:.2f} s")
        if best is None and e_m <= e_c:
            best = (rtol, wall, e_m)
    if best is None:
        print("  monolithic never as inaccurate as the co-simulation in this range")
    else:
        rtol, wall, e_m = best
        print(f"  equal accuracy: monolithic rtol {rtol:.0e} ({e_m:.2e} <= {e_c:.2e}) in "
              f"{wall:.2f} s; co-simulation / monolithic = {min(walls) / wall:.1f}")


if __name__ == "__main__":
    main()
