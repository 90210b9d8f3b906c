"""Native FMUs: the issue-10 speed targets, measured in one run (ratios on the same load).

1. One FMU exchange through the master's ports (``FmuSlave.input_port`` send: fmi2SetReal
   + fmi2SetRealInputDerivatives; ``doStep``; the output port's read into a ring row): the
   seed car (rigid_2dof, 2 contacts) and the seed bridge (3 cosine modes, 2 contacts),
   native and pythonfmu. Target: native <= 3 us each.
2. The master's own cost per step: null slaves (bench_master.NullSlave), Gauss-Seidel,
   order 2.
3. The seed crossing at h = 1 ms with native FMUs: the solver's wall time (what
   summary.json reports) against (a) vbfmu's monolithic DOP853 at rtol 3e-7 (the
   co-simulation's accuracy) and (b) what a user would write: scipy's solve_ivp DOP853
   on M q'' = f(t, q, q') with the constant matrices built once, at the same rtol; every
   error against the monolithic solver at rtol 1e-11 (max over y1, y2, w_mid of
   |error| / peak). Target: no slower.
4. n = 300 (seed car on a simply-supported 300-mode sine bridge, the seed's span and
   section): co-simulation at h = 1 ms against the cheapest monolithic run (vbfmu's
   DOP853 or LSODA, and the plain baseline) that reaches the co-simulation's accuracy
   (``--quick``: the first 3 s). Target: >= 5x faster.
5. One bridge exchange at n = 30, 100, 300, 1000 (O(n nc) per substep for the diagonal
   bases).

Run: ``.venv/bin/python benchmarks/bench_native.py [--quick]``; ``os.getloadavg()`` and a
yardstick (a small NumPy expression) are printed with the figures: this machine is shared.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from bench_master import calibration, master_overhead  # noqa: E402

from vbfmu.config import load_experiment  # noqa: E402
from vbfmu.cosim import run_cosim  # noqa: E402
from vbfmu.cosim.overrides import with_overrides  # noqa: E402
from vbfmu.cosim.slave import FmuSlave  # noqa: E402
from vbfmu.fmu import bridge_start_values, ensure_fmus, vehicle_start_values  # noqa: E402
from vbfmu.monolithic import solve_monolithic  # noqa: E402
from vbfmu.scenario import build_scenario  # noqa: E402

SEED = REPO / "experiments" / "seed_bridge.yaml"
KEYS = ("vehicle.y1", "vehicle.y2", "bridge.w_mid")


def load():
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def exchange(path, start, ins, outs, n=20000, repeat=5):
    """Best time [us] of send + doStep + read through the master's ports."""
    s = FmuSlave(path, "bench")
    try:
        s.setup(0.0, start)
        s.exit_initialization()
        pin = s.input_port(ins, [[f"der_{x}" for x in ins], [f"der2_{x}" for x in ins]])
        pout = s.output_port(outs, [f"der_{x}" for x in outs])
        row = np.zeros(pout.buffer.size)
        read = pout.into(row)
        send, step = pin.send, s.doStep
        best = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            for k in range(n):
                send()
                step(k * 1e-3, 1e-3)
                read()
            best = min(best, (time.perf_counter() - t0) / n)
        return 1e6 * best
    finally:
        s.close()


def rel_err(res, ref):
    e = res.compare(ref)
    return max(e[k]["rel_peak"] for k in KEYS)


