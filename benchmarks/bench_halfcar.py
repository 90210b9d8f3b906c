"""Benchmark of the seed Task 1 analyses: frequency response on 10^5 frequencies and the
full modal analysis, against a per-frequency loop measured in the same run.

Run: ``.venv/bin/python benchmarks/bench_halfcar.py [--n 100000]``. Prints a table; the
figures go into docs/performance.md.
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from _timing import best_of, machine_load

from vbfmu.analysis.frf import road_forcing, sine_road_response
from vbfmu.analysis.modal import modal_analysis
from vbfmu.vehicles import build_vehicle

Y0, LR = 0.08, 10.0


def loop_frf(vehicle, omega):
    """Baseline: one 5x5 complex solve per frequency in a Python loop."""
    M, C, K = vehicle.rigid_ground_matrices()
    F = road_forcing(vehicle, omega, omega * LR, Y0)
    X = np.empty((omega.size, vehicle.nv), dtype=complex)
    for i, w in enumerate(omega):
        X[i] = np.linalg.solve(K - w * w * M + 1j * w * C, F[i])
    return X


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="number of frequencies")
    ap.add_argument("--repeat", type=int, default=5, help="repeats of the batched timings")
    args = ap.parse_args(argv)

    from models.halfcar_5dof import SEED

    car = build_vehicle("halfcar_5dof", **SEED)
    omega = np.linspace(0.01, 150.0, args.n)
    M, C, K = car.rigid_ground_matrices()
    sine_road_response(car, Y0, LR, omega=omega[:10], method="modal")  # warm-up
    sine_road_response(car, Y0, LR, omega=omega[:10], method="direct")

    t_modal, r_modal = best_of(lambda: sine_road_response(car, Y0, LR, omega=omega,
                                                          method="modal"), args.repeat)
    t_direct, r_direct = best_of(lambda: sine_road_response(car, Y0, LR, omega=omega,
                                                            method="direct"), args.repeat)
    t_loop, X_loop = best_of(lambda: loop_frf(car, omega), 1)
    t_ana, _ = best_of(lambda: modal_analysis(M, C, K), 50)

    scale = np.abs(X_loop).max()
    err_m = float(np.abs(r_modal.X - X_loop).max() / scale)
    err_d = float(np.abs(r_direct.X - X_loop).max() / scale)

    print(f"half car seed Task 1, {args.n} frequencies, {platform.processor() or 'cpu'}, "
          f"numpy {np.__version__}, {machine_load()}")
    print(f"| {'what':<44} | {'time [s]':>10} | {'vs loop':>8} | {'max rel. diff':>13} |")
    print(f"|{'-' * 46}|{'-' * 12}|{'-' * 10}|{'-' * 15}|")
    rows = [
        ("FRF, modal expansion (default)", t_modal, t_loop / t_modal, err_m),
        ("FRF, one batched complex solve", t_direct, t_loop / t_direct, err_d),
        ("FRF, per-frequency loop (baseline)", t_loop, 1.0, 0.0),
    ]
    for name, t, ratio, err in rows:
        print(f"| {name:<44} | {t:>10.4f} | {ratio:>7.1f}x | {err:>13.1e} |")
    print(f"| {'modal analysis (test, damped, undamped)':<44} | {t_ana:>10.5f} | {'':>8} | "
          f"{'':>13} |")
    ok = t_modal < 0.2
    print(f"target < 0.2 s for 10^5 frequencies: {'met' if ok else 'NOT met'} "
          f"({t_modal:.3f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
