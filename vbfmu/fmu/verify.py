"""Is an FMU file still what was built? Checked before every use of a cached FMU.

At build time :func:`record_hash` writes the sha256 of the whole file beside it
(``.<name>.fmu.sha256``). :func:`verify_fmu` compares the file with it; an FMU without a
recorded hash (built before, or copied in) must pass the zip's own CRC check of every
member and have its model description, and is then adopted (its hash recorded).
A damaged FMU is rebuilt by :func:`vbfmu.fmu.ensure_fmu` with a
:class:`FmuRebuiltWarning`.
"""

from __future__ import annotations

import hashlib
import os
import zipfile
import zlib
from pathlib import Path


class FmuRebuiltWarning(UserWarning):
    """A cached FMU failed its check and was rebuilt."""


def hash_path(fmu) -> Path:
    p = Path(fmu)
    return p.with_name(f".{p.name}.sha256")


def file_hash(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def record_hash(fmu) -> None:
    """Write the FMU's content hash beside it (atomically)."""
    p = hash_path(fmu)
    tmp = p.with_name(p.name + f".{os.getpid()}.tmp")
    tmp.write_text(file_hash(fmu) + "\n")
    os.replace(tmp, p)


def zip_problem(fmu) -> str | None:
    """Why the file is not an intact FMU archive (CRC of every member, a model
    description), or None."""
    try:
        with zipfile.ZipFile(fmu) as z:
            bad = z.testzip()
            if bad is not None:
                return f"damaged: its member {bad} fails the zip CRC check"
            if "modelDescription.xml" not in z.namelist():
                return "damaged: it has no modelDescription.xml"
    except (OSError, zipfile.BadZipFile, EOFError, ValueError, zlib.error) as exc:
        return f"damaged: not a readable zip archive ({' '.join(str(exc).split())})"
    return None


def verify_fmu(fmu) -> str | None:
    """None if ``fmu`` is the file that was built (or, with no hash recorded, an intact
    archive, whose hash is then recorded); else what is wrong."""
    rec = hash_path(fmu)
    try:
        want = rec.read_text().strip()
    except OSError:
        want = None
    if want:
        try:
            got = file_hash(fmu)
        except OSError as exc:
            return f"cannot be read ({exc.strerror})"
        if got != want:
            return ("damaged: its content differs from what was built (sha256 "
                    f"{got[:12]}... instead of {want[:12]}...)")
        return None
    problem = zip_problem(fmu)
    if problem is None:
        try:
            record_hash(fmu)
        except OSError:
            pass
    return problem
