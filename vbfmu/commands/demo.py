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

from ._common import add_overwrite, result_dir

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
    add_overwrite(p)


def _experiments_dir(arg) -> Path:
    if arg is not None:
        return Path(arg)
    here = Path("experiments")
    if here.is_dir():
        return here
    return Path(__file__).resolve().parents[2] / "experiments"


def run(args: argparse.Namespace) -> int:
    from .. import _markers
    from ..config import load_experiment
    from ..cosim import run_cosim
    from ..errors import ConfigError
    from ..fmu import ensure_fmus
    from ..outdir import check_target, check_writable_dir
    from ..output import write_run
    from ..scenario import build_scenario
    from ..sizing import check_cosim

    exp_dir = _experiments_dir(args.experiments)
    out = Path(args.out)
    check_target(out, "--out")
    # everything is checked before any work: the experiments, their result folders
    runs = []
    for fname in SEED_RUNS:
        path = exp_dir / fname
        if not path.is_file():
            raise ConfigError("seed experiment not found (give --experiments DIR)", str(path))
        exp = load_experiment(path)
        sc = build_scenario(exp)
        check_cosim(sc, exp.master.step, exp.fmu.backend)
        runs.append((exp, sc, result_dir(out / sc.name, args, "demo")))
    try:
        modal = importlib.import_module("vbfmu.commands.modal")
    except ModuleNotFoundError:
        modal = None
    modal_runs = [exp_dir / f for f in MODAL_RUNS if (exp_dir / f).is_file()] if modal else []
    for path in modal_runs:
        load_experiment(path)
        result_dir(out / path.stem, args, "demo").check()
    for _, _, d in runs:
        d.check()
    check_writable_dir(args.fmu_dir, "--fmu-dir")
    _markers.reached("loaded")

    written: list[tuple[str, Path]] = []
    status = 0
    for exp, sc, d in runs:
        t0 = time.perf_counter()
        fmus = ensure_fmus(sc, out_dir=args.fmu_dir, step=exp.master.step)
        t_build = time.perf_counter() - t0
        print(f"{sc.name}: FMUs {', '.join(str(p) for p in fmus.values() if p)} "
              f"({t_build:.1f} s)")
        with d.prepare():
            result = run_cosim(sc, exp.master, fmus=fmus)
            if result.info.get("interrupted"):  # the demo's runs are whole or absent
                from ..interrupts import Interrupted

                raise Interrupted(result.info["interrupted"])
            _markers.reached("writing")
            write_run(result, sc, d.tmp, plots=not args.no_plots)
            d.commit(result.status)
        m = exp.master
        print(f"{sc.name}: co-simulation {result.status} in {result.info['wall_time_s']:.2f} s "
              f"({m.algorithm}, h = {m.step:g} s, extrapolation {m.extrapolation}, "
              f"{result.counters['steps']} steps) -> {d.path}/")
        written.append((sc.name, d.path))
        if not result.success:
            print(f"vbfmu: error: {sc.name}: {result.message}", file=sys.stderr)
            status = 1
    for path in modal_runs:
        parser = argparse.ArgumentParser(prog="vbfmu")
        modal.register(parser.add_subparsers(dest="command"))
        d = out / path.stem
        argv = ["modal", str(path), "--out", str(d), "--quiet"]
        if args.no_plots:
            argv.append("--no-plots")
        if args.overwrite:
            argv.append("--overwrite")
        rc = modal.run(parser.parse_args(argv))
        print(f"{path.stem}: modal analysis -> {d}/")
        written.append((path.stem, d))
        status = status or int(rc or 0)
    print("results:")
    for _name, d in written:
        files = sorted(p.name for p in d.iterdir() if not p.name.startswith(".")) \
            if d.is_dir() else []
        print(f"  {d}/  ({len(files)} files: {', '.join(files[:8])}"
              f"{', ...' if len(files) > 8 else ''})")
    return status
