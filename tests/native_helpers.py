"""Helpers of the native-FMU tests: structures, pythonfmu/native FMU pairs built once per
session, and one driver that runs both FMUs through the same calls and compares them."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
from fmu_helpers import REPO, Slave, seed_scenario

QUARTER = REPO / "experiments" / "quarter_car_iso_road.yaml"
_BUILT: dict = {}


def vehicle_structure_of(vehicle_type: str) -> dict:
    """The FMU structure of a vehicle type (from an experiment that uses it)."""
    from vbfmu.fmu.structure import vehicle_structure

    sc = seed_scenario() if vehicle_type == "rigid_2dof" else seed_scenario(QUARTER)
    st, _ = vehicle_structure(sc)
    assert st["vehicle_type"] == vehicle_type
    return st


def bridge_structure_of(n: int, support: str, basis: str, nc: int = 2) -> dict:
    return {"kind": "bridge", "n": int(n), "support": support, "basis": basis, "nc": int(nc),
            "model_identifier": "vbfmu_bridge",
            "description": f"bridge {support}/{basis} n={n} nc={nc}",
            "start": {"L": 30.0, "rho": 2000.0, "EI": 5e9, "zeta": 0.0, "convective": False},
            "default_experiment": {"start_time": 0.0, "stop_time": 2.0, "step_size": 1e-3}}


def road_structure_of(spec: dict, nc: int = 2) -> dict:
    return {"kind": "road", "nc": int(nc), "road": spec, "model_identifier": "vbfmu_road",
            "description": f"road {spec['profile']}",
            "default_experiment": {"start_time": 0.0, "stop_time": 2.0, "step_size": 1e-3}}


def _stem(structure: dict) -> str:
    from vbfmu.fmu.registry import BRIDGE_MODEL, ROAD_MODEL, VEHICLE_MODELS

    kind = structure["kind"]
    if kind == "vehicle":
        return VEHICLE_MODELS[structure["vehicle_type"]]
    return BRIDGE_MODEL if kind == "bridge" else ROAD_MODEL


def fmu_pair(structure: dict, folder: Path) -> tuple[Path, Path]:
    """``(pythonfmu FMU, native FMU)`` of ``structure``, built once per session."""
    from vbfmu.fmu.build import build_fmu
    from vbfmu.fmu.native import build_native_fmu

    key = hashlib.sha256(json.dumps(structure, sort_keys=True).encode()).hexdigest()[:16]
    if key not in _BUILT:
        folder.mkdir(parents=True, exist_ok=True)
        py = build_fmu(_stem(structure), structure, folder / f"py_{key}.fmu")
        na = build_native_fmu(structure, folder / f"native_{key}.fmu", win64=False)
        _BUILT[key] = (py, na)
    return _BUILT[key]


def outputs_of(slave: Slave) -> list[str]:
    return [v.name for v in slave.md.modelVariables if v.causality == "output"]


class Pair:
    """The pythonfmu and the native FMU side by side, driven by the same calls."""

    def __init__(self, paths, start_values, name="pair"):
        self.py = Slave(paths[0], f"{name}_py", start_values)
        self.na = Slave(paths[1], f"{name}_na", start_values)
        self.outputs = outputs_of(self.py)
        assert self.outputs == outputs_of(self.na)

    def set(self, values: dict):
        self.py.set(values)
        self.na.set(values)

    def step(self, t: float, h: float):
        s1 = self.py.fmu.doStep(t, h)
        s2 = self.na.fmu.doStep(t, h)
        return s1, s2

    def get(self):
        return self.py.get(self.outputs), self.na.get(self.outputs)

    def close(self):
        self.py.close()
        self.na.close()


def peak_relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per channel: max over samples of |a - b| divided by the peak |a| of the channel
    (the reference a; a channel that is 0 throughout must be 0 in b as well)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    peak = np.abs(a).max(axis=0)
    diff = np.abs(a - b).max(axis=0)
    return np.where(peak > 0, diff / np.where(peak > 0, peak, 1.0), diff * 1e300)


def smooth_signal(rng, n_terms=3, amp=1.0, wmax=20.0):
    """A random smooth function and its first two derivatives: ``f(t) -> (f, f', f'')``."""
    a = amp * rng.uniform(0.2, 1.0, n_terms) / n_terms
    w = rng.uniform(0.5, wmax, n_terms)
    p = rng.uniform(0, 2 * math.pi, n_terms)
    c = amp * rng.uniform(-0.3, 0.3)

    def f(t):
        s = np.sin(w * t + p)
        co = np.cos(w * t + p)
        return (float(c + a @ s), float((a * w) @ co), float(-(a * w * w) @ s))

    return f


def step_sizes(rng, n, h0=1e-3, spread=0.5):
    """``n`` variable step sizes around ``h0`` and their communication points."""
    hs = h0 * (1.0 + spread * rng.uniform(-1, 1, n))
    t = np.concatenate(([0.0], np.cumsum(hs)))
    return t[:-1], np.diff(t)
