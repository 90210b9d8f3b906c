"""The bridge FMU: FMI conformance and moving-force responses against independent truth."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

pytestmark = pytest.mark.fmu

L, RHO, EI, V, F0 = 400.0, 800.0, 7.0e8, 18.0, 1.0e5


def _table(t, **cols):
    arr = np.zeros(len(t), dtype=[("time", float)] + [(k, float) for k in cols])
    arr["time"] = t
    for k, v in cols.items():
        arr[k] = v
    return arr


@pytest.fixture(scope="module")
def ss_bridge(fmu_dir):
    """Simply supported bridge, 5 sine modes (the exact modes), one moving contact."""
    from fmu_helpers import seed_scenario

    from vbfmu.fmu import bridge_spec, bridge_start_values, ensure_fmu

    sc = seed_scenario(
        vehicle={"type": "moving_force", "forces": [F0], "offsets": [0.0], "speed": V},
        bridge={"L": L, "rho": RHO, "EI": EI, "n_modes": 5, "support": "simply-supported",
                "basis": "sine"})
    return ensure_fmu(bridge_spec(sc), fmu_dir), bridge_start_values(sc)


def test_validates_and_outputs_do_not_depend_on_inputs(seed_fmus):
    _, fmus = seed_fmus
    path = fmus["bridge"]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.coSimulation.needsExecutionTool is False
    names = {u.variable.name for u in md.outputs}
    assert {"w_1", "wd_2", "der_w_1", "der_wd_2", "w_mid", "q3", "qd1"} <= names
    for u in md.outputs:
        assert u.dependencies == [], u.variable.name


def _fryba_mid(t, n, t_enter=0.0):
    """Mid-span deflection of a simply supported beam under F0 moving at V (Fryba's series,
    n terms, undamped, at rest until the force enters at ``t_enter``); upward positive."""
    s = np.clip(t - t_enter, 0.0, None)
    w = np.zeros_like(t)
    for k in range(1, n + 1):
        wk = (k * np.pi / L) ** 2 * np.sqrt(EI / RHO)
        Om = k * np.pi * V / L
        qk = -(2 * F0 / (RHO * L)) / (wk**2 - Om**2) * (np.sin(Om * s) - Om / wk * np.sin(wk * s))
        w += qk * np.sin(k * np.pi / 2)
    return w


def test_constant_moving_force_matches_fryba_series(ss_bridge):
    path, sv = ss_bridge
    t = np.linspace(0.0, 20.0, 3)
    res = simulate_fmu(str(path), start_time=0.0, stop_time=20.0, step_size=1e-2,
                       output_interval=1e-2, start_values=sv,
                       input=_table(t, x_1=V * t, v_1=V, F_1=F0, der_F_1=0.0, der2_F_1=0.0),
                       output=["w_mid", "w_1"])
    ref = _fryba_mid(res["time"], 5)
    assert np.abs(res["w_mid"] - ref).max() < 1e-9 * np.abs(ref).max()


def test_force_entering_inside_a_step(ss_bridge):
    """The contact enters the span at t = 10/V = 0.5556 s, inside a step of 0.01 s."""
    path, sv = ss_bridge
    t = np.linspace(0.0, 10.0, 3)
    res = simulate_fmu(str(path), start_time=0.0, stop_time=10.0, step_size=1e-2,
                       output_interval=1e-2, start_values=sv,
                       input=_table(t, x_1=-10.0 + V * t, v_1=V, F_1=F0, der_F_1=0.0,
                                    der2_F_1=0.0),
                       output=["w_mid"])
    ref = _fryba_mid(res["time"], 5, t_enter=10.0 / V)
    assert np.abs(res["w_mid"] - ref).max() < 1e-9 * np.abs(ref).max()


def test_seed_bridge_two_forces_match_direct_modal_integration(seed_fmus):
    """Seed clamped-clamped cosine basis, two forces a apart, vs solve_ivp on M q'' + K q = Q."""
    from scipy.integrate import solve_ivp

    from vbfmu.fmu import bridge_start_values
    from vbfmu.physics.basis import make_basis

    sc, fmus = seed_fmus
    a = sc.vehicle.offsets[1]
    T = 8.0
    t = np.linspace(0.0, T, 3)
    res = simulate_fmu(str(fmus["bridge"]), start_time=0.0, stop_time=T, step_size=1e-3,
                       output_interval=1e-2, start_values=bridge_start_values(sc),
                       input=_table(t, x_1=V * t, x_2=a + V * t, v_1=V, v_2=V, F_1=F0,
                                    F_2=0.5 * F0),
                       output=["q1", "q2", "q3", "w_1", "w_2", "w_mid"])
    b = make_basis("clamped-clamped", "cosine", 3, L)
    M = RHO * L * (np.ones((3, 3)) + 0.5 * np.eye(3))           # int phi_i phi_j = L(1 + d_ij/2)
    K = EI * np.diag((2 * np.pi * np.arange(1, 4) / L) ** 4 * L / 2)

    def rhs(tt, z):
        Q = -(b.phi(V * tt) * F0 + b.phi(a + V * tt) * 0.5 * F0)
        return np.r_[z[3:], np.linalg.solve(M, Q - K @ z[:3])]

    sol = solve_ivp(rhs, (0.0, T), np.zeros(6), method="DOP853", rtol=1e-12, atol=1e-14,
                    t_eval=res["time"], max_step=0.05)
    q = sol.y[:3].T
    scale = np.abs(q).max()
    for i in range(3):
        assert np.abs(res[f"q{i + 1}"] - q[:, i]).max() < 1e-8 * scale
    w1 = np.array([b.phi(V * tt) @ qq for tt, qq in zip(res["time"], q, strict=True)])
    assert np.abs(res["w_1"] - w1).max() < 1e-8 * np.abs(w1).max()


@pytest.mark.parametrize("convective", [False, True])
def test_rate_outputs_are_the_time_derivatives_of_the_outputs(ss_bridge, convective):
    """der_w_j is dw_j/dt along the moving contact (central differences of w_j), der_wd_j
    is d(wd_j)/dt; with the convective term wd_j is the total derivative der_w_j."""
    path, sv = ss_bridge
    h, T = 2e-3, 6.0
    t = np.linspace(0.0, T, 3)
    res = simulate_fmu(str(path), start_time=0.0, stop_time=T, step_size=h, output_interval=h,
                       start_values=dict(sv, convective=convective),
                       input=_table(t, x_1=20.0 + V * t, v_1=V, F_1=F0),
                       output=["w_1", "wd_1", "der_w_1", "der_wd_1"])
    i = slice(1, -1)
    fd_w = (res["w_1"][2:] - res["w_1"][:-2]) / (2 * h)
    fd_wd = (res["wd_1"][2:] - res["wd_1"][:-2]) / (2 * h)
    assert np.abs(res["der_w_1"][i] - fd_w).max() < 1e-4 * np.abs(fd_w).max()
    assert np.abs(res["der_wd_1"][i] - fd_wd).max() < 1e-3 * np.abs(fd_wd).max()
    if convective:
        assert np.array_equal(res["wd_1"], res["der_w_1"])
    else:  # the seed's damper velocity drops v dw/dx: a clearly different signal
        assert np.abs(res["wd_1"] - res["der_w_1"]).max() > 1e-2 * np.abs(fd_w).max()


def test_clamped_eigen_basis_matches_textbook_modes(fmu_dir):
    """Complete clamped-clamped basis (exact eigenfunctions, antisymmetric ones included):
    each coordinate is a mode, q_k'' + omega_k^2 q_k = -phi_k(x(t)) F / m_k, with the
    textbook roots of cos(l) cosh(l) = 1 and m_k by quadrature."""
    from fmu_helpers import seed_scenario
    from scipy.integrate import solve_ivp

    from vbfmu.fmu import bridge_spec, bridge_start_values, ensure_fmu
    from vbfmu.physics.basis import make_basis

    n = 4
    sc = seed_scenario(
        vehicle={"type": "moving_force", "forces": [F0], "offsets": [0.0], "speed": V},
        bridge={"L": L, "rho": RHO, "EI": EI, "n_modes": n, "support": "clamped-clamped",
                "basis": "eigen"})
    path = ensure_fmu(bridge_spec(sc), fmu_dir, backend="pythonfmu")
    assert path.name == "bridge_clamped-clamped_eigen_n4_nc1.fmu"
    T = 15.0
    t = np.linspace(0.0, T, 3)
    res = simulate_fmu(str(path), start_time=0.0, stop_time=T, step_size=1e-2,
                       output_interval=5e-2, start_values=bridge_start_values(sc),
                       input=_table(t, x_1=50.0 + V * t, v_1=V, F_1=F0),
                       output=[f"q{k}" for k in range(1, n + 1)] + ["w_1"])
    lam = np.array([4.7300407448627, 7.8532046240958, 10.9956078380017, 14.1371654912575])
    om = lam**2 * np.sqrt(EI / (RHO * L**4))
    b = make_basis("clamped-clamped", "eigen", n, L)
    xs = np.linspace(0.0, L, 40001)
    mk = RHO * np.trapezoid(b.phi(xs) ** 2, xs, axis=0)

    def rhs(tt, z):
        return np.r_[z[n:], -b.phi(50.0 + V * tt) * F0 / mk - om**2 * z[:n]]

    sol = solve_ivp(rhs, (0.0, T), np.zeros(2 * n), method="DOP853", rtol=1e-12,
                    atol=1e-16, t_eval=res["time"], max_step=0.05)
    for k in range(n):
        ref = sol.y[k]
        assert np.abs(res[f"q{k + 1}"] - ref).max() < 1e-8 * np.abs(ref).max(), k
    assert np.abs(sol.y[1]).max() > 1e-2 * np.abs(sol.y[0]).max()  # antisymmetric mode moves


def test_moving_forces_match_the_monolithic_solver(fmu_dir):
    """Two constant moving forces on the seed bridge: the bridge FMU alone (input table)
    against vbfmu's monolithic solver on the same moving-force experiment."""
    from fmu_helpers import seed_scenario

    from vbfmu.fmu import bridge_spec, bridge_start_values, ensure_fmu
    from vbfmu.monolithic.solver import solve_monolithic

    T, a = 8.0, 4.5
    sc = seed_scenario(vehicle={"type": "moving_force", "forces": [F0, 0.5 * F0],
                                "offsets": [0.0, a], "speed": V},
                       time={"t_end": T, "output_dt": 0.05})
    mono = solve_monolithic(sc)
    path = ensure_fmu(bridge_spec(sc), fmu_dir)
    t = np.linspace(0.0, T, 3)
    res = simulate_fmu(str(path), start_time=0.0, stop_time=T, step_size=1e-3,
                       output_interval=0.05, start_values=bridge_start_values(sc),
                       input=_table(t, x_1=V * t, x_2=a + V * t, v_1=V, v_2=V, F_1=F0,
                                    F_2=0.5 * F0),
                       output=["q1", "q2", "q3", "w_mid", "w_1", "w_2"])
    assert np.allclose(res["time"], mono.time, rtol=0, atol=1e-9)
    for fmu_name, ch in (("q1", "bridge.q1"), ("q3", "bridge.q3"),
                         ("w_mid", "bridge.w_mid"), ("w_1", "contact.p1.w"),
                         ("w_2", "contact.p2.w")):
        ref = mono[ch]
        # the monolithic reference runs at rtol 1e-9
        assert np.abs(res[fmu_name] - ref).max() < 1e-7 * np.abs(ref).max(), ch
