"""ISO 2631-1 Wk weighting and weighted RMS; body acceleration from a vehicle result.

Truth: ISO 2631-1:1997 Table 3, the Wk factors at the one-third-octave band centres
(nominal 0.5 ... 80 Hz; the bands' exact centres are 10^(k/10) Hz), tabulated to 3 digits;
the closed-form steady state of a sprung mass on a sine road.
"""

import numpy as np
import pytest

from vbfmu.analysis.comfort import (
    comfort_summary,
    plot_comfort_psd,
    vehicle_accelerations,
    weight_signal,
    weighted_rms,
    weighted_rms_from_psd,
    welch_psd,
    wk,
    wk_response,
    write_comfort_outputs,
)
from vbfmu.physics.coupled import CoupledModel
from vbfmu.physics.road import SineRoad
from vbfmu.results import SimulationResult
from vbfmu.scenario import Scenario
from vbfmu.vehicles import build_vehicle

# ISO 2631-1 Table 3, Wk x 1000, nominal band centres 0.5 ... 80 Hz
TABLE3_WK = [418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036, 988, 902,
             768, 636, 513, 405, 314, 246, 186, 132]
BANDS = np.arange(-3, 20)  # 10^(k/10) Hz: 0.501 ... 79.4 Hz


def _trap(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def test_wk_matches_the_standard_table():
    f = 10.0 ** (BANDS / 10.0)
    w = wk(f)
    ref = np.array(TABLE3_WK) / 1000.0
    # to 1 % from 0.5 to 63 Hz (the table's 3 digits and the standard's own rounding)
    assert np.allclose(w[:-1], ref[:-1], rtol=0.01)
    assert w[-1] == pytest.approx(ref[-1], rel=0.02)  # 80 Hz: 0.1339 vs 0.132
    # the named points: 1 Hz, the 4-8 Hz plateau, 16 Hz, 63 Hz
    assert wk(1.0) == pytest.approx(0.482, rel=0.01)
    assert 1.0 <= wk(5.0) <= 1.06 and 1.0 <= wk(6.3) <= 1.06 and 1.0 <= wk(8.0) <= 1.06
    assert wk(10 ** 1.2) == pytest.approx(0.768, rel=0.01)
    assert wk(10 ** 1.8) == pytest.approx(0.186, rel=0.01)
    # band limiting: nothing at DC, falling outside 0.4-100 Hz
    assert wk(0.0) == 0.0 and wk(0.05) < 0.02 and wk(400.0) < 0.02


@pytest.mark.parametrize("f0", [1.0, 4.0, 16.0, 63.0])
def test_weighted_rms_of_a_sine_is_weight_times_amplitude_over_root2(f0):
    fs, T, A = 500.0, 8.0, 0.7
    t = np.arange(int(fs * T)) / fs  # an integer number of periods
    a = A * np.sin(2 * np.pi * f0 * t + 0.3)
    assert weighted_rms(a, fs) == pytest.approx(wk(f0) * A / np.sqrt(2), rel=1e-9)
    # the weighted signal is the sine scaled by |Wk| and shifted by its phase
    W = wk_response(f0)
    exact = A * abs(W) * np.sin(2 * np.pi * f0 * t + 0.3 + np.angle(W))
    assert np.allclose(weight_signal(a, fs), exact, rtol=0, atol=1e-9 * A)


def test_time_and_psd_routes_agree_on_random_vibration():
    rng = np.random.default_rng(0)
    fs = 400.0
    a = rng.standard_normal(2**17)
    # white noise: Welch PSD integrates to the variance
    f, G = welch_psd(a, fs)
    assert _trap(G, f) == pytest.approx(np.var(a), rel=0.02)
    assert weighted_rms_from_psd(f, G) == pytest.approx(weighted_rms(a, fs), rel=0.02)
    # and both equal sqrt(int |Wk|^2 df * sigma^2 / (fs/2)) for white noise
    ff = np.linspace(0.0, fs / 2, 200001)
    expect = np.sqrt(_trap(wk(ff) ** 2, ff) * np.var(a) / (fs / 2))
    assert weighted_rms(a, fs) == pytest.approx(expect, rel=0.02)


# --- body acceleration from a vehicle result ------------------------------------------


def _sprung_mass_on_sine(t, m=400.0, k=1.6e5, c=2.0e3, v=20.0, y0=0.01, Lr=2.0):
    """Closed-form steady state of a sprung mass on r = y0 sin(x / Lr) at speed v."""
    veh = build_vehicle("sprung_mass", m=m, k=k, c=c)
    w = v / Lr
    H = (k + 1j * c * w) / (k - m * w**2 + 1j * c * w)  # z / r
    z = np.imag(H * y0 * np.exp(1j * w * t))
    zd = np.imag(1j * w * H * y0 * np.exp(1j * w * t))
    road = SineRoad(y0, Lr)
    x = v * t
    r, rd = road.motion(x, v)
    F = -k * (z - r) - c * (zd - rd)  # contact force, compression +, no gravity
    sc = Scenario(name="synthetic", model=CoupledModel(veh, None, v, 0.0, road=road),
                  t_start=0.0, t_end=float(t[-1]), t_out=t)
    res = SimulationResult(t, {"vehicle.z": z, "vehicle.z_dot": zd, "contact.wheel.x": x,
                               "contact.wheel.w": r, "contact.wheel.F": F}, solver="exact")
    return sc, res, -(w**2) * z, w**2 * abs(H) * y0


def test_body_acceleration_from_the_equations_of_motion():
    t = np.arange(0, 4.0, 0.002)
    sc, res, acc, _ = _sprung_mass_on_sine(t)
    a = vehicle_accelerations(res, sc)[:, 0]
    assert np.allclose(a, acc, rtol=0, atol=1e-9 * np.max(np.abs(acc)))


def test_comfort_summary_of_a_harmonic_body_motion(tmp_path):
    f0 = 2.5  # Hz: w = v / Lr
    t = np.arange(0, 10.0 + 1e-9, 0.002)[:-1]
    sc, res, acc, A = _sprung_mass_on_sine(t, v=2 * np.pi * f0 * 2.0, Lr=2.0)
    s = comfort_summary(res, sc, t_skip=0.0)  # 25 whole periods: no transient to skip
    assert s["dof"] == "z" and s["fs"] == pytest.approx(500.0)
    assert s["a_rms"] == pytest.approx(A / np.sqrt(2), rel=1e-6)
    assert s["a_w_rms"] == pytest.approx(wk(f0) * A / np.sqrt(2), rel=1e-6)
    assert s["psd_peak_hz"] == pytest.approx(f0, abs=0.3)
    out = plot_comfort_psd(res, sc, tmp_path / "psd.png")
    assert out.stat().st_size > 1000


def test_comfort_outputs_hook_writes_the_psd(tmp_path):
    f0 = 4.0
    t = np.arange(0, 10.0 + 1e-9, 0.002)[:-1]
    sc, res, acc, A = _sprung_mass_on_sine(t, v=2 * np.pi * f0 * 2.0, Lr=2.0)
    s = write_comfort_outputs(res, sc, tmp_path / "run", t_skip=0.0)
    assert s["files"] == ["comfort_psd.csv", "comfort_psd.png"]
    data = np.loadtxt(tmp_path / "run" / "comfort_psd.csv", delimiter=",", skiprows=1)
    f, G = data[:, 0], data[:, 1]
    # the PSD holds the sine's variance A^2 / 2 (Hann-window leakage stays in nearby bins)
    assert _trap(G, f) == pytest.approx(A**2 / 2, rel=0.01)
    assert f[np.argmax(G)] == pytest.approx(f0, abs=0.2)


def test_vbfmu_run_puts_comfort_in_the_summary(tmp_path):
    """The run output hook: ``vbfmu run`` on a rigid road writes the comfort summary."""
    import json

    from vbfmu.cli import main

    text = open("experiments/quarter_car_iso_road.yaml").read()
    assert "t_end: 20.0" in text
    p = tmp_path / "qc.yaml"
    p.write_text(text.replace("t_end: 20.0", "t_end: 2.0"))
    out = tmp_path / "out"
    assert main(["run", str(p), "--solver", "monolithic", "--out", str(out), "--no-plots",
                 "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())["comfort"]
    assert s["dof"] == "zs" and s["fs"] == pytest.approx(500.0)
    assert 0 < s["a_w_rms"] < s["a_rms"] * 1.1 and s["files"] == ["comfort_psd.csv"]
    assert (out / "comfort_psd.csv").is_file()