class PlainBaseline:
    """The run a user would write: scipy's solve_ivp on the coupled second-order system,
    the bridge's M, C, K and the vehicle's matrices built once, the basis rows under the
    contacts evaluated per right-hand side (no modal transformation, no vbfmu)."""

    def __init__(self, sc):
        b, veh = sc.bridge, sc.vehicle
        self.n, self.nv, self.nc = b.n, veh.nv, veh.nc
        self.Mbi = np.linalg.inv(b.M)
        self.Kb, self.Cb = b.K, b.C
        self.Mvi = np.linalg.inv(veh.M)
        self.Kv, self.Cv = veh.K, veh.C
        self.S = veh.contact_selector()
        self.k, self.c = veh.k_tire, veh.c_tire
        self.P = veh.static_loads(sc.gravity)
        self.x0 = sc.x_ref0 + veh.offsets
        self.v, self.L, self.basis = sc.speed, b.params.L, b.basis
        self.z0 = np.concatenate([np.zeros(self.n), sc.u0, np.zeros(self.n), sc.ud0])

    def rhs(self, t, z):
        n, nv = self.n, self.nv
        q, u, qd, ud = z[:n], z[n:n + nv], z[n + nv:2 * n + nv], z[2 * n + nv:]
        x = self.x0 + self.v * t
        on = (x >= 0.0) & (x <= self.L)
        phi = self.basis.rows(np.clip(x, 0.0, self.L)) * on[:, None]
        F = self.P - self.k * (self.S @ u - phi @ q) - self.c * (self.S @ ud - phi @ qd)
        qdd = self.Mbi @ (-self.Kb @ q - self.Cb @ qd - phi.T @ F)
        udd = self.Mvi @ (-self.Kv @ u - self.Cv @ ud + self.S.T @ (F - self.P))
        return np.concatenate([qd, ud, qdd, udd])

    def solve(self, sc, method, rtol):
        from scipy.integrate import solve_ivp

        t0 = time.perf_counter()
        sol = solve_ivp(self.rhs, (sc.t_start, sc.t_end), self.z0, method=method,
                        t_eval=sc.t_out, rtol=rtol, atol=rtol * 1e-3)
        wall = time.perf_counter() - t0
        return wall, sol


def plain_error(sol, sc, ref):
    n = sc.bridge.n
    y = sol.y
    w_mid = sc.bridge.basis.phi(0.5 * sc.bridge.params.L) @ y[:n]
    got = {"vehicle.y1": y[n], "vehicle.y2": y[n + 1], "bridge.w_mid": w_mid}
    return max(np.abs(got[k] - ref[k]).max() / np.abs(ref[k]).max() for k in KEYS)


def seed_case(exp, sc, fmus, rtol=3e-7):
    ref = solve_monolithic(sc, rtol=1e-11, atol=1e-14)
    walls = []
    for _ in range(3):
        res = run_cosim(sc, exp.master, fmus=fmus, progress=False)
        walls.append(res.info["wall_time_s"])
    cos = (min(walls), rel_err(res, ref))
    mono = []
    for _ in range(2):
        m = solve_monolithic(sc, rtol=rtol, atol=rtol * 1e-3, method="DOP853")
        mono.append(m.info.get("wall_time_s"))
    mono = (min(mono), rel_err(m, ref))
    base = PlainBaseline(sc)
    pw = []
    for _ in range(2):
        w, sol = base.solve(sc, "DOP853", rtol)
        pw.append(w)
    plain = (min(pw), plain_error(sol, sc, ref))
    return cos, mono, plain, res.counters["steps"]


def n300_case(exp, fmu_dir, n=300, quick=False):
    over = {"bridge.n_modes": n, "bridge.support": "simply-supported", "bridge.basis": "sine"}
    if quick:
        over["time.t_end"] = 3.0
    e = with_overrides(exp, over)
    sc = build_scenario(e)
    t0 = time.perf_counter()
    fmus = ensure_fmus(sc, fmu_dir, backend="native", step=e.master.step)
    built = time.perf_counter() - t0
    ref = solve_monolithic(sc, rtol=1e-10, atol=1e-13, method="DOP853")
    res = run_cosim(sc, e.master, fmus=fmus, progress=False)
    cos = (res.info["wall_time_s"], rel_err(res, ref))
    rows = []
    # the stiff modes bound the explicit step (DOP853 ~ 0.4 ms here); Radau with its
    # dense 600 x 600 Newton matrices is ~20x slower still and left out
    reached = None
    for method in ("DOP853", "LSODA"):
        for rtol in (1e-5, 1e-6, 1e-7):
            m = solve_monolithic(sc, rtol=rtol, atol=rtol * 1e-3, method=method)
            err = rel_err(m, ref)
            rows.append(("vbfmu", method, rtol, m.info.get("wall_time_s"), err))
            if err <= cos[1]:
                reached = rtol if reached is None else max(reached, rtol)
                break
    base = PlainBaseline(sc)
    w, sol = base.solve(sc, "DOP853", reached or 1e-7)
    rows.append(("plain", "DOP853", reached or 1e-7, w, plain_error(sol, sc, ref)))
    return sc, cos, rows, built


