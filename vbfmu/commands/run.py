"""``vbfmu run EXPERIMENT.yaml [--solver cosim|monolithic] [--out DIR]``: run one experiment;
``vbfmu run SYSTEM.ssp``: run the system of an SSP archive (``vbfmu export-ssp``'s, or
another tool's with vbfmu FMUs) with vbfmu's master, wired and parametrized as its SSD and
parameter sets say (docs/ssp.md).

Writes ``DIR/results.csv`` (time-first named channels, the same columns for both solvers),
``DIR/summary.json`` (solver, status, wall time, counters, peaks, DAF) and the plots.
Exit status: 0 success, 1 the run failed or stopped early (files are marked so), 2 bad
input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run",
        help="run an experiment with the co-simulation or the monolithic solver",
        description=(
            "Run the experiment with the solver named in its YAML ('solver:') or with "
            "--solver. Writes DIR/results.csv, DIR/summary.json and plots (bridge deflection "
            "at t = k dt, vehicle response, contact forces, a GIF of the crossing). "
            "DIR defaults to results/<experiment name>/."
        ),
        epilog="example: vbfmu run experiments/seed_bridge.yaml --solver monolithic",
    )
    p.add_argument("experiment", help="experiment YAML file, or an SSP archive (.ssp)")
    p.add_argument("--solver", choices=("cosim", "monolithic"), default=None,
                   help="override the experiment's 'solver'")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default results/<name>/; for X.ssp results/X/)")
    p.add_argument("--rtol", type=float, default=None,
                   help="monolithic: relative tolerance (default monolithic.rtol)")
    p.add_argument("--atol", type=float, default=None,
                   help="monolithic: absolute tolerance (default monolithic.atol)")
    p.add_argument("--method", default=None, choices=("DOP853", "RK45", "Radau", "LSODA"),
                   help="monolithic: integration method (default monolithic.method)")
    p.add_argument("--fmu-dir", metavar="DIR", default="fmus",
                   help="cosim: folder where the FMUs are built and cached (default: fmus)")
    p.add_argument("--backend", default=None,
                   choices=("auto", "native", "pythonfmu", "inprocess"),
                   help="cosim: FMU backend (default: the experiment's fmu.backend)")
    p.add_argument("--no-plots", action="store_true", help="skip figures and GIF")
    p.add_argument("--quiet", action="store_true", help="no progress and no report")


def run(args: argparse.Namespace) -> int:
    from ..output import write_run

    if str(args.experiment).lower().endswith(".ssp"):
        result = _run_ssp(args)
        scenario = result.scenario
        name = Path(args.experiment).stem     # not the experiment's folder: compare both
    else:
        result, scenario = _run_experiment(args)
        name = scenario.name

    out = Path(args.out) if args.out else Path("results") / name
    paths = write_run(result, scenario, out, plots=not args.no_plots)
    if not args.quiet:
        c = result.counters
        counters = ", ".join(f"{k} {v}" for k, v in c.items())
        wall = result.info.get("wall_time_s")
        wall_s = f" in {wall:.3g} s" if isinstance(wall, float) else ""
        print(f"{scenario.name}: {result.solver} {result.status}{wall_s} ({counters})")
        print("wrote " + ", ".join(str(p) for p in paths))
    if not result.success:
        print(f"vbfmu: error: run {result.status}: {result.message}", file=sys.stderr)
        return 1
    return 0


def _run_ssp(args):
    from ..monolithic.solver import resolve_settings
    from ..ssp import run_ssp

    solver = args.solver or "cosim"
    if solver == "cosim":
        _no_monolithic_flags(args, str(args.experiment))
    mono = resolve_settings(rtol=args.rtol, atol=args.atol, method=args.method) \
        if solver == "monolithic" else None
    return run_ssp(args.experiment, solver, progress=False if args.quiet else None,
                   monolithic=mono)


def _run_experiment(args):
    from ..config import load_experiment
    from ..errors import VbfmuError
    from ..scenario import build_scenario

    exp = load_experiment(args.experiment)
    solver = args.solver or exp.solver
    scenario = build_scenario(exp)
    if solver == "monolithic":
        from ..monolithic import solve_monolithic

        if args.backend is not None:
            from ..errors import ConfigError

            raise ConfigError("--backend applies to --solver cosim only", exp.source,
                              "solver")
        result = solve_monolithic(scenario, exp.monolithic, rtol=args.rtol, atol=args.atol,
                                  method=args.method)
    else:
        _no_monolithic_flags(args, exp.source)
        try:
            from ..cosim import run_cosim
        except ImportError as exc:
            raise VbfmuError(f"co-simulation solver not available ({exc}); "
                             "use --solver monolithic") from None
        result = run_cosim(scenario, exp.master, progress=False if args.quiet else None,
                           backend=args.backend or exp.fmu.backend, fmu_dir=args.fmu_dir)
    return result, scenario


def _no_monolithic_flags(args, source) -> None:
    if any(v is not None for v in (args.rtol, args.atol, args.method)):
        from ..errors import ConfigError

        raise ConfigError("--rtol/--atol/--method apply to --solver monolithic only",
                          source, "solver")
