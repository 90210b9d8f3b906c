"""``vbfmu compare EXPERIMENT.yaml``: co-simulation against the monolithic solver.

Runs both solvers on the same scenario, prints per channel the peak, the maximum absolute
error, that error relative to the channel's peak and the relative L2 error, writes
``DIR/compare.json`` and overlay plots, and exits with status 1 when an error exceeds the
experiment's ``compare.tolerance`` (max abs error relative to the channel's peak; keys are
channel names or shell patterns such as ``vehicle.*``).
"""

from __future__ import annotations

import argparse
import fnmatch
import sys
from pathlib import Path

import numpy as np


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


def resolve_tolerances(tolerance: dict, channels, source=None) -> dict[str, float]:
    """Channel -> tolerance from exact names and shell patterns.

    A channel takes the tolerance of its exact name, else of the longest pattern that
    matches it.

    Raises
    ------
    ConfigError
        A key that matches no channel (a typo would otherwise pass silently).
    """
    from ..errors import ConfigError

    out: dict[str, float] = {}
    chosen: dict[str, str] = {}
    for key, tol in tolerance.items():
        hits = [c for c in channels if c == key or fnmatch.fnmatchcase(c, key)]
        if not hits:
            raise ConfigError(f"matches no result channel; channels are "
                              f"{', '.join(channels)}", source, f"compare.tolerance.{key}")
        for c in hits:
            prev = chosen.get(c)
            exact = c == key
            better = prev is None or (exact and prev != c) or (
                prev != c and not exact and len(key) > len(prev))
            if better:
                out[c], chosen[c] = float(tol), key
    return out


def run(args: argparse.Namespace) -> int:
    from ..config import load_experiment
    from ..cosim import run_cosim
    from ..errors import VbfmuError
    from ..monolithic import solve_monolithic
    from ..results import write_json
    from ..scenario import build_scenario

    exp = overridden(load_experiment(args.experiment), args)
    sc = build_scenario(exp)
    out = Path(args.out) if args.out else Path("results") / sc.name / "compare"
    ref = solve_monolithic(sc, rtol=args.rtol, atol=args.atol)
    if not ref.success:
        raise VbfmuError(f"monolithic solver {ref.status}: {ref.message}")
    cos = run_cosim(sc, progress=False if args.quiet else None, fmu_dir=args.fmu_dir)
    if not cos.success:
        raise VbfmuError(f"co-simulation {cos.status}: {cos.message}")
    names = [k for k in cos.channels if k in ref.channels]
    tol = resolve_tolerances(dict(exp.compare.tolerance), names, exp.source)
    err = cos.compare(ref, names)
    peaks = ref.peaks()
    rows = []
    failed = []
    for k in names:
        e = err[k]
        t = tol.get(k)
        ok = None if t is None else bool(e["rel_peak"] <= t)
        if ok is False:
            failed.append(k)
        rows.append({"channel": k, "peak": peaks[k], **e, "tolerance": t, "pass": ok})
    shown = rows if (args.all or not tol) else [r for r in rows if r["tolerance"] is not None]
    m = exp.master
    print(f"{sc.name}: co-simulation ({m.algorithm}, h = {m.step:g} s, extrapolation "
          f"{m.extrapolation}) vs monolithic ({exp.monolithic.method}, rtol "
          f"{ref.info['error_control']['rtol']:g})")
    print(f"{'channel':<24}{'peak':>12}{'max abs err':>14}{'err/peak':>11}{'rel L2':>11}"
          f"{'tolerance':>11}  result")
    for r in shown:
        t = "" if r["tolerance"] is None else f"{r['tolerance']:.1e}"
        verdict = "" if r["pass"] is None else ("ok" if r["pass"] else "EXCEEDED")
        print(f"{r['channel']:<24}{r['peak']:>12.4e}{r['max_abs']:>14.3e}"
              f"{r['rel_peak']:>11.2e}{r['rel_l2']:>11.2e}{t:>11}  {verdict}")
    out.mkdir(parents=True, exist_ok=True)
    files = [write_json(out / "compare.json", {
        "experiment": sc.name, "source": exp.source, "master": m.model_dump(),
        "monolithic": ref.info.get("error_control"),
        "wall_time_s": {"cosim": cos.info.get("wall_time_s"),
                        "monolithic": ref.info.get("wall_time_s")},
        "channels": rows, "passed": not failed})]
    if not args.no_plots:
        plot_names = [r["channel"] for r in rows if r["tolerance"] is not None] or \
            [k for k in names if k.startswith("vehicle.") or k == "bridge.w_mid"][:6]
        files.append(plot_overlay(cos, ref, plot_names, out / "compare.png", tol))
    print("wrote " + ", ".join(str(f) for f in files))
    if failed:
        worst = max(failed, key=lambda k: err[k]["rel_peak"] / tol[k])
        print(f"vbfmu: error: {len(failed)} channel(s) exceed compare.tolerance, worst "
              f"{worst}: {err[worst]['rel_peak']:.3g} of its peak > {tol[worst]:g}",
              file=sys.stderr)
        return 1
    return 0


def plot_overlay(cos, ref, names, path, tol=None) -> Path:
    """Co-simulation over monolithic per channel (left) and the error / peak (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tol = tol or {}
    n = max(1, len(names))
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.4 * n), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 2]})
    for ax, k in zip(axes, names, strict=False):
        r = np.interp(cos.time, ref.time, ref[k])
        ax[0].plot(ref.time, ref[k], "k-", lw=1.6, label="monolithic")
        ax[0].plot(cos.time, cos[k], "C1--", lw=1.0, label="co-simulation")
        ax[0].set_ylabel(k)
        peak = float(np.max(np.abs(ref[k]))) or 1.0
        e = np.abs(cos[k] - r) / peak
        pos = e[e > 0]
        floor = max(1e-16, float(np.percentile(pos, 2)) / 10) if pos.size else 1e-16
        ax[1].semilogy(cos.time, np.maximum(e, floor), "C3-", lw=0.8)
        ax[1].set_ylim(bottom=floor)
        if k in tol:
            ax[1].axhline(tol[k], color="k", ls=":", lw=1, label="tolerance")
            ax[1].set_ylim(top=max(ax[1].get_ylim()[1], 3 * tol[k]))
            ax[1].legend(loc="lower right", fontsize=8)
        ax[1].set_ylabel("|error| / peak")
    axes[0][0].legend(loc="upper right", fontsize=8)
    axes[-1][0].set_xlabel("time [s]")
    axes[-1][1].set_xlabel("time [s]")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
