"""``vbfmu convergence EXPERIMENT.yaml --steps ...``: order of convergence of the master.

For every algorithm and extrapolation order asked for, runs the co-simulation at each
communication step, measures the error of the chosen channels against the monolithic
solver at a tight tolerance (max abs error relative to the channel's peak), prints the
measured order (least-squares slope of log error against log h) and draws the log-log
plot. Expected: order p + 1 for extrapolation order p (1 for a zero-order hold, 2 with
the FMU rates).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "convergence",
        help="measured order of convergence of the co-simulation in the step h",
        description=(
            "Run the co-simulation at each --steps value per algorithm and extrapolation "
            "order, compare with the monolithic solver at a tight tolerance, print the "
            "measured order and write DIR/convergence.{csv,json,png}."),
        epilog="example: vbfmu convergence experiments/seed_bridge.yaml "
               "--steps 4e-3 2e-3 1e-3 --t-end 2",
    )
    p.add_argument("experiment", help="experiment YAML file")
    p.add_argument("--steps", type=float, nargs="+", default=None, metavar="H",
                   help="communication steps [s] (default: 4h, 2h, h with h = master.step)")
    p.add_argument("--algorithms", nargs="+", default=None,
                   choices=("gauss-seidel", "jacobi", "iterative"),
                   help="algorithms (default: master.algorithm)")
    p.add_argument("--orders", type=int, nargs="+", default=[0, 1], choices=(0, 1, 2),
                   help="extrapolation orders (default 0 1)")
    p.add_argument("--channels", nargs="+", default=None,
                   help="channels or patterns to measure (default: compare.tolerance keys)")
    p.add_argument("--t-end", type=float, default=None, help="override time.t_end [s]")
    p.add_argument("--rtol", type=float, default=1e-12,
                   help="monolithic reference relative tolerance (default 1e-12)")
    p.add_argument("--atol", type=float, default=1e-15,
                   help="monolithic reference absolute tolerance (default 1e-15)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default results/<name>/convergence/)")
    p.add_argument("--fmu-dir", default="fmus", help="FMU build/cache directory")
    p.add_argument("--no-plots", action="store_true", help="skip the log-log plot")


def run(args: argparse.Namespace) -> int:
    from ..analysis.compare import resolve_tolerances
    from ..analysis.convergence import convergence_study
    from ..config import load_experiment
    from ..cosim.overrides import with_overrides
    from ..errors import ConfigError, VbfmuError
    from ..monolithic import solve_monolithic
    from ..plots.convergence import plot_convergence
    from ..results import write_json
    from ..scenario import build_scenario

    exp = load_experiment(args.experiment)
    if args.t_end is not None:
        exp = with_overrides(exp, {"time.t_end": args.t_end})
    steps = sorted(args.steps or [4 * exp.master.step, 2 * exp.master.step, exp.master.step],
                   reverse=True)
    if any(not (h > 0) for h in steps) or len(set(steps)) < 2:
        raise ConfigError("--steps needs at least two different positive steps [s]",
                          exp.source, "master.step")
    algorithms = args.algorithms or [exp.master.algorithm]
    sc = build_scenario(exp)
    ref = solve_monolithic(sc, exp.monolithic, rtol=args.rtol, atol=args.atol)
    if not ref.success:
        raise VbfmuError(f"monolithic reference {ref.status}: {ref.message}")
    names = list(ref.channels)
    if args.channels:
        chosen = list(resolve_tolerances({c: 1.0 for c in args.channels}, names, exp.source))
    elif exp.compare.tolerance:
        chosen = list(resolve_tolerances(dict(exp.compare.tolerance), names, exp.source))
    else:
        chosen = [k for k in names if k.startswith("vehicle.") and not k.endswith("_dot")]
        chosen += ["bridge.w_mid"] if "bridge.w_mid" in names else []
    print(f"{sc.name}: error = max |cosim - monolithic| / peak over {', '.join(chosen)}; "
          f"reference rtol {args.rtol:g}")
    study = convergence_study(exp, steps, algorithms, args.orders, ref, chosen, args.fmu_dir)
    table = study.table()
    head = "".join(f"{f'h={h:g}':>12}" for h in study.steps)
    print(f"{'algorithm':<14}{'order':>6}{head}{'measured':>10}{'expected':>10}")
    for (alg, p), (errs, order, _) in table.items():
        cells = "".join(f"{e:>12.3e}" if np.isfinite(e) else f"{'unstable':>12}"
                        for e in errs)
        print(f"{alg:<14}{p:>6}{cells}{order:>10.2f}{p + 1:>10d}")
    out = Path(args.out) if args.out else Path("results") / sc.name / "convergence"
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "convergence.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(study.rows[0]))
        w.writeheader()
        w.writerows(study.rows)
    summary = {"experiment": sc.name, "steps": study.steps, "channels": chosen,
               "reference": {"rtol": args.rtol, "atol": args.atol},
               "results": study.summary()}
    files = [csv_path, write_json(out / "convergence.json", summary)]
    if not args.no_plots:
        files.append(plot_convergence(study.steps, table, out / "convergence.png", sc.name))
    print("wrote " + ", ".join(str(f) for f in files))
    return 0
