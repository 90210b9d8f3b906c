"""Frequency response to the sine road against a time-domain simulation, the seed's real
sin/cos formulation, a closed form and the static limit."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.halfcar_5dof import SEED
from vbfmu.analysis.frf import frequency_response, road_forcing, sine_road_response
from vbfmu.analysis.modal import damped_modes
from vbfmu.physics.vehicle import Contact, LinearVehicle
from vbfmu.vehicles import build_vehicle

P = SEED
CAR = build_vehicle("halfcar_5dof", **P)
M, C, K = CAR.rigid_ground_matrices()
Y0, LR = 0.08, 10.0


def _seed_road(t, w):
    """The seed's eqs. (37)-(42): y1 = y0 sin(wt), y2 = y0 sin(w(t - t0)), t0 = (l1+l2)/v."""
    v = w * LR
    t0 = (P["l1"] + P["l2"]) / v
    y = Y0 * np.array([np.sin(w * t), np.sin(w * (t - t0))])
    yd = Y0 * w * np.array([np.cos(w * t), np.cos(w * (t - t0))])
    return y, yd


@pytest.mark.parametrize("w", [4.0, 10.66, 30.4, 80.0])
def test_frf_matches_time_domain_steady_state(w):
    """Integrate M x'' + C x' + K x = Ky y + Cy y' from rest until the slowest transient has
    decayed by e^-12 (6e-6), then fit a sin(wt) + b cos(wt) over the last four periods."""
    S = CAR.contact_selector()
    Ky, Cy = S.T * CAR.k_tire, S.T * CAR.c_tire  # the tires carry the road in
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((5, 5)), np.eye(5)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([np.zeros((5, 5)), Minv])
    # the seed's road at t = 0 and a quarter period later gives the sin and cos parts
    T = 2 * np.pi / w
    (ys, yds), (yc, ydc) = _seed_road(T / 4, w), _seed_road(0.0, w)
    Fs, Fc = B @ (Ky @ ys + Cy @ yds), B @ (Ky @ yc + Cy @ ydc)

    def rhs(t, z):
        return A @ z + Fs * np.sin(w * t) + Fc * np.cos(w * t)

    decay = -damped_modes(M, C, K).eigenvalues.real.max()  # slowest decay rate [1/s]
    t_end = np.ceil(12.0 / decay / T) * T + 4 * T
    t_fit = np.linspace(t_end - 4 * T, t_end, 401)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(10), method="DOP853", rtol=1e-7,
                    atol=1e-10, t_eval=t_fit)
    assert sol.success
    basis = np.column_stack([np.sin(w * t_fit), np.cos(w * t_fit)])
    coef, *_ = np.linalg.lstsq(basis, sol.y[:5].T, rcond=None)
    X_sim = coef[0] + 1j * coef[1]  # x = a sin + b cos = Im((a + i b) e^{iwt})
    for method in ("direct", "modal"):
        X = sine_road_response(CAR, Y0, LR, omega=[w], method=method).X[0]
        np.testing.assert_allclose(X, X_sim, rtol=0, atol=2e-5 * np.abs(X_sim).max())
        np.testing.assert_allclose(np.abs(X), np.abs(X_sim), rtol=1e-4)


def test_seed_real_block_formulation_on_a_grid():
    """The seed's 10x10 real system for (Ys, Yc), solved frequency by frequency, gives the
    same amplitude sqrt(Ys^2 + Yc^2) and phase atan2(Yc, Ys) as the batched solve."""
    k, c = P["k"], P["c"]
    omegas = np.geomspace(0.05, 150.0, 60)
    frf = sine_road_response(CAR, Y0, LR, omega=omegas)
    for i, w in enumerate(omegas):
        wt0 = w * (P["l1"] + P["l2"]) / (w * LR)
        qs = np.array([k * Y0, c * Y0 * w * np.sin(wt0) + k * Y0 * np.cos(wt0), 0, 0, 0])
        qc = np.array([c * Y0 * w, c * Y0 * w * np.cos(wt0) - k * Y0 * np.sin(wt0), 0, 0, 0])
        D = K - w**2 * M
        S = np.block([[D, -w * C], [w * C, D]])
        Ys, Yc = np.split(np.linalg.solve(S, np.concatenate([qs, qc])), 2)
        np.testing.assert_allclose(frf.amplitude[i], np.hypot(Ys, Yc), rtol=1e-10)
        np.testing.assert_allclose(frf.phase[i], np.arctan2(Yc, Ys), rtol=0, atol=1e-9)


