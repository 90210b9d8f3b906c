"""Test hooks: where a command has got to, for tests that send real signals at a moment.

With ``VBFMU_TEST_MARKERS=<file>`` in the environment, :func:`reached` appends the stage's
name to that file (one line each); with ``VBFMU_TEST_PAUSE=<stage>:<seconds>`` it then
waits there that long (a signal arriving meanwhile is handled as anywhere else). Without
those variables it does nothing. Stages: ``start``, ``loaded``, ``fmu-build``,
``fmu-load`` (between unzipping an FMU and instantiating it), ``stepping`` (the
co-simulation loop runs), ``solving`` (the monolithic solver runs), ``writing``.
"""

from __future__ import annotations

import os
import time


def enabled() -> bool:
    return bool(os.environ.get("VBFMU_TEST_MARKERS"))


def reached(stage: str) -> None:
    path = os.environ.get("VBFMU_TEST_MARKERS")
    if not path:
        return
    with open(path, "a") as fh:
        fh.write(stage + "\n")
    pause = os.environ.get("VBFMU_TEST_PAUSE", "")
    name, _, secs = pause.partition(":")
    if name == stage:
        end = time.monotonic() + float(secs or 1.0)
        while time.monotonic() < end:
            time.sleep(0.01)
