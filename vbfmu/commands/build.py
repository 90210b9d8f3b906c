"""``vbfmu build [EXPERIMENT.yaml] [--out fmus] [--backend native|pythonfmu]``: build the
FMUs an experiment needs.

Writes ``<out>/vehicle_<type>.fmu`` and, with a bridge,
``<out>/bridge_<support>_<basis>_n<modes>_nc<contacts>.fmu`` (native FMUs:
``..._native.fmu``); FMUs that are up to date (same model and physics sources, same
structural choices) are reused.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: the experiment built when none is given
SEED_EXPERIMENT = Path(__file__).resolve().parents[2] / "experiments" / "seed_bridge.yaml"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "build",
        help="build the car and bridge FMUs of an experiment (native or pythonfmu)",
        description=(
            "Build the FMI 2.0 co-simulation FMUs of an experiment: the vehicle and, if the "
            "experiment has one, the bridge (structural choices - vehicle type, number of "
            "modes, support, basis, number of contacts - go into the file name). An FMU "
            "whose model, bundled physics and structure are unchanged is reused unless "
            "--force. Native FMUs (C) need nothing at run time; pythonfmu FMUs need Python "
            "with numpy."
        ),
        epilog="example: vbfmu build experiments/seed_bridge.yaml --out fmus",
    )
    p.add_argument("experiment", nargs="?", default=None,
                   help=f"experiment YAML file (default: {SEED_EXPERIMENT.name})")
    p.add_argument("--out", default="fmus", metavar="DIR", help="output folder (default: fmus)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--backend", default=None, choices=("auto", "native", "pythonfmu"),
                   help="FMU backend (default: the experiment's fmu.backend, 'auto': native "
                        "when a C compiler is installed, else pythonfmu); native FMUs are "
                        "named <name>_native.fmu")


def run(args: argparse.Namespace) -> int:
    from ..config import load_experiment
    from ..fmu import ensure_fmus
    from ..outdir import check_writable_dir
    from ..scenario import build_scenario

    exp = load_experiment(args.experiment or SEED_EXPERIMENT)
    sc = build_scenario(exp)
    backend = args.backend or exp.fmu.backend
    if backend == "inprocess":
        from ..errors import ConfigError

        raise ConfigError("fmu.backend 'inprocess' builds no FMU files; use --backend",
                          exp.source, "fmu.backend")
    out = check_writable_dir(args.out, "--out")
    before = {p: _stamp(p) for p in out.glob("*.fmu")}
    fmus = ensure_fmus(sc, out, force=args.force, step=exp.master.step, backend=backend)
    for role, path in fmus.items():
        if path is None:
            continue
        state = "up to date" if before.get(path) == _stamp(path) else "built"
        print(f"{role}: {path} ({state})")
    return 0


def _stamp(p: Path):
    """What changes when a file is rewritten (the builds replace files atomically)."""
    st = p.stat()
    return st.st_ino, st.st_mtime_ns, st.st_size
