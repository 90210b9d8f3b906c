"""The car FMU: FMI conformance and the free response against the closed form."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

pytestmark = pytest.mark.fmu


def _damped(y0, v0, wn, zeta, t):
    """Closed-form free response of y'' + 2 zeta wn y' + wn^2 y = 0 (underdamped)."""
    wd = wn * np.sqrt(1.0 - zeta**2)
    return np.exp(-zeta * wn * t) * (y0 * np.cos(wd * t)
                                     + (v0 + zeta * wn * y0) / wd * np.sin(wd * t))


def test_validates_and_declares_fmi_capabilities(seed_vehicle_fmu):
    _, path = seed_vehicle_fmu
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    cs = md.coSimulation
    assert cs.needsExecutionTool is False
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert md.defaultExperiment is not None
    assert float(md.defaultExperiment.stepSize) == 1e-3


def test_model_structure_dependencies(seed_vehicle_fmu):
    _, path = seed_vehicle_fmu
    md = read_model_description(str(path))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    kicks = ["impulse_1", "impulse_2"]  # an impulse changes velocities, so these, at once
    assert deps["F_1"] == sorted(["w_1", "wd_1", *kicks])
    assert deps["F_2"] == sorted(["w_2", "wd_2", *kicks])
    assert deps["der_F_2"] == sorted(["w_1", "w_2", "wd_1", "wd_2", "der_w_2", "der_wd_2",
                                      *kicks])
    for name in ("y1_dot", "y2_dot"):
        assert deps[name] == kicks, name
    for name in ("x_1", "x_2", "v_1", "v_2", "y1", "y2"):
        assert deps[name] == [], name
    assert {u.variable.name for u in md.initialUnknowns} == set(deps)
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["F_1"] == "N" and units["impulse_2"] == "N.s" and units["k1"] == "N/m"


def test_free_response_on_rigid_flat_ground_matches_closed_form(seed_vehicle_fmu):
    """Symmetric car (k1 = k2, c1 = c2): heave and pitch decouple into two oscillators."""
    from vbfmu.fmu import vehicle_start_values

    sc, path = seed_vehicle_fmu
    sv = vehicle_start_values(sc)
    m, I, a, k, c = sv["m"], sv["I"], sv["a"], sv["k1"], sv["c1"]
    assert sv["k2"] == k and sv["c2"] == c
    res = simulate_fmu(str(path), start_time=0.0, stop_time=2.0, step_size=1e-2,
                       output_interval=1e-2, start_values=sv,
                       output=["y1", "y2", "F_1", "F_2", "x_2"])
    t = res["time"]
    # heave y_c = (y1 + y2)/2: m y_c'' + 2c y_c' + 2k y_c = 0
    # pitch th = (y2 - y1)/a: I th'' + c a^2/2 th' + k a^2/2 th = 0
    yc0, vc0 = (sv["y1_0"] + sv["y2_0"]) / 2, (sv["y1_dot_0"] + sv["y2_dot_0"]) / 2
    th0, w0 = (sv["y2_0"] - sv["y1_0"]) / a, (sv["y2_dot_0"] - sv["y1_dot_0"]) / a
    wh, wp = np.sqrt(2 * k / m), np.sqrt(k * a**2 / 2 / I)
    yc = _damped(yc0, vc0, wh, 2 * c / (2 * m * wh), t)
    th = _damped(th0, w0, wp, c * a**2 / 2 / (2 * I * wp), t)
    y1, y2 = yc - a / 2 * th, yc + a / 2 * th
    scale = np.abs(y1).max()
    assert np.abs(res["y1"] - y1).max() < 1e-10 * scale
    assert np.abs(res["y2"] - y2).max() < 1e-10 * scale
    # contact position moves with the car; the rear contact force is the tire force
    assert np.allclose(res["x_2"], sc.x_ref0 + a + sc.speed * t, rtol=0, atol=1e-9)
    assert res["F_1"][0] == pytest.approx(-k * sv["y1_0"] - c * sv["y1_dot_0"], rel=1e-12)


