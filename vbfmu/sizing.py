"""How big a run is before it runs: output samples, steps, memory and wall time.

A run whose estimate exceeds the memory this machine has free (half of it) or
:func:`max_hours` of wall time is refused up front with a
:class:`~vbfmu.errors.ConfigError` that gives the estimate and names the key to change.
The estimates are deliberately on the low side (a run refused is one that could not have
finished); the per-step costs were measured on a 2-core machine (README, "Speed").

``VBFMU_MAX_HOURS`` (default 1) sets the wall-time limit.
"""

from __future__ import annotations

import math
import os

import numpy as np

from .errors import ConfigError

#: bytes kept per output sample and channel (result arrays, solver states, CSV rows)
BYTES_PER_VALUE = 8 * 4
#: bytes kept per communication point of a co-simulation (grid arrays and lists)
BYTES_PER_POINT = 120
#: seconds per co-simulation step, by FMU backend (the slowest measured, rounded down)
COSIM_STEP_S = {"native": 10e-6, "pythonfmu": 200e-6, "inprocess": 500e-6}
#: right-hand-side evaluations per radian of the fastest mode, by monolithic method
EVALS_PER_RADIAN = {"DOP853": 6.0, "RK45": 6.0, "Radau": 3.0, "LSODA": 3.0}


def max_hours() -> float:
    try:
        return float(os.environ.get("VBFMU_MAX_HOURS", "1"))
    except ValueError:
        return 1.0


def available_memory() -> int:
    """Bytes of memory available to a new allocation (MemAvailable; else free pages)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def _bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} B"


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.3g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    if s < 3 * 86400:
        return f"{s / 3600:.3g} h"
    return f"{s / 86400:.3g} days"


def check_output_size(t_start: float, t_end: float, dt: float, n_channels: int,
                      source=None, end_key: str = "time.t_end") -> int:
    """Refuse an output grid too large for memory; returns the number of samples.

    Called before the grid is built (``speed: 1e-6`` asks for 4e10 samples)."""
    span = t_end - t_start
    n = span / dt + 1.0
    need = n * max(1, n_channels) * BYTES_PER_VALUE
    have = available_memory()
    if not math.isfinite(n) or need > 0.5 * have:
        raise ConfigError(
            f"the run would record {n:.3g} output samples ({span:.4g} s at output_dt = "
            f"{dt:g} s, {n_channels} channels), about {_bytes(need)} of memory; "
            f"{_bytes(have)} is available: raise time.output_dt or shorten the run "
            f"({end_key})", source, "time.output_dt")
    return int(n)


def _omega_max(scenario) -> float:
    """The fastest natural frequency [rad/s] of the coupled model's parts."""
    w = 0.0
    if scenario.bridge is not None:
        w = max(w, float(np.max(scenario.bridge.natural_frequencies(), initial=0.0)))
    veh = scenario.vehicle
    if veh.nv:
        M, _, K = veh.rigid_ground_matrices()
        with np.errstate(all="ignore"):
            lam = np.linalg.eigvals(np.linalg.solve(M, K))
        lam = lam[np.isfinite(lam)]
        if lam.size:
            w = max(w, float(np.sqrt(np.max(np.abs(lam)))))
    return w


def monolithic_estimate(scenario, method: str) -> dict:
    """``{"evaluations", "seconds", "omega_max"}``: a low estimate of the monolithic cost.

    An adaptive method resolves the fastest mode it carries (explicit methods for
    stability, implicit ones for accuracy of the undamped modes): about
    :data:`EVALS_PER_RADIAN` right-hand sides per radian of ``omega_max`` over the run,
    each O(n) (40 us + 0.55 us per bridge mode, measured)."""
    w = _omega_max(scenario)
    T = scenario.t_end - scenario.t_start
    n = scenario.bridge.n if scenario.bridge is not None else 0
    evals = EVALS_PER_RADIAN.get(method, 3.0) * T * w
    return {"evaluations": evals, "seconds": evals * (40e-6 + 0.55e-6 * n), "omega_max": w}


def check_monolithic(scenario, method: str) -> dict:
    """Refuse a monolithic run estimated longer than :func:`max_hours`."""
    est = monolithic_estimate(scenario, method)
    if est["seconds"] > 3600.0 * max_hours():
        n = scenario.bridge.n if scenario.bridge is not None else 0
        raise ConfigError(
            f"the monolithic run would take about {_duration(est['seconds'])} (about "
            f"{est['evaluations']:.2g} right-hand sides: the fastest mode, "
            f"{est['omega_max']:.3g} rad/s, must be resolved over "
            f"{scenario.t_end - scenario.t_start:.4g} s{f' with {n} bridge modes' if n else ''}"
            f"), more than {max_hours():g} h (VBFMU_MAX_HOURS): use fewer bridge.n_modes, a "
            "softer model, the co-simulation (solver: cosim), or a shorter time.t_end",
            scenario.source, "monolithic.method")
    return est


def check_cosim(scenario, step: float, backend: str) -> dict:
    """Refuse a co-simulation whose communication grid would not fit in memory or whose
    steps would take longer than :func:`max_hours`."""
    T = scenario.t_end - scenario.t_start
    steps = T / step
    need = steps * BYTES_PER_POINT
    have = available_memory()
    secs = steps * COSIM_STEP_S.get(backend, 20e-6)
    if need > 0.5 * have:
        raise ConfigError(
            f"the co-simulation would take {steps:.3g} steps of {step:g} s over {T:.4g} s "
            f"and about {_bytes(need)} of memory for its grid; {_bytes(have)} is available: "
            "raise master.step or shorten the run (time.t_end)", scenario.source,
            "master.step")
    if secs > 3600.0 * max_hours():
        raise ConfigError(
            f"the co-simulation would take {steps:.3g} steps of {step:g} s over {T:.4g} s, "
            f"about {_duration(secs)} with the {backend} backend, more than "
            f"{max_hours():g} h (VBFMU_MAX_HOURS): raise master.step or shorten the run "
            "(time.t_end)", scenario.source, "master.step")
    return {"steps": steps, "seconds": secs}
