"""``vbfmu run EXPERIMENT.yaml [--solver cosim|monolithic] [--out DIR]``: run one experiment;
``vbfmu run SYSTEM.ssp``: run the system of an SSP archive (``vbfmu export-ssp``'s, or
another tool's with vbfmu FMUs) with vbfmu's master, wired and parametrized as its SSD and
parameter sets say (docs/ssp.md).

Writes ``DIR/results.csv`` (time-first named channels, the same columns for both solvers),
``DIR/summary.json`` (solver, status, wall time, counters, peaks, DAF) and the plots, all
into a temporary folder renamed to DIR at the end (docs/cli.md). Exit status: 0 success,
1 the run failed or stopped early (files are marked so), 2 bad input (nothing done),
130/143 interrupted by SIGINT/SIGTERM (the partial result is written and marked).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import (
    add_overwrite,
    add_progress,
    exit_status,
    monolithic_settings,
    progress_choice,
    result_dir,
)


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
    add_overwrite(p)
    add_progress(p)
    p.add_argument("--quiet", action="store_true", help="no progress and no report")


def channel_names(scenario) -> list[str]:
    """The result channels of ``scenario`` (as both solvers write them), without a run."""
    import numpy as np

    from ..channels import make_channels

    t = np.array([scenario.t_start])
    n = scenario.bridge.n if scenario.bridge is not None else 0
    nv = scenario.vehicle.nv
    q = np.zeros((1, n)) if n else None
    return list(make_channels(scenario, t, q, q, np.zeros((1, nv)), np.zeros((1, nv))))


def run(args: argparse.Namespace) -> int:
    from ..output import write_run

    if str(args.experiment).lower().endswith(".ssp"):
        result, scenario, paths = _run_ssp(args, write_run)
    else:
        result, scenario, paths = _run_experiment(args, write_run)
    if not args.quiet:
        c = result.counters
        counters = ", ".join(f"{k} {v}" for k, v in c.items())
        wall = result.info.get("wall_time_s")
        wall_s = f" in {wall:.3g} s" if isinstance(wall, float) else ""
        print(f"{scenario.name}: {result.solver} {result.status}{wall_s} ({counters})")
        print("wrote " + ", ".join(str(p) for p in paths))
        spent = result.info.get("writing_s", {})
        if spent.get("figures", 0.0) + spent.get("comfort", 0.0) > 0.5:
            print(f"(writing took figures {spent['figures']:.1f} s, ride comfort "
                  f"{spent['comfort']:.1f} s; --no-plots skips the figures)")
    return exit_status(result)


def _run_experiment(args, write_run):
    from .. import _markers
    from ..analysis.compare import resolve_tolerances
    from ..config import load_experiment
    from ..errors import VbfmuError
    from ..scenario import build_scenario

    exp = load_experiment(args.experiment)
    solver = args.solver or exp.solver
    scenario = build_scenario(exp)
    resolve_tolerances(dict(exp.compare.tolerance), channel_names(scenario), exp.source)
    _markers.reached("loaded")
    progress = progress_choice(args)
    if solver == "monolithic":
        from ..monolithic import solve_monolithic
        from ..sizing import check_monolithic

        if args.backend is not None:
            from ..errors import ConfigError

            raise ConfigError("--backend applies to --solver cosim only", exp.source,
                              "solver")
        settings = monolithic_settings(exp, args.rtol, args.atol, args.method)
        check_monolithic(scenario, settings.method)
        out = result_dir(args.out or Path("results") / scenario.name, args, "run").prepare()
        with out:
            result = solve_monolithic(scenario, settings, progress=progress)
            paths = _write(out, result, scenario, args, write_run)
    else:
        _no_monolithic_flags(args, exp.source)
        try:
            from ..cosim import run_cosim
        except ImportError as exc:
            raise VbfmuError(f"co-simulation solver not available ({exc}); "
                             "use --solver monolithic") from None
        from ..fmu import resolve_backend
        from ..outdir import check_writable_dir
        from ..sizing import check_cosim

        backend = args.backend or exp.fmu.backend
        if backend != "inprocess":
            backend = resolve_backend(backend)
            check_writable_dir(args.fmu_dir, "--fmu-dir")
        check_cosim(scenario, exp.master.step, backend)
        out = result_dir(args.out or Path("results") / scenario.name, args, "run").prepare()
        with out:
            result = run_cosim(scenario, exp.master, backend=backend, progress=progress,
                               fmu_dir=args.fmu_dir)
            paths = _write(out, result, scenario, args, write_run)
    return result, scenario, paths


def _run_ssp(args, write_run):
    """``vbfmu run X.ssp``: results/X/ (not the experiment's folder: compare both)."""
    from ..config.experiment import folder_name_problem
    from ..errors import ConfigError
    from ..ssp import run_ssp

    path = Path(args.experiment)
    if path.is_dir() or not path.is_file():
        raise ConfigError("is a folder, not an SSP archive" if path.is_dir()
                          else "SSP archive file not found", str(path))
    name = path.stem
    why = folder_name_problem(name)
    if why is not None and args.out is None:
        raise ConfigError(f"the file name {name!r} cannot name the result folder ({why}); "
                          "give --out", str(path))
    solver = args.solver or "cosim"
    mono = None
    if solver == "cosim":
        _no_monolithic_flags(args, str(path))
    else:
        mono = monolithic_settings(None, args.rtol, args.atol, args.method)
    out = result_dir(args.out or Path("results") / name, args, "run").prepare()
    with out:
        result = run_ssp(path, solver, progress=progress_choice(args), monolithic=mono)
        scenario = result.scenario
        paths = _write(out, result, scenario, args, write_run)
    return result, scenario, paths


def _no_monolithic_flags(args, source) -> None:
    if any(v is not None for v in (args.rtol, args.atol, args.method)):
        from ..errors import ConfigError

        raise ConfigError("--rtol/--atol/--method apply to --solver monolithic only",
                          source, "solver")


def _write(out, result, scenario, args, write_run):
    """Write the run into the temporary folder and move it into place; the final paths."""
    from .. import _markers

    _markers.reached("writing")
    timing: dict = {}
    tmp_paths = write_run(result, scenario, out.tmp, plots=not args.no_plots, timing=timing)
    final = [out.final(p) for p in tmp_paths]
    out.commit(result.status)
    result.info["writing_s"] = timing
    return final
