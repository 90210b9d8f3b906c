"""``vbfmu demo --out results``: the seed cases end to end.

Builds the FMUs, runs the seed experiments (the car crossing the bridge, with and without
the impulse) by co-simulation, writes each run's results and plots, adds the half-car
modal analysis of the seed's Task 1 when that command is available, and prints where
everything went.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

#: the seed's co-simulation experiments (Task 2) and the half car (Task 1), in run order
SEED_RUNS = ("seed_bridge.yaml", "seed_bridge_impulse.yaml")
MODAL_RUNS = ("halfcar_seed.yaml",)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        help="build the FMUs, run the seed experiments by co-simulation, write plots",
        description=("Build the FMUs, run the seed experiments by co-simulation, the half-car "
                     "modal analysis, and write results and plots under --out."),
        epilog="example: vbfmu demo --out results",
    )
    p.add_argument("--out", metavar="DIR", default="results", help="output root (results)")
    p.add_argument("--experiments", metavar="DIR", default=None,
                   help="folder of the experiment files (default: ./experiments)")
    p.add_argument("--fmu-dir", default="fmus", help="FMU build/cache directory")
    p.add_argument("--no-plots", action="store_true", help="skip figures and GIFs")


def _experiments_dir(arg) -> Path:
    if arg is not None:
        return Path(arg)
    here = Path("experiments")
    if here.is_dir():
        return here
    return Path(__file__).resolve().parents[2] / "experiments"


def run(args: argparse.Namespace) -> int:
    from ..config import load_experiment
    from ..cosim import run_cosim
    from ..errors import ConfigError
    from ..fmu import ensure_fmus
    from ..output import write_run
    from ..scenario import build_scenario

    exp_dir = _experiments_dir(args.experiments)
    out = Path(args.out)
    written: list[tuple[str, Path]] = []
    status = 0
    for fname in SEED_RUNS:
        path = exp_dir / fname
        if not path.is_file():
            raise ConfigError("seed experiment not found (give --experiments DIR)", str(path))
        exp = load_experiment(path)
        sc = build_scenario(exp)
        t0 = time.perf_counter()
        fmus = ensure_fmus(sc, out_dir=args.fmu_dir, step=exp.master.step)
        t_build = time.perf_counter() - t0
        print(f"{sc.name}: FMUs {', '.join(str(p) for p in fmus.values() if p)} "
              f"({t_build:.1f} s)")
        result = run_cosim(sc, exp.master, fmus=fmus)
        d = out / sc.name
        write_run(result, sc, d, plots=not args.no_plots)
        m = exp.master
        print(f"{sc.name}: co-simulation {result.status} in {result.info['wall_time_s']:.2f} s "
              f"({m.algorithm}, h = {m.step:g} s, extrapolation {m.extrapolation}, "
              f"{result.counters['steps']} steps) -> {d}/")
        written.append((sc.name, d))
        if not result.success:
            print(f"vbfmu: error: {sc.name}: {result.message}", file=sys.stderr)
            status = 1
    try:
        modal = importlib.import_module("vbfmu.commands.modal")
    except ModuleNotFoundError:
        modal = None
    if modal is not None:
        for fname in MODAL_RUNS:
            path = exp_dir / fname
            if not path.is_file():
                continue
            parser = argparse.ArgumentParser(prog="vbfmu")
            modal.register(parser.add_subparsers(dest="command"))
            d = out / path.stem
            argv = ["modal", str(path), "--out", str(d), "--quiet"]
            if args.no_plots:
                argv.append("--no-plots")
            rc = modal.run(parser.parse_args(argv))
            print(f"{path.stem}: modal analysis -> {d}/")
            written.append((path.stem, d))
            status = status or int(rc or 0)
    print("results:")
    for _name, d in written:
        files = sorted(p.name for p in d.iterdir()) if d.is_dir() else []
        print(f"  {d}/  ({len(files)} files: {', '.join(files[:8])}"
              f"{', ...' if len(files) > 8 else ''})")
    return status
