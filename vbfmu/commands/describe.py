"""``vbfmu describe [TYPE] [--markdown]``: the registered vehicle types, their parameters
(units, bounds, defaults), DOFs, contacts and sketches, from the registry."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "describe", help="the registered vehicle types and their parameters",
        description="Print every registered vehicle type (or one) with its parameters, "
                    "units, bounds, defaults, DOFs, contacts and sketch, from the registry.",
        epilog="example: vbfmu describe quarter_car")
    p.add_argument("type", nargs="?", default=None, help="one vehicle type")
    p.add_argument("--markdown", action="store_true",
                   help="print the Markdown block of docs/models.md")
    p.add_argument("--update", metavar="FILE", default=None,
                   help="rewrite the generated block of FILE (docs/models.md)")


def run(args: argparse.Namespace) -> int:
    from ..describe import update_file, vehicle_markdown, vehicles_markdown
    from ..errors import ConfigError
    from ..vehicles import vehicle_type

    if args.update:
        changed = update_file(args.update)
        print(f"{args.update}: {'updated' if changed else 'up to date'}")
        return 0
    if args.type is not None:
        try:
            vt = vehicle_type(args.type)
        except ValueError as exc:
            raise ConfigError(str(exc), None, "type") from None
        print(vehicle_markdown(vt), end="")
        return 0
    from ..vehicles import VEHICLES

    print(vehicles_markdown() if args.markdown else "\n".join(
        vehicle_markdown(VEHICLES[n]) for n in sorted(VEHICLES)))
    return 0
