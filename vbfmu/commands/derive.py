"""``vbfmu derive halfcar``: equations of motion derived symbolically from the energies."""

from __future__ import annotations

import argparse

MODELS = ("halfcar",)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "derive",
        help="derive a model's M, C, K and forcing from its energies (sympy)",
        description=(
            "Write the kinetic energy T, potential energy V and Rayleigh dissipation R of "
            "the model, apply Lagrange's equations symbolically, linearize about the static "
            "equilibrium and print M, C, K and the road forcing f (M q'' + C q' + K q = f). "
            "Plain text by default; --latex prints LaTeX instead."
        ),
        epilog="example: vbfmu derive halfcar --latex",
    )
    p.add_argument("model", choices=MODELS, help="model to derive (halfcar: seed Task 1)")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")


def run(args: argparse.Namespace) -> int:
    from ..halfcar.derivation import derive

    d = derive()
    print(d.latex() if args.latex else d.text(), end="")
    return 0
