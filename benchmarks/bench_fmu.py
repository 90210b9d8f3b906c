"""Benchmark of the FMUs: microseconds per doStep through ``fmpy.fmi2.FMU2Slave``.

For the seed car and the seed bridge (3 cosine modes, 2 contacts; and a 50-mode bridge),
measured in the same process:

* ``fmu``      - one fmi2DoStep through fmpy's FMU2Slave (ctypes -> pythonfmu -> Python);
* ``exchange`` - one full communication step: setReal of the coupling inputs, doStep,
  getReal of the coupling outputs (what a master pays per FMU and step);
* ``direct``   - the same model class's ``do_step`` called in Python (no FMI layer);
* ``numpy``    - the bare numpy update of the same physics (the baseline).

Run: ``.venv/bin/python benchmarks/bench_fmu.py [--steps 4000]``. Prints a table; the
figures go into docs/performance.md.
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from _timing import machine_load  # noqa: E402
from fmu_helpers import Slave, seed_scenario  # noqa: E402

from vbfmu.fmu import (  # noqa: E402
    bridge_spec,
    bridge_start_values,
    ensure_fmus,
    vehicle_spec,
    vehicle_start_values,
)

H = 1e-3


def per_call(fn, n: int, repeat: int = 3) -> float:
    """Best mean time of ``fn(k)`` over ``n`` calls [us]."""
    best = np.inf
    for r in range(repeat):
        t = time.perf_counter()
        for k in range(n):
            fn(r * n + k)
        best = min(best, (time.perf_counter() - t) / n)
    return best * 1e6


def through_fmpy(s, vin, vals, vout, n) -> tuple[float, float]:
    """[us] per doStep, and per setReal + doStep + getReal, of the open slave ``s``
    (closed afterwards)."""
    fmu = per_call(lambda k: s.fmu.doStep(k * H, H), n)

    def exchange(k):
        s.fmu.setReal(vin, vals)
        s.fmu.doStep(k * H, H)
        s.fmu.getReal(vout)

    exch = per_call(exchange, n)
    s.close()
    return fmu, exch


def bench_vehicle(sc, path, n):
    sv = vehicle_start_values(sc)
    ins = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in (1, 2)]
    outs = [f"{p}_{j}" for p in ("x", "v", "F", "der_F") for j in (1, 2)]
    s = Slave(path, "bench_car", sv)
    vin, vout = [s.vr[x] for x in ins], [s.vr[x] for x in outs]
    vals = [1e-4] * len(ins)
    fmu, exch = through_fmpy(s, vin, vals, vout, n)
    d = vehicle_spec(sc).model()  # the FMU's model, in process
    for name, v in sv.items():
        d.set_parameter(name, v)
    d.exit_initialization()
    direct = per_call(lambda k: d.do_step(k * H, H), n)
    Phi, G = d._stepper.propagator(H)
    z, p = d._z.copy(), np.full(G.shape[1], 1e-4)

    def bare(k):
        nonlocal z
        z = Phi @ z + G @ p

    return fmu, exch, direct, per_call(bare, n)


def bench_bridge(sc, path, n):
    bv = bridge_start_values(sc)
    nc = sc.vehicle.nc
    ins = [f"{p}_{j}" for p in ("x", "v", "F", "der_F") for j in range(1, nc + 1)]
    outs = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in range(1, nc + 1)]
    vals = [100.0, 104.5, 18.0, 18.0, 1e4, 1e4, 0.0, 0.0]
    s = Slave(path, "bench_bridge", bv)
    s.set(dict(zip(ins, vals, strict=True)))
    vin, vout = [s.vr[x] for x in ins], [s.vr[x] for x in outs]
    fmu, exch = through_fmpy(s, vin, vals, vout, n)
    d = bridge_spec(sc).model()  # the FMU's model, in process
    for name, v in bv.items():
        d.set_parameter(name, v)
    d.exit_initialization()
    for name, v in zip(ins, vals, strict=True):
        d.set_input(d.in_index[name], v)
    direct = per_call(lambda k: d.do_step(k * H, H), n)
    # bare numpy: the stepper's modal update alone (modal force at 3 points)
    st = d._stepper
    u = d.u.copy()
    eta = np.zeros((d.n, 2))

    def bare(k):
        nonlocal eta
        eta = st.step(eta, u, H)

    return fmu, exch, direct, per_call(bare, n)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000, help="doSteps per measurement")
    args = ap.parse_args(argv)
    n = args.steps
    rows = []
    with tempfile.TemporaryDirectory() as td:
        sc = seed_scenario()
        fmus = ensure_fmus(sc, td)
        rows.append(("car rigid_2dof", *bench_vehicle(sc, fmus["vehicle"], n)))
        rows.append(("bridge n=3 cosine, 2 contacts", *bench_bridge(sc, fmus["bridge"], n)))
        sc50 = seed_scenario(bridge={"L": 400.0, "rho": 800.0, "EI": 7e8, "n_modes": 50,
                                     "support": "simply-supported", "basis": "sine"})
        p50 = ensure_fmus(sc50, td)["bridge"]
        rows.append(("bridge n=50 sine, 2 contacts", *bench_bridge(sc50, p50, n)))
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"{platform.machine()}, h = {H} s, {n} steps, best of 3, {machine_load()}")
    print("| FMU | doStep [us] | set+doStep+get [us] | direct do_step [us] "
          "| bare numpy [us] | doStep / numpy |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, fmu, exch, direct, bare in rows:
        print(f"| {name} | {fmu:.1f} | {exch:.1f} | {direct:.1f} | {bare:.1f} "
              f"| {fmu / bare:.1f}x |")


if __name__ == "__main__":
    main()
