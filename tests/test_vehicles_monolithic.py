"""The new vehicles and road profiles through the monolithic solver, against closed forms.

* any linear vehicle on a sine road, started on its steady state, stays on the closed-form
  steady state U = (K - w^2 M + i w C)^-1 S^T (k + i w c) r_hat (frequency domain);
* an undamped sprung mass hitting an ideal step: z = h (1 - cos(w_n (t - t0)));
* a quarter car on an ISO 8608 road, started on its steady state and run for exactly one
  period of the profile: the Wk-weighted RMS body acceleration equals the harmonic sum
  sqrt(sum_k |Wk(f_k)|^2 |H_a(f_k)|^2 A_k^2 / 2).
"""

import numpy as np
import pytest

from vbfmu.analysis.comfort import vehicle_accelerations, weighted_rms, wk
from vbfmu.config.loader import validate_experiment
from vbfmu.monolithic import solver as monolithic  # noqa: E402
from vbfmu.scenario import build_scenario

QC = {"type": "quarter_car", "ms": 250.0, "mu": 35.0, "ks": 16000.0, "cs": 1000.0,
      "kt": 160000.0, "ct": 50.0}
HALFCAR = {"type": "halfcar_5dof", "m": 75.0, "Mb": 1650.0, "Ib": 2330.0, "me": 200.0,
           "k": 2.5e5, "c": 1.48e3, "k1": 2.5e5, "c1": 2.73e3, "k2": 1.3e5, "c2": 1.02e3,
           "d": 1.65, "l1": 1.4, "l2": 1.3}
LINEAR3 = {"type": "linear", "dofs": ["a", "b", "c"],
           "M": [[20.0, 0, 0], [0, 30.0, 0], [0, 0, 15.0]],
           "C": [[300.0, -300.0, 0], [-300.0, 500.0, -200.0], [0, -200.0, 200.0]],
           "K": [[4e4, -4e4, 0], [-4e4, 7e4, -3e4], [0, -3e4, 3e4]],
           "contacts": [{"name": "w1", "dof": "a", "offset": 0.0, "k": 2e5, "c": 100.0},
                        {"name": "w2", "dof": "c", "offset": 1.5, "k": 1e5, "c": 0.0}]}


def _scenario(vehicle, road, t_end, speed=15.0, output_dt=0.005, x0=0.0, rtol=1e-10,
              **sections):
    data = {**sections, "vehicle": {**vehicle, "speed": speed, "x0": x0}, "road": road,
            "time": {"t_end": t_end, "output_dt": output_dt}, "solver": "monolithic",
            "monolithic": {"method": "DOP853", "rtol": rtol, "atol": 1e-3 * rtol}}
    exp = validate_experiment(data, "test.yaml")
    sc = build_scenario(exp)
    SETTINGS[id(sc)] = exp.monolithic
    return sc


#: the monolithic settings of each scenario :func:`_scenario` made
SETTINGS: dict = {}


def _solve(sc):
    return monolithic.solve_monolithic(sc, SETTINGS[id(sc)])


def _harmonic_response(veh, x_c0, v, omegas, r_hat):
    """Steady-state complex amplitudes U (n_harm, nv) of vehicle DOFs under road harmonics
    r_j(t) = Re(r_hat e^{i (w t + w x_c0_j / v)}) at each contact j."""
    M, C, K = veh.rigid_ground_matrices()
    S = veh.contact_selector()
    kt, ct = veh.k_tire, veh.c_tire
    U = []
    for w, rh in zip(omegas, r_hat, strict=True):
        rj = rh * np.exp(1j * w * x_c0 / v)
        U.append(np.linalg.solve(K - w**2 * M + 1j * w * C, S.T @ ((kt + 1j * w * ct) * rj)))
    return np.array(U)


@pytest.mark.parametrize("vehicle", [QC, {"type": "sprung_mass", "m": 400.0, "k": 1.6e5,
                                          "c": 2e3}, LINEAR3, HALFCAR],
                         ids=["quarter_car", "sprung_mass", "linear", "halfcar_5dof"])
def test_steady_state_on_a_sine_road(vehicle):
    y0, Lr, v = 0.01, 3.0, 15.0
    sc = _scenario(vehicle, {"profile": "sine", "y0": y0, "Lr": Lr}, t_end=2.0, speed=v)
    veh = sc.vehicle
    w = v / Lr
    x_c0 = sc.x_ref0 + veh.offsets
    # y0 sin(x / Lr) = Re(-i y0 e^{i x / Lr})
    U = _harmonic_response(veh, x_c0, v, [w], [-1j * y0])[0]
    sc.u0[:] = np.real(U)
    sc.ud0[:] = np.real(1j * w * U)
    res = _solve(sc)
    assert res.success, res.message
    t = res.time
    for i, d in enumerate(veh.dofs):
        exact = np.real(U[i] * np.exp(1j * w * t))
        assert np.max(np.abs(res[f"vehicle.{d}"] - exact)) < 1e-6 * np.max(np.abs(U)), d


def test_undamped_sprung_mass_on_an_ideal_step():
    m, k, h, x_step, v = 500.0, 2.0e5, 0.03, 6.0, 12.0
    sc = _scenario({"type": "sprung_mass", "m": m, "k": k, "c": 0.0},
                   {"profile": "step", "height": h, "x0": x_step}, t_end=1.5, speed=v)
    t0 = x_step / v
    assert np.allclose(sc.events, [t0])
    res = _solve(sc)
    assert res.success, res.message
    t, z = res.time, res["vehicle.z"]
    exact = np.where(t >= t0, h * (1 - np.cos(np.sqrt(k / m) * (t - t0))), 0.0)
    assert np.max(np.abs(z - exact)) < 1e-7


def test_quarter_car_iso_road_weighted_rms_equals_the_harmonic_sum():
    v, length = 20.0, 100.0  # the profile repeats every 5 s
    road = {"profile": "iso8608", "class": "C", "seed": 7, "length": length,
            "n_min": 0.05, "n_max": 2.0}
    T = length / v
    sc = _scenario(QC, road, t_end=T, speed=v, output_dt=T / 2500, rtol=1e-7)
    veh, prof = sc.vehicle, sc.road
    omegas = 2 * np.pi * prof.n * v
    x_c0 = sc.x_ref0 + veh.offsets - prof.x_start
    # r = sum A_k cos(2 pi n_k x + phi_k) = Re(sum A_k e^{i phi_k} e^{i 2 pi n_k x})
    U = _harmonic_response(veh, x_c0, v, omegas, prof.amplitudes * np.exp(1j * prof.phases))
    sc.u0[:] = np.real(U.sum(axis=0))
    sc.ud0[:] = np.real((1j * omegas[:, None] * U).sum(axis=0))
    res = _solve(sc)
    assert res.success, res.message
    acc = vehicle_accelerations(res, sc)[:-1, 1]  # body zs, one full period
    fs = 1.0 / (T / 2500)
    # acceleration amplitudes -w^2 U of the body, each Wk-weighted at its frequency
    expect = np.sqrt(np.sum((wk(omegas / (2 * np.pi)) * omegas**2 * np.abs(U[:, 1]))**2) / 2)
    assert weighted_rms(acc, fs) == pytest.approx(expect, rel=2e-3)
    unweighted = np.sqrt(np.sum((omegas**2 * np.abs(U[:, 1]))**2) / 2)
    assert np.sqrt(np.mean((acc - acc.mean())**2)) == pytest.approx(unweighted, rel=2e-3)
