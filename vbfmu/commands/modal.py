"""``vbfmu modal EXPERIMENT.yaml --out DIR``: modal analysis and frequency response.

Seed Task 1 (1b-1d) for the experiment's vehicle on rigid ground: the proportional-damping
test, damped modes (state matrix), undamped modes and their orthogonality, and the
steady-state response of every DOF to the sine road over the experiment's grid.
"""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "modal",
        help="modal analysis and sine-road frequency response of a vehicle",
        description=(
            "Modal analysis of the experiment's vehicle on rigid ground (proportional-"
            "damping test C M^-1 K = K M^-1 C, damped eigenpairs of the state matrix with "
            "natural frequency and damping ratio, undamped unit-norm and mass-normalized "
            "modes with v_i^T M v_j and v_i^T K v_j) and the amplitude and phase "
            "(x = A sin(omega t + phi)) of every DOF driven over the road y0 sin(x / Lr), "
            "on the experiment's omega or speed grid (omega = v / Lr). Needs the sections "
            "'road' (profile: sine) and 'frequency_response'. Writes DIR/summary.json, "
            "DIR/frf.csv and PNG plots; prints a short report."
        ),
        epilog="example: vbfmu modal experiments/halfcar_seed.yaml --out results/halfcar_seed",
    )
    p.add_argument("experiment", help="experiment YAML file")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--method", choices=("modal", "direct"), default="modal",
                   help="frequency-response solver: modal expansion of the state matrix "
                        "(default, falls back to direct if ill-conditioned) or one batched "
                        "complex solve")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="do not print the report")


def run(args: argparse.Namespace) -> int:
    from ..analysis.report import run_study, text_report, write_outputs
    from ..config import load_experiment
    from ..errors import ConfigError

    exp = load_experiment(args.experiment)
    study = run_study(exp, method=args.method)
    try:
        paths = write_outputs(study, args.out, plots=not args.no_plots)
    except OSError as exc:
        raise ConfigError(f"cannot write the outputs: {exc.strerror or exc}", args.out,
                          "--out") from None
    if not args.quiet:
        print(text_report(study), end="")
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0
