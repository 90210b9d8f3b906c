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


def peak_relative(a: np.ndarray, b: np.ndarray, names=None) -> np.ndarray:
    """Per channel: max over samples of |a - b| divided by the peak |a| of the channel
    (the reference a; a channel that is 0 throughout must be 0 in b as well).

    With ``names``, the bridge's basis coordinates are judged as vectors: ``q<i>``
    relative to the largest peak of all q, ``qd<i>`` to the largest of all qd.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    peak = np.abs(a).max(axis=0)
    if names is not None:
        import re

        for pattern in (r"q\d+", r"qd\d+"):
            idx = [i for i, n in enumerate(names) if re.fullmatch(pattern, n)]
            if idx:
                peak[idx] = peak[idx].max()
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


# ---------------------------------------------------------------------------------------
# schedules: the same calls for the FMUs and for the pythonfmu model class in process
# ---------------------------------------------------------------------------------------


def run_schedule(slave: Slave, schedule) -> np.ndarray:
    """Outputs after each step of ``schedule`` = [(t, h, inputs or None), ...]."""
    names = outputs_of(slave)
    out = []
    for t, h, inputs in schedule:
        if inputs:
            slave.set(inputs)
        slave.fmu.doStep(t, h)
        out.append(slave.get(names))
    return np.array(out)


def _ld_solve(A, B):
    """Solve A X = B for stacks of square matrices in long double (partial pivoting)."""
    A, B = A.copy(), B.copy()
    n = A.shape[-1]
    idx = np.arange(A.shape[0]) if A.ndim == 3 else None
    if idx is None:
        A, B = A[None], B[None]
        idx = np.arange(1)
    for k in range(n):
        p = k + np.argmax(np.abs(A[:, k:, k]), axis=1)
        A[idx, [k] * len(idx)], A[idx, p] = A[idx, p].copy(), A[idx, [k] * len(idx)].copy()
        B[idx, [k] * len(idx)], B[idx, p] = B[idx, p].copy(), B[idx, [k] * len(idx)].copy()
        f = A[:, k + 1:, k] / A[:, k:k + 1, k]
        A[:, k + 1:, :] -= f[:, :, None] * A[:, k:k + 1, :]
        B[:, k + 1:, :] -= f[:, :, None] * B[:, k:k + 1, :]
    X = np.zeros_like(B)
    for k in range(n - 1, -1, -1):
        X[:, k] = (B[:, k] - np.einsum("bj,bjc->bc", A[:, k, k + 1:], X[:, k + 1:])) \
            / A[:, k, k][:, None]
    return X if A.shape[0] != 1 or B.ndim != 3 else X


def expm_long_double(A):
    """vbfmu.physics.integrators.expm (the same Pade 13 scaling and squaring, one scaling
    for a whole stack) evaluated in long double: an accurate evaluation of the reference's
    own algorithm."""
    from vbfmu.physics.integrators import _B13, _THETA13

    A64 = np.asarray(A, dtype=float)
    stack = A64.ndim == 3
    A = A64.astype(np.longdouble) if stack else A64.astype(np.longdouble)[None]
    m = A.shape[-1]
    norm1 = float(np.max(np.sum(np.abs(A64), axis=-2)))
    s = int(np.ceil(np.log2(norm1 / _THETA13))) if norm1 > _THETA13 else 0
    As = A / np.longdouble(2.0 ** s)
    Id = np.broadcast_to(np.eye(m, dtype=np.longdouble), A.shape)
    A2 = As @ As
    A4 = A2 @ A2
    A6 = A4 @ A2
    b = [np.longdouble(x) for x in _B13]
    U = As @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4
              + b[3] * A2 + b[1] * Id)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 \
        + b[0] * Id
    R = _ld_solve(V - U, V + U)
    for _ in range(s):
        R = R @ R
    R = R.astype(float)
    return R if stack else R[0]


def _exact_cosine_eigh(orig):
    """generalized_eigh with the exact eigenpairs of the cosine basis (the native table,
    scaled: M = rho L (ones + I/2), K = EI 8 pi^4 k^4 / L^3)."""
    import math as _m

    from vbfmu.fmu.native.generate import cosine_modes

    def eigh(K, M):
        n = K.shape[0]
        if n < 2 or not np.allclose(M, M[0, 1] * (np.ones((n, n)) + 0.5 * np.eye(n)),
                                    rtol=1e-15, atol=0):
            return orig(K, M)
        lamh, Vh = cosine_modes(n)
        rhoL, EI_L3 = M[0, 1], K[0, 0] / (8 * _m.pi**4)
        lam = np.array(lamh) * (EI_L3 / rhoL)
        V = np.array(Vh) / _m.sqrt(rhoL)
        lam0, V0 = orig(K, M)
        return lam, V * np.sign(np.sum(V * V0, axis=0))

    return eigh


def run_model_class(stem: str, structure: dict, start: dict, schedule,
                    transposed_expm: bool = False, accurate: bool = False) -> np.ndarray:
    """The pythonfmu model class itself (no FMU) through ``schedule``.

    ``transposed_expm``: evaluate every matrix exponential as ``expm(A.T).T`` (the same
    mathematics, other rounding). ``accurate``: the reference's code and algorithm with
    its two numerical kernels evaluated accurately: the matrix exponential in long double
    (:func:`expm_long_double`) and, for the cosine basis, the exact eigenpairs.
    """
    import importlib
    import sys

    from pythonfmu import Fmi2Slave

    from vbfmu.fmu.registry import MODELS_DIR

    sys.path.insert(0, str(MODELS_DIR.parent))
    try:
        module = importlib.import_module(f"models.{stem}")
    finally:
        sys.path.remove(str(MODELS_DIR.parent))
    cls = next(o for o in vars(module).values() if isinstance(o, type)
               and issubclass(o, Fmi2Slave) and o.__module__ == module.__name__)
    patched = {sys.modules[c.__module__] for c in cls.__mro__
               if hasattr(sys.modules.get(c.__module__), "poly_input_propagator")}
    saved = {mod: mod.poly_input_propagator for mod in patched}
    import vbfmu.physics.bridge as physics_bridge

    eig_mods = [m for m in {sys.modules[c.__module__] for c in cls.__mro__} | {physics_bridge}
                if hasattr(m, "generalized_eigh")]
    saved_eig = {mod: mod.generalized_eigh for mod in eig_mods}
    if accurate:
        from vbfmu.physics import integrators

        def propagator_ld(A, B, h, order=2):
            A, B = np.asarray(A, float), np.asarray(B, float)
            m, p = A.shape[-1], B.shape[-1]
            N = m + (order + 1) * p
            aug = np.zeros(A.shape[:-2] + (N, N))
            aug[..., :m, :m] = A
            aug[..., :m, m:m + p] = B
            for i in range(order):
                r = m + i * p
                aug[..., r:r + p, r + p:r + 2 * p] = np.eye(p)
            E = expm_long_double(aug * float(h))
            return (E[..., :m, :m].copy(),
                    [E[..., :m, m + i * p:m + (i + 1) * p].copy() for i in range(order + 1)])

        for mod in patched:
            mod.poly_input_propagator = propagator_ld
        exact = _exact_cosine_eigh(physics_bridge.generalized_eigh)
        for mod in eig_mods:
            mod.generalized_eigh = exact
        assert integrators.expm is not None
    if transposed_expm:
        from vbfmu.physics import integrators

        def propagator(A, B, h, order=2):
            A, B = np.asarray(A, float), np.asarray(B, float)
            m, p = A.shape[-1], B.shape[-1]
            N = m + (order + 1) * p
            aug = np.zeros(A.shape[:-2] + (N, N))
            aug[..., :m, :m] = A
            aug[..., :m, m:m + p] = B
            for i in range(order):
                r = m + i * p
                aug[..., r:r + p, r + p:r + 2 * p] = np.eye(p)
            E = np.swapaxes(integrators.expm(np.swapaxes(aug * float(h), -1, -2)), -1, -2)
            return (E[..., :m, :m].copy(),
                    [E[..., :m, m + i * p:m + (i + 1) * p].copy() for i in range(order + 1)])

        for mod in patched:
            mod.poly_input_propagator = propagator
    try:
        inst = cls(instance_name="reference", structure=structure)
        vr = {v.name: k for k, v in inst.vars.items()}
        real = {k: v for k, v in start.items() if not isinstance(v, bool)}
        for k, v in start.items():
            if isinstance(v, bool):
                inst._p[k] = v
        inst.set_real([vr[k] for k in real], list(real.values()))
        inst.exit_initialization_mode()
        names = [v.name for k, v in sorted(inst.vars.items()) if v.causality.name == "output"]
        out = []
        for t, h, inputs in schedule:
            if inputs:
                inst.set_real([vr[k] for k in inputs], list(inputs.values()))
            assert inst.do_step(t, h)
            out.append(inst.get_real([vr[n] for n in names]))
        return np.array(out)
    finally:
        for mod, fn in saved.items():
            mod.poly_input_propagator = fn
        for mod, fn in saved_eig.items():
            mod.generalized_eigh = fn


def bridge_schedule(rng, L: float, v: float, a: float = 4.5, x_front: float = -0.7):
    """Two contacts (a apart) driving across the span and off it at speed v, forces
    random smooth with rates (second rate for contact 1), inputs not set at every step,
    variable steps: ``(start inputs, schedule)``."""
    T = (L + a - x_front + 1.0) / v
    ts, hs = step_sizes(rng, int(T / 1e-3) + 1)
    f1, f2 = smooth_signal(rng, amp=2e4), smooth_signal(rng, amp=3e4)
    start = {"x_1": x_front, "x_2": x_front - a, "v_1": v, "v_2": v}
    sched = []
    for k, (t, h) in enumerate(zip(ts, hs, strict=True)):
        F1, dF1, d2F1 = f1(t)
        F2, dF2, _ = f2(t)
        inputs = {"F_1": F1, "der_F_1": dF1, "der2_F_1": d2F1, "F_2": F2, "der_F_2": dF2}
        sched.append((float(t), float(h), inputs if k % 4 != 3 else None))
    return start, sched
