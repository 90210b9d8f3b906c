"""The new vehicle FMUs (sprung_mass, quarter_car, halfcar_5dof, linear) in the co-simulation on a
rigid sine road, started on the closed-form steady state, stay on it."""

from __future__ import annotations

import numpy as np
import pytest
from test_vehicles_monolithic import HALFCAR, LINEAR3, QC, _harmonic_response, _scenario

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize("vehicle", [{"type": "sprung_mass", "m": 400.0, "k": 1.6e5,
                                      "c": 2e3}, QC, HALFCAR, LINEAR3],
                         ids=["sprung_mass", "quarter_car", "halfcar_5dof", "linear"])
def test_vehicle_fmu_steady_state_on_a_sine_road(vehicle, fmu_dir):
    from vbfmu.cosim import run_cosim

    y0, Lr, v = 0.01, 3.0, 15.0
    sc = _scenario(vehicle, {"profile": "sine", "y0": y0, "Lr": Lr}, t_end=1.0, speed=v)
    veh = sc.vehicle
    w = v / Lr
    U = _harmonic_response(veh, sc.x_ref0 + veh.offsets, v, [w], [-1j * y0])[0]
    sc.u0[:] = np.real(U)
    sc.ud0[:] = np.real(1j * w * U)
    res = run_cosim(sc, progress=False, fmu_dir=fmu_dir)
    assert res.success, res.message
    for i, d in enumerate(veh.dofs):
        exact = np.real(U[i] * np.exp(1j * w * res.time))
        # only the co-simulation's input reconstruction of r(x(t)) within each 1 ms step
        # separates it from exact (measured 4.5e-6 to 6.4e-6 of the amplitude)
        assert np.max(np.abs(res[f"vehicle.{d}"] - exact)) < 1e-5 * np.max(np.abs(U)), d


def test_halfcar_fmu_recovers_the_seed_frequency_response(fmu_dir):
    """Seed Task 1 by co-simulation: the half car FMU on the seed's sine road
    y0 sin(x / Lr), started at rest and run to steady state at several speeds, gives the
    engine (and body) amplitude and phase of the analytic frequency response within 1 %.

    On a rigid road nothing feeds back into the ground, so the communication step h only
    costs the reconstruction of the road input inside each step (second order in w h:
    measured 1.5 % at w h = 0.3, 0.06 % at w h = 0.06); h keeps w h <= 0.1 here."""
    from vbfmu.analysis.frf import sine_road_response
    from vbfmu.config.loader import validate_experiment
    from vbfmu.cosim import run_cosim
    from vbfmu.scenario import build_scenario

    y0, Lr = 0.08, 10.0
    speeds = np.array([20.0, 70.0, 300.0])  # omega = 2, 7 and 30 rad/s (engine resonance)
    t_end = 20.0  # slowest mode decays as exp(-0.47 t): the start-up is gone by 14 s
    fits = []
    for v in speeds:
        data = {"vehicle": {**HALFCAR, "speed": float(v), "x0": -(HALFCAR["l1"] + HALFCAR["l2"])},
                "road": {"profile": "sine", "y0": y0, "Lr": Lr},
                "time": {"t_end": t_end, "output_dt": 0.01},
                "master": {"algorithm": "gauss-seidel", "step": 0.01 if v / Lr < 10 else 0.002,
                           "extrapolation": 1}}
        exp = validate_experiment(data, "frf.yaml")
        sc = build_scenario(exp)
        res = run_cosim(sc, exp.master, progress=False, fmu_dir=fmu_dir)
        assert res.success, res.message
        w = v / Lr
        t = res.time
        m = t >= t_end - 2 * np.pi / w * np.floor((t_end - 14.0) * w / (2 * np.pi))
        B = np.column_stack([np.sin(w * t[m]), np.cos(w * t[m]), np.ones(m.sum())])
        X = {}
        for d in ("xe", "xb"):
            a, b, _ = np.linalg.lstsq(B, res[f"vehicle.{d}"][m], rcond=None)[0]
            X[d] = a + 1j * b  # x = Im(X e^{i w t})
        fits.append(X)
    # analytic: the front wheel (x = 0 at t = 0) sees y0 sin(w t)
    frf = sine_road_response(sc.vehicle, y0, Lr, speed=speeds)
    for k, X in enumerate(fits):
        for d in ("xe", "xb"):
            ref = frf[d][k]
            assert abs(X[d]) == pytest.approx(abs(ref), rel=0.01), (speeds[k], d)
            assert abs(np.angle(X[d] / ref)) < 0.01, (speeds[k], d)