def test_static_limit_is_rigid_body_motion_along_the_road():
    """As omega -> 0 the springs are static and carry no deflection relative to a rigid car
    resting on the two road points: x1 = y1, x2 = y2, the body on the line through them."""
    psi = (P["l1"] + P["l2"]) / LR  # rear phase lag, independent of speed on a fixed road
    Y1, Y2 = Y0, Y0 * np.exp(-1j * psi)
    th = (Y1 - Y2) / (P["l1"] + P["l2"])
    xb = (P["l1"] * Y1 + P["l2"] * Y2) / (P["l1"] + P["l2"])
    expect = np.array([Y1, Y2, xb, th, xb + P["d"] * th])
    for method in ("direct", "modal"):
        X = sine_road_response(CAR, Y0, LR, omega=[1e-7], method=method).X[0]
        np.testing.assert_allclose(X, expect, rtol=1e-6)
    X0 = frequency_response(CAR, [0.0], speed=1.0, y0=Y0).X[0]  # exactly static
    np.testing.assert_allclose(X0, [Y0, Y0, Y0, 0, Y0], rtol=1e-12, atol=1e-15)
    # a very long road wavelength: both wheels in phase, the car heaves with the road
    A = sine_road_response(CAR, Y0, 1e9, omega=[1e-6]).amplitude[0]
    np.testing.assert_allclose(A, [Y0, Y0, Y0, 0, Y0], rtol=1e-6, atol=1e-9)


def test_quarter_car_closed_form():
    """One mass on a tire: X/Y = (k + i w c) / (k - m w^2 + i w c)."""
    m, k, c = 300.0, 2e5, 1.5e3
    one = LinearVehicle("one", ("z",), [[m]], [[0.0]], [[0.0]], (Contact("t", 0.0, 0, k, c),))
    w = np.linspace(0.0, 100.0, 1001)
    H = (k + 1j * w * c) / (k - m * w**2 + 1j * w * c)
    for method in ("direct", "modal"):
        X = frequency_response(one, w, speed=20.0, y0=0.01, method=method).X[:, 0]
        np.testing.assert_allclose(X, 0.01 * H, rtol=1e-10)


def test_contact_delay_and_grids():
    w = np.array([2.0, 5.0])
    F = road_forcing(CAR, w, speed=w * LR, y0=Y0)
    t0 = (P["l1"] + P["l2"]) / (w * LR)
    np.testing.assert_allclose(F[:, 0], (P["k"] + 1j * w * P["c"]) * Y0)
    np.testing.assert_allclose(F[:, 1], (P["k"] + 1j * w * P["c"]) * Y0 * np.exp(-1j * w * t0))
    assert np.all(F[:, 2:] == 0)
    a = sine_road_response(CAR, Y0, LR, speed=[20.0, 50.0])
    b = sine_road_response(CAR, Y0, LR, omega=[2.0, 5.0])
    np.testing.assert_allclose(a.X, b.X, rtol=1e-14)
    np.testing.assert_allclose(a.speed, [20.0, 50.0])
    amp, phase, omega = b
    assert amp.shape == phase.shape == (2, 5) and omega.tolist() == [2.0, 5.0]
    with pytest.raises(ValueError, match="non-empty"):
        frequency_response(CAR, [], speed=1.0)
    with pytest.raises(ValueError, match="speed must be"):
        frequency_response(CAR, [1.0], speed=0.0, method="modal")
    with pytest.raises(ValueError, match="exactly one"):
        sine_road_response(CAR, Y0, LR)
    with pytest.raises(ValueError, match="> 0"):
        sine_road_response(CAR, Y0, -1.0, omega=[1.0])


def test_direct_and_modal_agree_on_a_dense_grid():
    w = np.linspace(0.0, 200.0, 20001)
    a = sine_road_response(CAR, Y0, LR, omega=w[1:], method="direct").X
    b = sine_road_response(CAR, Y0, LR, omega=w[1:], method="modal").X
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.abs(a).max())
