"""Benchmark of the monolithic solver against a plain ``solve_ivp(DOP853)`` loop that
rebuilds the dense K_a(t), C_a(t) and solves with M_a in every right-hand side call,
measured in the same process at the same tolerance, and its cost as n grows.

Run: ``.venv/bin/python benchmarks/bench_monolithic.py [--rtol 1e-8] [--ns 3,10,30,100,300]``.
Prints two tables; the figures go into docs/performance.md.

1. The seed case (experiments/seed_bridge.yaml: 3 cosine modes, 21.97 s crossing):
   baseline vs ``solve_monolithic`` with DOP853 and with LSODA; the answers must agree to
   1e-6 of each channel's peak.
2. Cost vs n: the seed car on the seed bridge with the complete clamped-clamped basis
   (``eigen``) over the first ``--scan-t-end`` seconds, DOP853; the baseline up to
   ``--baseline-max-n`` modes.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np
import yaml
from _timing import best_of, machine_load
from scipy.integrate import solve_ivp

from vbfmu.config.loader import validate_experiment
from vbfmu.monolithic import solve_monolithic
from vbfmu.scenario import build_scenario

ROOT = Path(__file__).resolve().parents[1]
CHANNELS = ("vehicle.y1", "vehicle.y2", "vehicle.y1_dot", "vehicle.y2_dot", "bridge.w_mid")


def baseline(sc, rtol, atol):
    """Plain reference: dense rebuild of (M_a, C_a, K_a, Q_a) and a linear solve per call."""
    model = sc.model
    N = model.n + model.nv

    def f(t, z):
        M, C, K, Q = model.assemble(t)
        acc = np.linalg.solve(M, Q - C @ z[N:] - K @ z[:N])
        return np.concatenate([z[N:], acc])

    z0 = np.concatenate([np.zeros(model.n), sc.u0, np.zeros(model.n), sc.ud0])
    t0 = time.perf_counter()
    sol = solve_ivp(f, (sc.t_start, sc.t_end), z0, method="DOP853", t_eval=sc.t_out,
                    rtol=rtol, atol=atol)
    wall = time.perf_counter() - t0
    q, u, ud = sol.y[: model.n].T, sol.y[model.n:N].T, sol.y[N + model.n:].T
    out = {"vehicle.y1": u[:, 0], "vehicle.y2": u[:, 1], "vehicle.y1_dot": ud[:, 0],
           "vehicle.y2_dot": ud[:, 1],
           "bridge.w_mid": q @ sc.bridge.basis.phi(0.5 * sc.bridge.params.L)}
    return wall, sol.nfev, out


def agreement(res, ref: dict) -> float:
    return max(np.abs(res[c] - ref[c]).max() / np.abs(ref[c]).max() for c in CHANNELS)


def seed_scenario(t_end=None, **bridge):
    """experiments/seed_bridge.yaml with bridge keys replaced and optionally a shorter run."""
    d = yaml.safe_load((ROOT / "experiments" / "seed_bridge.yaml").read_text())
    d["bridge"].update(bridge)
    if t_end is not None:
        d["time"]["t_end"] = t_end
    return build_scenario(validate_experiment(d, "seed_bridge.yaml"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-12)
    ap.add_argument("--repeat", type=int, default=3, help="repeats of the fast timings")
    ap.add_argument("--ns", default="3,10,30,100,300", help="numbers of modes to scan")
    ap.add_argument("--scan-t-end", type=float, default=2.0,
                    help="simulated time of the n scan [s]")
    ap.add_argument("--baseline-max-n", type=int, default=100)
    args = ap.parse_args(argv)
    rtol, atol = args.rtol, args.atol
    print(f"# {platform.processor() or platform.machine()}, python {platform.python_version()}"
          f", numpy {np.__version__}; rtol {rtol:g}, atol {atol:g}; {machine_load()}")

    sc = seed_scenario()
    t_base, nfev_base, ref = baseline(sc, rtol, atol)
    print("\n## seed case (3 cosine modes, 0..21.97 s)\n")
    print("| solver | wall [s] | nfev | speed-up | max diff / peak |")
    print("|---|---:|---:|---:|---:|")
    print(f"| baseline solve_ivp DOP853, dense K_a, C_a per call | {t_base:.3f} | {nfev_base} "
          f"| 1.0 | - |")
    for method in ("DOP853", "LSODA"):
        solve_monolithic(sc, rtol=rtol, atol=atol, method=method)  # warm-up
        t, r = best_of(lambda m=method: solve_monolithic(sc, rtol=rtol, atol=atol, method=m),
                     args.repeat)
        err = agreement(r, ref)
        flag = "" if err <= 1e-6 else "  (DIFFERS > 1e-6)"
        print(f"| solve_monolithic {method} | {t:.3f} | {r.counters['nfev']} | "
              f"{t_base / t:.1f} | {err:.1e}{flag} |")

    print(f"\n## cost vs number of modes (clamped-clamped eigen basis, 0..{args.scan_t_end:g} s, "
          "DOP853)\n")
    print("| n | highest bridge mode [rad/s] | wall [s] | nfev | steps | us / eval | "
          "baseline wall [s] | speed-up |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in (int(s) for s in args.ns.split(",")):
        scn = seed_scenario(t_end=args.scan_t_end, n_modes=n, basis="eigen")
        wmax = float(np.sqrt(scn.bridge.K[-1, -1]
                             / scn.bridge.M[-1, -1]))
        t, r = best_of(lambda s=scn: solve_monolithic(s, rtol=rtol, atol=atol), 1)
        c = r.counters
        if n <= args.baseline_max_n:
            tb, _, refn = baseline(scn, rtol, atol)
            base = f"{tb:.2f} | {tb / t:.1f}"
            err = agreement(r, refn)
            if err > 1e-6:
                base += f" (diff {err:.1e})"
        else:
            base = "- | -"
        print(f"| {n} | {wmax:.0f} | {t:.2f} | {c['nfev']} | {c['steps']} | "
              f"{1e6 * t / c['nfev']:.0f} | {base} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
