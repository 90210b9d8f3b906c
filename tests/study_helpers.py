"""Shared pieces of the study tests: a small, fast study experiment, free ports, and
the comparison of two result tables."""

from __future__ import annotations

import socket
import sys
from pathlib import Path

#: a sprung mass over a two-mode beam, 5 speeds x 8 damping ratios = 40 runs of ~0.08 s
FAST_STUDY = """\
name: fast_study
vehicle: {type: sprung_mass, m: 1000.0, k: 4.0e+5, c: 2000.0, speed: 20.0}
bridge: {L: 20.0, rho: 1000.0, EI: 1.0e+9, n_modes: 2, support: simply-supported,
         basis: sine}
options: {gravity: true}
study:
  axes:
    vehicle.speed: {start: 20.0, stop: 60.0, num: 5}
    bridge.damping_ratio: {start: 0.0, stop: 0.07, num: 8}
  responses: [w_mid, contact_force, comfort]
  window: exit
  free_vibration: 4.0
  points_per_period: 40
  rtol: 1.0e-9
"""

#: columns that differ between two runs of the same study (timing, placement)
VOLATILE = ("wall_time_s", "worker")

BIN = Path(sys.executable).parent


def write_fast_study(folder, text: str = FAST_STUDY) -> Path:
    p = Path(folder) / "fast_study.yaml"
    p.write_text(text)
    return p


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def table(path):
    """The study table at ``path`` without the volatile columns (a pyarrow Table)."""
    import pyarrow.parquet as pq

    t = pq.read_table(path)
    return t.drop([c for c in VOLATILE if c in t.column_names])


def assert_same_table(a, b):
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for c in a.column_names:
        assert a.column(c).to_pylist() == b.column(c).to_pylist() or (
            _same_with_nan(a.column(c).to_pylist(), b.column(c).to_pylist())), c


def _same_with_nan(x, y):
    import math

    return len(x) == len(y) and all(
        u == v or (isinstance(u, float) and isinstance(v, float) and math.isnan(u)
                   and math.isnan(v)) for u, v in zip(x, y, strict=True))


def crashing_batch(payload):
    """:func:`vbfmu.study.engine.run_batch`, except that a batch holding a run at
    ``vehicle.speed == 30.0`` and ``bridge.damping_ratio == 0.0`` kills its worker process
    (a hard crash: no exception, no row)."""
    import os

    from vbfmu.study.engine import run_batch

    if any(a.get("vehicle.speed") == 30.0 and a.get("bridge.damping_ratio") == 0.0
           for _, _, a in payload[-1]):
        os._exit(3)
    return run_batch(payload)
