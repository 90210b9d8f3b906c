"""``vbfmu compare EXPERIMENT.yaml``: co-simulation against the monolithic solver.

Runs both solvers on the same scenario, prints per channel the peak, the maximum absolute
error, that error relative to the channel's peak and the relative L2 error, writes
``DIR/compare.json`` and overlay plots, and exits with status 1 when an error exceeds the
experiment's ``compare.tolerance`` (max abs error relative to the channel's peak; keys are
channel names or shell patterns such as ``vehicle.*``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "compare",
        help="run co-simulation and monolithic solver, report errors, check tolerances",
        description=(
            "Run the experiment by co-simulation and by the monolithic solver, print per "
            "channel max abs error, error relative to the peak and relative L2 error, write "
            "DIR/compare.json and overlay plots. Exit status 1 when an error exceeds the "
            "YAML's compare.tolerance (relative to the channel's peak)."),
        epilog="example: vbfmu compare experiments/seed_bridge.yaml",
    )
    p.add_argument("experiment", help="experiment YAML file")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default results/<name>/compare/)")
    add_master_overrides(p)
    p.add_argument("--rtol", type=float, default=None,
                   help="monolithic relative tolerance (default monolithic.rtol)")
    p.add_argument("--atol", type=float, default=None,
                   help="monolithic absolute tolerance (default monolithic.atol)")
    p.add_argument("--fmu-dir", default="fmus", help="FMU build/cache directory")
    p.add_argument("--all", action="store_true",
                   help="print every channel, not only those with a tolerance")
    p.add_argument("--no-plots", action="store_true", help="skip the overlay plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_master_overrides(p) -> None:
    """Options shared by compare and convergence that override the YAML."""
    p.add_argument("--step", type=float, default=None, help="override master.step [s]")
    p.add_argument("--algorithm", default=None,
                   choices=("gauss-seidel", "jacobi", "iterative"),
                   help="override master.algorithm")
    p.add_argument("--extrapolation", type=int, default=None, choices=(0, 1, 2),
                   help="override master.extrapolation")
    p.add_argument("--t-end", type=float, default=None, help="override time.t_end [s]")


def overridden(exp, args):
    """The experiment with the command-line overrides applied (validated again)."""
    from ..cosim.overrides import with_overrides

    upd = {}
    for opt, key in (("step", "master.step"), ("algorithm", "master.algorithm"),
                     ("extrapolation", "master.extrapolation"), ("t_end", "time.t_end")):
        v = getattr(args, opt, None)
        if v is not None:
            upd[key] = v
    return with_overrides(exp, upd) if upd else exp


def run(args: argparse.Namespace) -> int:
    from ..analysis.compare import compare_results
    from ..config import load_experiment
    from ..cosim import run_cosim
    from ..errors import VbfmuError
    from ..monolithic import solve_monolithic
    from ..plots.compare import plot_overlay
    from ..results import write_json
    from ..scenario import build_scenario

    exp = overridden(load_experiment(args.experiment), args)
    sc = build_scenario(exp)
    out = Path(args.out) if args.out else Path("results") / sc.name / "compare"
    ref = solve_monolithic(sc, exp.monolithic, rtol=args.rtol, atol=args.atol)
    if not ref.success:
        raise VbfmuError(f"monolithic solver {ref.status}: {ref.message}")
    cos = run_cosim(sc, exp.master, fmu_dir=args.fmu_dir,
                    progress=False if args.quiet else None)
    if not cos.success:
        raise VbfmuError(f"co-simulation {cos.status}: {cos.message}")
    cmp = compare_results(cos, ref, exp.compare.tolerance, exp.source)
    rows, tol = cmp.rows, cmp.tolerance
    shown = rows if (args.all or not tol) else [r for r in rows if r["tolerance"] is not None]
    m = exp.master
    head = (f"{sc.name}: co-simulation ({m.algorithm}, h = {m.step:g} s, extrapolation "
            f"{m.extrapolation}) vs monolithic ({exp.monolithic.method}, rtol "
            f"{ref.info['error_control']['rtol']:g})")
    print(head)
    print(f"{'channel':<24}{'peak':>12}{'max abs err':>14}{'err/peak':>11}{'rel L2':>11}"
          f"{'tolerance':>11}  result")
    for r in shown:
        t = "" if r["tolerance"] is None else f"{r['tolerance']:.1e}"
        verdict = "" if r["pass"] is None else ("ok" if r["pass"] else "EXCEEDED")
        print(f"{r['channel']:<24}{r['peak']:>12.4e}{r['max_abs']:>14.3e}"
              f"{r['rel_peak']:>11.2e}{r['rel_l2']:>11.2e}{t:>11}  {verdict}")
    out.mkdir(parents=True, exist_ok=True)
    files = [write_json(out / "compare.json", {
        "experiment": sc.name, "source": exp.source, "master": dataclasses.asdict(m),
        "monolithic": ref.info.get("error_control"),
        "wall_time_s": {"cosim": cos.info.get("wall_time_s"),
                        "monolithic": ref.info.get("wall_time_s")},
        "channels": rows, "passed": cmp.passed})]
    if not args.no_plots:
        plot_names = [r["channel"] for r in rows if r["tolerance"] is not None] or \
            [r["channel"] for r in rows
             if r["channel"].startswith("vehicle.") or r["channel"] == "bridge.w_mid"][:6]
        files.append(plot_overlay(cos, ref, plot_names, out / "compare.png", tol, head,
                                  sc.vehicle.dof_units))
    print("wrote " + ", ".join(str(f) for f in files))
    worst = cmp.worst()
    if worst is not None:
        w = cmp.row(worst)
        print(f"vbfmu: error: {len(cmp.failed)} channel(s) exceed compare.tolerance, worst "
              f"{worst}: {w['rel_peak']:.3g} of its peak > {tol[worst]:g}", file=sys.stderr)
        return 1
    return 0
