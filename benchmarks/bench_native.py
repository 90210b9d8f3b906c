"""Micro-benchmark of the native FMUs against the pythonfmu FMUs (same process).

Per communication step and FMU: fmi2SetReal of the coupling inputs, fmi2DoStep, fmi2GetReal
of the coupling outputs, called through fmpy's raw ctypes function pointers on
pre-built ctypes arrays, the way ``vbfmu.cosim.slave._FmiRealPort`` calls them (no fmpy
status wrapper, no list conversions). The seed car (rigid_2dof: 8 inputs w, wd, der_w,
der_wd; 8 outputs x, v, F, der_F) and the seed bridge (3 cosine modes, 2 contacts: 4
inputs F, der_F; 8 outputs w, wd, der_w, der_wd), plus a 50-mode sine bridge. Also the
bare ctypes cost of one set + doStep + get on a native FMU (what is left besides the
physics). The load average is printed: this machine is shared.

Run: ``.venv/bin/python benchmarks/bench_native.py [--steps 20000]``. Target: native
set+doStep+get <= 3 us for the car and the 3-mode bridge.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from fmu_helpers import Slave, seed_scenario  # noqa: E402

from vbfmu.fmu import bridge_start_values, ensure_fmus, vehicle_start_values  # noqa: E402
from vbfmu.fmu.native import ensure_native_fmus  # noqa: E402

H = 1e-3


class RawPort:
    """set + doStep + get through the raw fmi2 function pointers (as _FmiRealPort)."""

    def __init__(self, slave: Slave, ins, outs, values):
        f = slave.fmu._functions
        self.c = slave.fmu.component
        self.set_, self.get_, self.step_ = f["fmi2SetReal"], f["fmi2GetReal"], f["fmi2DoStep"]
        self.vin = (ctypes.c_uint * len(ins))(*[slave.vr[x] for x in ins])
        self.vout = (ctypes.c_uint * len(outs))(*[slave.vr[x] for x in outs])
        self.nin, self.nout = len(ins), len(outs)
        self.bin = (ctypes.c_double * len(ins))(*values)
        self.bout = (ctypes.c_double * len(outs))()

    def exchange(self, k: int) -> None:
        if self.set_(self.c, self.vin, self.nin, self.bin) > 1:
            raise RuntimeError("fmi2SetReal failed")
        if self.step_(self.c, k * H, H, 1) > 1:
            raise RuntimeError("fmi2DoStep failed")
        if self.get_(self.c, self.vout, self.nout, self.bout) > 1:
            raise RuntimeError("fmi2GetReal failed")


def per_step(fn, n: int, repeat: int = 5) -> tuple[float, float]:
    """(best, median) mean time of ``fn(k)`` over ``n`` calls [us], ``repeat`` rounds."""
    times = []
    for r in range(repeat):
        t = time.perf_counter()
        for k in range(n):
            fn(r * n + k)
        times.append((time.perf_counter() - t) / n * 1e6)
    return min(times), float(np.median(times))


def car(path, sc, n):
    ins = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in (1, 2)]
    outs = [f"{p}_{j}" for p in ("x", "v", "F", "der_F") for j in (1, 2)]
    s = Slave(path, "bench_car", vehicle_start_values(sc))
    try:
        port = RawPort(s, ins, outs, [1e-4] * len(ins))
        return per_step(port.exchange, n)
    finally:
        s.close()


def bridge(path, sc, n):
    ins = [f"{p}_{j}" for p in ("F", "der_F") for j in (1, 2)]
    outs = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in (1, 2)]
    start = bridge_start_values(sc) | {"x_1": 100.0, "x_2": 95.5, "v_1": 18.0, "v_2": 18.0}
    s = Slave(path, "bench_bridge", start)
    try:
        port = RawPort(s, ins, outs, [1e4, 1e4, 0.0, 0.0])
        return per_step(port.exchange, n)
    finally:
        s.close()


def ctypes_floor(path, sc, n):
    """The same three calls with zero-length value arrays on a native car: ctypes and the
    FMI layer without the physics."""
    s = Slave(path, "bench_floor", vehicle_start_values(sc))
    try:
        f = s.fmu._functions
        c = s.fmu.component
        get_, set_ = f["fmi2GetReal"], f["fmi2SetReal"]
        vr, buf = (ctypes.c_uint * 1)(), (ctypes.c_double * 1)()

        def calls(k):
            set_(c, vr, 0, buf)
            get_(c, vr, 0, buf)
            get_(c, vr, 0, buf)

        return per_step(calls, n)
    finally:
        s.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps per round (native)")
    args = ap.parse_args(argv)
    n = args.steps
    print(f"load average before: {os.getloadavg()}")
    rows = []
    with tempfile.TemporaryDirectory() as td:
        sc = seed_scenario()
        sc50 = seed_scenario(bridge={"L": 400.0, "rho": 800.0, "EI": 7e8, "n_modes": 50,
                                     "support": "simply-supported", "basis": "sine"})
        py, na = ensure_fmus(sc, td), ensure_native_fmus(sc, td, win64=False)
        py50 = ensure_fmus(sc50, td)["bridge"]
        na50 = ensure_native_fmus(sc50, td, win64=False)["bridge"]
        npy = max(1000, n // 10)
        rows.append(("car rigid_2dof", car(na["vehicle"], sc, n), car(py["vehicle"], sc, npy)))
        rows.append(("bridge n=3 cosine, 2 contacts", bridge(na["bridge"], sc, n),
                     bridge(py["bridge"], sc, npy)))
        rows.append(("bridge n=50 sine, 2 contacts", bridge(na50, sc50, n),
                     bridge(py50, sc50, npy)))
        floor = ctypes_floor(na["vehicle"], sc, n)
    print(f"load average after: {os.getloadavg()}")
    print(f"python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"h = {H} s, native {n} and pythonfmu {npy} steps per round, best / median of 5")
    print("| FMU | native set+doStep+get [us] | pythonfmu set+doStep+get [us] | speed-up |")
    print("|---|---:|---:|---:|")
    for name, (nb, nm), (pb, pm) in rows:
        print(f"| {name} | {nb:.2f} / {nm:.2f} | {pb:.1f} / {pm:.1f} | {pb / nb:.0f}x |")
    print(f"| ctypes floor: set + 2 get, no values (native FMI layer) | {floor[0]:.2f} / "
          f"{floor[1]:.2f} | | |")


if __name__ == "__main__":
    main()
