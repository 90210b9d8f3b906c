"""Command-line interface: ``vbfmu <command> ...``.

Each command lives in ``vbfmu/commands/<name>.py`` with two functions,
``register(subparsers)`` (adds its parser) and ``run(args) -> int``. Errors a user can
act on (:class:`~vbfmu.errors.VbfmuError`) become one line on stderr and a non-zero exit:
2 for bad input (ConfigError), 1 for a failed run; never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .errors import ConfigError, VbfmuError

#: command name -> module under vbfmu.commands, in --help order
COMMANDS = {
    "demo": "demo",
    "derive": "derive",
    "modal": "modal",
    "build": "build",
    "export-ssp": "export_ssp",
    "run": "run",
    "compare": "compare",
    "convergence": "convergence",
    "sweep": "sweep",
    "study": "study",
    "describe": "describe",
}


def _parser() -> tuple[argparse.ArgumentParser, dict]:
    p = argparse.ArgumentParser(
        prog="vbfmu",
        description="Vehicle-bridge interaction and vehicle vibration on FMI 2.0 "
        "co-simulation.",
    )
    p.add_argument("--version", action="version", version=f"vbfmu {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    modules = {}
    for name, mod in COMMANDS.items():
        try:
            m = importlib.import_module(f"vbfmu.commands.{mod}")
        except ModuleNotFoundError as exc:
            if exc.name == f"vbfmu.commands.{mod}":
                continue  # command not available in this build
            raise
        m.register(sub)
        modules[name] = m
    return p, modules


def main(argv=None) -> int:
    """Entry point of the ``vbfmu`` console script."""
    import os

    os.environ.setdefault("MPLBACKEND", "Agg")  # the commands write figures to files
    parser, modules = _parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    try:
        return int(modules[args.command].run(args) or 0)
    except ConfigError as exc:
        print(f"vbfmu: error: {exc}", file=sys.stderr)
        return 2
    except VbfmuError as exc:
        print(f"vbfmu: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("vbfmu: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
