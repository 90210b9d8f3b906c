"""The SSP archive: a zip file with ``SystemStructure.ssd`` at its root and the FMUs and
parameter sets under ``resources/``. Written atomically (a temporary file in the same
folder, renamed when complete), so a failed export leaves no partial ``.ssp``."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path


def write_archive(dest, members: dict) -> Path:
    """Write the zip ``dest`` from ``members`` (archive name -> bytes, or a Path whose
    file is copied); the SSD first, as tools that sniff the file expect.

    Raises
    ------
    OSError
        The folder cannot be written (nothing is left behind).
    """
    dest = Path(dest)
    tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in members.items():
                if isinstance(data, Path):
                    z.write(data, name)
                else:
                    z.writestr(name, data)
        os.replace(tmp, dest)
    finally:
        if tmp.exists():
            tmp.unlink()
    return dest