def bridge_step_cost(exp, fmu_dir, sizes=(30, 100, 300, 1000)):
    from vbfmu.fmu import bridge_spec, ensure_fmu

    out = []
    for n in sizes:
        e = with_overrides(exp, {"bridge.n_modes": n, "bridge.support": "simply-supported",
                                 "bridge.basis": "sine"})
        sc = build_scenario(e)
        path = ensure_fmu(bridge_spec(sc, 1e-3), fmu_dir, backend="native")
        start = bridge_start_values(sc) | {"x_1": 100.0, "x_2": 95.5, "v_1": 18.0,
                                           "v_2": 18.0}
        out.append((n, exchange(path, start, ["F_1", "F_2"], ["w_1", "w_2", "wd_1", "wd_2"],
                                n=5000, repeat=3)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n = 300 case over 3 s only")
    ap.add_argument("--fmu-dir", default="fmus")
    args = ap.parse_args()
    exp = load_experiment(SEED)
    sc = build_scenario(exp)
    print(f"## {load()}; yardstick (a + b*dt on 4-vectors) {calibration():.2f} us "
          "(0.6-0.8 on an idle core)")
    nat = ensure_fmus(sc, args.fmu_dir, backend="native", step=exp.master.step)
    py = ensure_fmus(sc, args.fmu_dir, backend="pythonfmu", step=exp.master.step)
    car_in = [f"{p}_{j}" for p in ("w", "wd") for j in (1, 2)]
    bstart = bridge_start_values(sc) | {"x_1": 100.0, "x_2": 95.5, "v_1": 18.0, "v_2": 18.0}
    print("\n## 1. one exchange through the master's ports (set + derivatives + doStep + "
          "read), best of 5")
    for name, fm in (("native", nat), ("pythonfmu", py)):
        car = exchange(fm["vehicle"], vehicle_start_values(sc), car_in, ["F_1", "F_2"],
                       n=20000 if name == "native" else 2000)
        br = exchange(fm["bridge"], bstart, ["F_1", "F_2"], ["w_1", "w_2", "wd_1", "wd_2"],
                      n=20000 if name == "native" else 2000)
        print(f"  {name:<9}  car {car:7.2f} us   bridge (3 modes, 2 contacts) {br:7.2f} us")
    print(f"  ({load()})")
    print("\n## 2. the master's own cost per step (null slaves, Gauss-Seidel, order 2)")
    print(f"  {1e6 * master_overhead(sc, 'gauss-seidel', 2):.2f} us/step ({load()})")
    print("\n## 3. the seed crossing, h = 1 ms (solver wall times; errors vs rtol 1e-11)")
    cos, mono, plain, steps = seed_case(exp, sc, nat)
    print(f"  co-simulation, native FMUs   {cos[0]:6.3f} s  ({1e6 * cos[0] / steps:.1f} "
          f"us/step)  error {cos[1]:.1e}")
    print(f"  vbfmu monolithic DOP853 3e-7 {mono[0]:6.3f} s  error {mono[1]:.1e}  "
          f"ratio {mono[0] / cos[0]:.1f}x")
    print(f"  plain solve_ivp DOP853 3e-7  {plain[0]:6.3f} s  error {plain[1]:.1e}  "
          f"ratio {plain[0] / cos[0]:.1f}x   ({load()})")
    print("\n## 4. n = 300, simply-supported sine (seed car and span), h = 1 ms")
    sc3, cos3, rows, built = n300_case(exp, args.fmu_dir, quick=args.quick)
    print(f"  (FMUs built/checked in {built:.1f} s; crossing {sc3.t_end:g} s)")
    print(f"  co-simulation, native FMUs    {cos3[0]:7.3f} s  error {cos3[1]:.1e}")
    best = None
    for who, method, rtol, wall, err in rows:
        ok = err <= cos3[1]
        print(f"  {who:<5} {method:<6} rtol {rtol:.0e}   {wall:7.3f} s  error {err:.1e}"
              f"{'  (reaches it)' if ok else ''}")
        if ok and (best is None or wall < best[3]):
            best = (who, method, rtol, wall)
    if best:
        print(f"  cheapest monolithic at equal accuracy: {best[0]} {best[1]} rtol "
              f"{best[2]:.0e}, {best[3] / cos3[0]:.1f}x the co-simulation's time")
    print(f"  ({load()})")
    print("\n## 5. one bridge exchange vs n (simply-supported sine, 2 contacts)")
    for n, us in bridge_step_cost(exp, args.fmu_dir):
        print(f"  n = {n:5d}: {us:8.2f} us")
    print(f"  ({load()})")


if __name__ == "__main__":
    main()
