"""Native rigid-road FMUs against the pythonfmu road FMU (every profile) and their rate
outputs (norm: per channel, max difference over the run / the channel's peak). The
native road evaluates the profile's own cubic coefficients (vbfmu.physics.road._Cubic),
so it agrees to rounding."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_helpers import Slave
from native_helpers import Pair, fmu_pair, peak_relative, road_spec_of, step_sizes

pytestmark = pytest.mark.fmu


def _tabulated(uniform: bool):
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 30.0, 41) if uniform else np.sort(rng.uniform(0.0, 30.0, 40))
    return {"profile": "tabulated", "x": x.tolist(),
            "r": (0.02 * np.sin(x / 3.0) + 0.003 * rng.normal(size=x.size)).tolist()}


def _iso():
    from vbfmu.physics.road import ISO8608Road

    return ISO8608Road("C", seed=3, length=200.0, n_max=2.0).spec()


PROFILES = {
    "flat": {"profile": "flat"},
    "sine": {"profile": "sine", "y0": 0.08, "Lr": 10.0},
    "step_ideal": {"profile": "step", "height": 0.05, "x0": 3.0, "length": 0.0},
    "step_smooth": {"profile": "step", "height": -0.04, "x0": 2.0, "length": 0.7},
    "ramp": {"profile": "ramp", "height": 0.1, "length": 2.0, "x0": 1.0},
    "tabulated": _tabulated(False),
    "tabulated_uniform": _tabulated(True),
    "iso8608": _iso(),
}


@pytest.fixture(scope="session")
def road_folder(tmp_path_factory):
    return tmp_path_factory.mktemp("native_roads")


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_native_road_agrees_with_pythonfmu(road_folder, profile):
    paths = fmu_pair(road_spec_of(PROFILES[profile]), road_folder)
    rng = np.random.default_rng(len(profile))
    v = float(rng.uniform(5, 25))
    # both contacts start before the data and drive beyond it (clamped ends, periodic wrap)
    pair = Pair(paths, {"x_1": -3.0, "x_2": -7.5, "v_1": v, "v_2": v}, name=f"road{profile}")
    try:
        ts, hs = step_sizes(rng, int(45.0 / v / 1e-3))
        A, B = [], []
        for k, (t, h) in enumerate(zip(ts, hs, strict=True)):
            if k % 500 == 499:        # the master sets positions at output points only
                pair.set({"x_1": -3.0 + v * t, "x_2": -7.5 + v * t})
            if k % 7 == 0:            # forces are accepted and ignored
                pair.set({"F_1": 1e4 * np.sin(t), "der_F_2": 3.0})
            pair.step(float(t), float(h))
            a, b = pair.get()
            A.append(a)
            B.append(b)
    finally:
        pair.close()
    d = peak_relative(np.array(A), np.array(B))
    print(f"\nroad {profile}: max {d.max():.1e} over {len(A)} steps")
    assert d.max() <= 1e-12, dict(zip(pair.outputs, d, strict=True))


@pytest.mark.parametrize("profile", ["sine", "step_smooth", "tabulated", "iso8608"])
def test_road_output_derivatives(road_folder, profile):
    s = Slave(fmu_pair(road_spec_of(PROFILES[profile]), road_folder)[1], f"rd{profile}",
              {"x_1": 2.3, "v_1": 12.0, "x_2": -1.0, "v_2": 12.0})
    try:
        h = 1e-6
        rows = []
        for k in range(3):
            if k:
                s.fmu.doStep((k - 1) * h, h)
            out = s.get(["w_1", "wd_1", "der_w_1", "der_wd_1"])
            vr = [s.vr[n] for n in ("w_1", "wd_1", "der_w_1", "der_wd_1")]
            d1 = np.array(s.fmu.getRealOutputDerivatives(vr, [1] * 4))
            d2 = np.array(s.fmu.getRealOutputDerivatives(vr, [2] * 4))
            assert d1[0] == out[2] and d1[1] == out[3] and d1[2] == out[3]
            rows.append((out, d1, d2))
        (o0, a0, _), (o1, a1, b1), (o2, a2, _) = rows
        assert np.allclose((o2 - o0) / (2 * h), a1, rtol=1e-6, atol=1e-12)
        assert np.allclose((a2 - a0) / (2 * h), b1, rtol=1e-5, atol=1e-9)
    finally:
        s.close()