def test_impulse_is_one_velocity_jump_at_the_start_of_the_next_step(seed_vehicle_fmu):
    """Seed eq. (51): M = [[m/4 + I/a^2, m/4 - I/a^2], [m/4 - I/a^2, m/4 + I/a^2]];
    an impulse I0 on the front (y2) gives du'/dt = M^-1 [0, I0]; held for several steps
    it is applied once, set again after a reset it is applied again."""
    import scipy.linalg as sl
    from fmu_helpers import Slave

    from vbfmu.fmu import vehicle_start_values

    sc, path = seed_vehicle_fmu
    sv = vehicle_start_values(sc)
    m, I, a, k, c, I0 = sv["m"], sv["I"], sv["a"], sv["k1"], sv["c1"], 1.2e3
    M = np.array([[m / 4 + I / a**2, m / 4 - I / a**2], [m / 4 - I / a**2, m / 4 + I / a**2]])
    Kt, Ct = np.diag([k, sv["k2"]]), np.diag([c, sv["c2"]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [-np.linalg.solve(M, Kt), -np.linalg.solve(M, Ct)]])
    jump = np.r_[0.0, 0.0, np.linalg.solve(M, [0.0, I0])]
    h, outs = 1e-3, ["y1", "y2", "y1_dot", "y2_dot"]
    s = Slave(path, "impulse", sv)
    try:
        z = np.r_[sv["y1_0"], sv["y2_0"], sv["y1_dot_0"], sv["y2_dot_0"]]
        E = sl.expm(A * h)
        for kstep in range(12):
            # held at I0 for steps 2..5 (one jump), reset, set again at step 8 (second jump)
            imp = I0 if 2 <= kstep <= 5 or kstep == 8 else 0.0
            s.set({"impulse_2": imp})
            s.fmu.doStep(currentCommunicationPoint=kstep * h, communicationStepSize=h)
            if kstep in (2, 8):
                z = z + jump
            z = E @ z
            assert np.allclose(s.get(outs), z, rtol=1e-11, atol=1e-13), kstep
    finally:
        s.close()
    assert abs(jump[3]) > 10.0  # the seed's jump is large (tens of m/s): a real check


def test_polynomial_ground_input_is_integrated_exactly(seed_vehicle_fmu):
    """Ground motion under both contacts quadratic in time, set once at t = 0 (value,
    rate, second rate; the FMU continues each input along its polynomial), against
    solve_ivp on M u'' + Ct u' + Kt u = k w + c wd with the same polynomial."""
    from fmu_helpers import Slave
    from scipy.integrate import solve_ivp

    from vbfmu.fmu import vehicle_start_values

    sc, path = seed_vehicle_fmu
    sv = vehicle_start_values(sc)
    w0, w1, w2 = np.array([1e-3, -2e-3]), np.array([4e-3, 1e-3]), np.array([-2e-2, 3e-2])
    s = Slave(path, "poly", sv)
    try:
        s.set({"w_1": w0[0], "w_2": w0[1], "wd_1": w1[0], "wd_2": w1[1],
               "der_w_1": w1[0], "der_w_2": w1[1], "der_wd_1": w2[0], "der_wd_2": w2[1],
               "der2_w_1": w2[0], "der2_w_2": w2[1]})
        h, n = 2e-3, 250
        got = []
        for k in range(n):
            s.fmu.doStep(k * h, h)
            got.append(s.get(["y1", "y2", "F_1", "F_2"]))
        got = np.array(got)
    finally:
        s.close()
    M, Ct, Kt = sc.vehicle.rigid_ground_matrices()
    kt, ct = sc.vehicle.k_tire, sc.vehicle.c_tire

    def ground(t):
        return w0 + w1 * t + w2 * t * t / 2, w1 + w2 * t

    def rhs(t, z):
        w, wd = ground(t)
        return np.r_[z[2:], np.linalg.solve(M, kt * w + ct * wd - Ct @ z[2:] - Kt @ z[:2])]

    tt = h * np.arange(1, n + 1)
    z0 = np.r_[sc.u0, sc.ud0]
    sol = solve_ivp(rhs, (0, tt[-1]), z0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=tt)
    y = sol.y[:2].T
    assert np.abs(got[:, :2] - y).max() < 1e-9 * np.abs(y).max()
    w, wd = ground(tt[:, None])
    F = -kt * (y - w) - ct * (sol.y[2:].T - wd)       # compression positive
    assert np.abs(got[:, 2:] - F).max() < 1e-8 * np.abs(F).max()
