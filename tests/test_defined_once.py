"""Physics defined once: the contact kinematics, the tyre law and the bridge's modal
decomposition each have one implementation in the package (code, not docs, searched)."""

from __future__ import annotations

import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted([*ROOT.joinpath("vbfmu").rglob("*.py"), *ROOT.joinpath("models").rglob("*.py")])


def _code(path: Path) -> str:
    """The file's code with strings and comments blanked out."""
    out = []
    toks = tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
    for tok in toks:
        if tok.type in (tokenize.STRING, tokenize.COMMENT):
            continue
        if tok.type == getattr(tokenize, "FSTRING_START", -1):
            continue
        out.append(tok.string)
    return " ".join(out)


CODE = {p.relative_to(ROOT).as_posix(): _code(p) for p in SOURCES}


@pytest.mark.parametrize("what, pattern, home", [
    # contact j at x_ref0 + offset_j + v t
    ("contact kinematics", r"x_ref0 \+", {"vbfmu/physics/contact.py"}),
    # F = P - k (S u - w) - c (S u' - w'): the only place k and c of the tires meet S
    ("tyre law", r"\b[kc]\w* \[ : , None \] \* [\w.\s]*\bS\b|\b(k|c)_tire \* \(",
     {"vbfmu/physics/vehicle.py"}),
    # the generalized eigenproblem of the bridge (K_b v = lambda M_b v)
    ("bridge modal decomposition", r"generalized_eigh \(", {"vbfmu/physics/bridge.py"}),
    # what a contact moving at v sees of the road (r, v r', v^2 r''): everyone else asks
    # the profile's motion()
    ("road motion", r"\. (slope|curvature) \(", {"vbfmu/physics/road.py"}),
])
def test_defined_once(what, pattern, home):
    hits = {f for f, code in CODE.items() if re.search(pattern, code)}
    assert hits == home, f"{what} written in {sorted(hits)}"
