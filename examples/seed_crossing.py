"""The seed's car crossing the seed's bridge, from Python.

Runs the experiment by co-simulation of the car and bridge FMUs and by the monolithic
solver, prints how far apart they are, and writes the co-simulation's results and figures.

    .venv/bin/python examples/seed_crossing.py [--t-end 5] [--out results/example]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import vbfmu

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=None, help="end time [s] (default: the "
                    "whole crossing, 22 s)")
    ap.add_argument("--out", default="results/example", help="output folder")
    args = ap.parse_args(argv)
    exp = vbfmu.load_experiment(HERE.parent / "experiments" / "seed_bridge.yaml")
    if args.t_end is not None:
        exp = vbfmu.load_experiment(exp, time={"t_end": args.t_end})

    cosim = vbfmu.simulate(exp)                      # the FMUs, built on first use
    mono = vbfmu.simulate(exp, solver="monolithic")  # the reference
    err = cosim.compare(mono)
    for ch in ("vehicle.y1", "vehicle.y2", "bridge.w_mid"):
        print(f"{ch:14s} peak {mono.peaks()[ch]:.4e}  |cosim - monolithic| / peak "
              f"{err[ch]['rel_peak']:.2e}")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cosim.to_csv(out / "results.csv")
    files = cosim.plot(out)
    print("wrote", out / "results.csv", *files)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
