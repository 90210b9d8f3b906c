"""Timing helper shared by the benchmark scripts."""

from __future__ import annotations

import time

import numpy as np


def best_of(fn, repeat: int) -> tuple[float, object]:
    """Smallest wall time of ``repeat`` calls of ``fn()`` [s], and the last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def machine_load() -> str:
    """The 1-minute load average and the core count, printed beside every benchmark's
    figures (this machine is shared: figures are ratios measured in one run)."""
    import os

    return f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
