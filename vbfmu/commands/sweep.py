"""``vbfmu sweep EXPERIMENT.yaml [--out DIR] [--jobs N]``: speed sweep with dynamic
amplification factors.

Runs the monolithic solver at every speed of the experiment's ``sweep`` section and writes
``DIR/sweep.csv`` (one row per speed: speed, alpha, static and dynamic maxima, DAFs, peak
vehicle accelerations, status), ``DIR/summary.json`` and ``DIR/daf_vs_speed.png``.
Exit status: 0 success, 1 a run did not succeed (files still written and marked), 2 bad
input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="speed sweep: dynamic amplification factors vs speed",
        description=(
            "Run the crossing at every speed of the experiment's 'sweep.speeds' with the "
            "monolithic solver and divide the peaks by the quasi-static response to the "
            "same loads (vehicle weights with options.gravity, or moving forces), computed "
            "from the bridge stiffness alone. Writes DIR/sweep.csv (speed_m_s, alpha = "
            "v / (2 f1 L), static and dynamic maxima, DAF_w_mid, DAF_w_contact, "
            "DAF_F_<contact>, peak accelerations), DIR/summary.json and "
            "DIR/daf_vs_speed.png with the critical speeds v_cr,k = 2 f_k L / k marked. "
            "DIR defaults to results/<experiment name>_sweep/ (results/<name>/ when the name "
            "already ends in 'sweep')."
        ),
        epilog="example: vbfmu sweep experiments/fryba_moving_force_sweep.yaml --jobs 2",
    )
    p.add_argument("experiment", help="experiment YAML file with a 'sweep' section")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default results/<name>_sweep/)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="worker processes, one speed each (default 1)")
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    p.add_argument("--quiet", action="store_true", help="no progress and no report")


def run(args: argparse.Namespace) -> int:
    from ..analysis.sweep import sweep_experiment
    from ..config import load_experiment
    from ..errors import ConfigError

    if args.jobs < 1:
        raise ConfigError(f"must be >= 1, got {args.jobs}", None, "--jobs")
    exp = load_experiment(args.experiment)
    name = exp.name if exp.name.endswith("sweep") else f"{exp.name}_sweep"
    out = Path(args.out) if args.out else Path("results") / name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the output directory: {exc.strerror or exc}",
                          str(out), "--out") from None

    def progress(r):
        if not args.quiet:
            daf = r.get("DAF_w_mid", float("nan"))
            print(f"  v = {r['speed_m_s']:8.3f} m/s  alpha = {r['alpha']:.4f}  "
                  f"DAF_w_mid = {daf:.4f}  {r['status']}  ({r['wall_time_s']:.2f} s)",
                  flush=True)

    result = sweep_experiment(exp, jobs=args.jobs, progress=progress)
    try:
        paths = result.write(out, plots=not args.no_plots)
    except OSError as exc:
        raise ConfigError(f"cannot write the outputs: {exc.strerror or exc}", str(out),
                          "--out") from None
    if not args.quiet:
        for k, m in result.summary()["maxima"].items():
            print(f"max {k} = {m['max']:.4g} at v = {m['speed_m_s']:.4g} m/s "
                  f"(alpha = {m['alpha']:.3f})")
        print("wrote " + ", ".join(str(p) for p in paths))
    if not result.success:
        bad = ", ".join(f"{r['speed_m_s']:g} m/s ({r['status']}: {r['message']})"
                        for r in result.rows if r["status"] != "success")
        print(f"vbfmu: error: sweep runs not successful: {bad}", file=sys.stderr)
        return 1
    return 0
