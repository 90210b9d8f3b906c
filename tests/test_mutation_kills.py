"""Tests written for mutants that survived tools/mutation.py and change what a user sees
(docs/validation.md, "Mutation testing"); each checks the behaviour against an
independent statement of it, not against the code's own numbers."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import vbfmu
from vbfmu.cosim.grid import regular_steps
from vbfmu.physics.road import ISO8608Road

SEED = "experiments/seed_bridge.yaml"


def test_iso_road_starting_elsewhere_is_the_same_road_shifted():
    """r(x) = sum A_k cos(2 pi n_k (x - x_start) + phi_k): a road starting at x_start is
    the x_start = 0 road moved by x_start (the interpolation grid moves with it), and both
    equal the exact harmonic sum to the interpolation error."""
    a = ISO8608Road("C", 1, 50.0, 0.1, 3.0, 0.0)
    b = ISO8608Road("C", 1, 50.0, 0.1, 3.0, 7.5)
    x = np.linspace(0.0, 40.0, 997)
    np.testing.assert_allclose(b.elevation(x + 7.5), a.elevation(x), rtol=0, atol=1e-12)
    exact = np.sum(a.amplitudes[:, None]
                   * np.cos(2 * np.pi * a.n[:, None] * x[None, :] + a.phases[:, None]), 0)
    assert np.max(np.abs(a.elevation(x) - exact)) < 2e-3 * np.max(np.abs(exact))
    np.testing.assert_allclose(a.harmonic_sum(x), exact, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.harmonic_sum(x + 7.5), exact, rtol=0, atol=1e-12)


def test_iterative_counters_count_the_passes():
    """Each step is one pass plus one per rollback: iterations = steps + rollbacks, and
    every pass is one doStep of each unit."""
    r = vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.05},
                       master={"algorithm": "iterative", "iterations": 3})
    c = r.counters
    assert c["steps"] == 50 and c["rollbacks"] > 0
    assert c["iterations"] == c["steps"] + c["rollbacks"] == c["doStep_vehicle"]
    r = vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.05},
                       master={"algorithm": "iterative", "iterations": 1})
    assert r.counters["iterations"] == 50 and r.counters["rollbacks"] == 0


def test_regular_steps_need_the_two_steps_before_to_be_regular():
    h = 1e-3
    tc = np.array([0, 1, 2, 3, 3.5, 4.5, 5.5, 6.5, 7.5]) * h
    # step i (tc[i] -> tc[i+1]) is regular when it and the two before it have length h
    assert list(regular_steps(tc, h)) == [False, False, True, False, False, False, True,
                                          True]


def test_stability_monitor_calls_any_non_finite_signal_unstable():
    """NaN in any one of the coupling signals or states is 'non-finite', even when the
    energy (which does not use it) is finite."""
    from vbfmu.cosim.observers import StabilityMonitor
    from vbfmu.scenario import build_scenario

    sc = build_scenario(vbfmu.load_experiment(SEED))
    nv, n = sc.vehicle.nv, sc.bridge.n
    for bad in ("co", "go", "vstate", "gstate"):
        arrays = {"co": np.zeros(4), "go": np.zeros(8), "vstate": np.zeros(2 * nv),
                  "gstate": np.zeros(2 * n)}
        arrays[bad][-1] = np.nan
        c = SimpleNamespace(nc=2, vehicle_states=lambda: (np.zeros(nv), np.zeros(nv)),
                            ground_states=lambda: (np.zeros(n), np.zeros(n)), **arrays)
        mon = StabilityMonitor(sc, c, window=1)
        assert mon.check() == "outputs became non-finite (NaN or inf)", bad
    c = SimpleNamespace(nc=2, vehicle_states=lambda: (np.zeros(nv), np.zeros(nv)),
                        ground_states=lambda: (np.zeros(n), np.zeros(n)), co=np.zeros(4),
                        go=np.zeros(8), vstate=np.zeros(2 * nv), gstate=np.zeros(2 * n))
    assert StabilityMonitor(sc, c, window=1).check() is None


def test_a_contact_dof_given_by_index_is_that_dof():
    base = {"type": "linear", "speed": 10.0, "dofs": ["zu", "zs"],
            "M": [[35.0, 0.0], [0.0, 250.0]], "C": [[0.0, 0.0], [0.0, 0.0]],
            "K": [[16000.0, -16000.0], [-16000.0, 16000.0]]}
    tire = {"name": "wheel", "offset": 0.0, "k": 160000.0, "c": 0.0}
    by_name = vbfmu.load_experiment({"vehicle": {**base, "contacts": [{**tire, "dof": "zu"}]},
                                     "time": {"t_end": 1.0}})
    by_index = vbfmu.load_experiment({"vehicle": {**base, "contacts": [{**tire, "dof": 0}]},
                                      "time": {"t_end": 1.0}})
    a, b = by_name.vehicle.build(), by_index.vehicle.build()
    assert [c.dof for c in a.contacts] == [c.dof for c in b.contacts] == [0]
    with pytest.raises(vbfmu.errors.ConfigError, match="vehicle"):
        vbfmu.load_experiment({"vehicle": {**base, "contacts": [{**tire, "dof": 2}]},
                               "time": {"t_end": 1.0}})


def test_iso_road_harmonics_are_those_of_the_band():
    """n_k = k / length for every k with n_min <= n_k <= n_max, and no other."""
    for length, lo, hi in ((500.0, 0.01, 3.0), (50.0, 0.1, 3.0), (37.0, 0.25, 1.3)):
        a = ISO8608Road("C", 1, length, lo, hi, 0.0)
        k = np.arange(int(np.ceil(lo * length - 1e-9)), int(np.floor(hi * length + 1e-9)) + 1)
        np.testing.assert_allclose(a.n, k / length, rtol=1e-12)


def test_a_monotone_energy_rise_by_1e3_in_8_samples_is_unstable():
    from vbfmu.cosim.observers import StabilityMonitor
    from vbfmu.scenario import build_scenario

    sc = build_scenario(vbfmu.load_experiment(SEED))
    nv, n = sc.vehicle.nv, sc.bridge.n
    c = SimpleNamespace(nc=2, vehicle_states=lambda: (np.zeros(nv), np.zeros(nv)),
                        ground_states=lambda: (np.zeros(n), np.zeros(n)), co=np.zeros(4),
                        go=np.zeros(8), vstate=np.zeros(2 * nv), gstate=np.zeros(2 * n))

    def verdicts(energies):
        mon = StabilityMonitor(sc, c, window=4)
        it = iter(energies)
        mon.energy = lambda: next(it)
        return [mon.check() for _ in energies]

    rising = [1.0] * 3 + [3.0 ** k for k in range(1, 12)]  # x6561 over 8 samples
    v = verdicts(rising)
    first = next(i for i, x in enumerate(v) if x is not None)
    assert "rose monotonically by x6.56e+03 in 32 steps" in v[first]  # 3^8, 8 x window
    # the rule stated independently: the last 9 samples rise strictly, by more than 1e3
    want = next(i for i in range(8, len(rising)) if all(
        b > a for a, b in zip(rising[i - 8:i], rising[i - 7:i + 1], strict=True))
        and rising[i] > 1e3 * rising[i - 8])
    assert first == want == 10
    assert all(x is None for x in verdicts([1.0, 2.0] * 20))  # bounded: never
    assert all(x is None for x in verdicts([2.0 ** k for k in range(12)]))  # x256 in 8


def test_profiles_need_strictly_increasing_positions():
    from vbfmu.physics.road import TabulatedRoad

    TabulatedRoad([0.0, 1.0, 2.0], [0.0, 0.1, 0.0])
    with pytest.raises(ValueError, match=r"strictly increasing: x\[2\] = 1 after x\[1\] = 1"):
        TabulatedRoad([0.0, 1.0, 1.0, 2.0], [0.0, 0.1, 0.1, 0.0])
    with pytest.raises(ValueError, match=r"x\[3\] = 1.5 after x\[2\] = 2"):
        TabulatedRoad([0.0, 1.0, 2.0, 1.5], [0.0, 0.1, 0.1, 0.0])


def test_bridge_damping_ratio_below_one():
    """zeta in [0, 1): the physics and the bridge FMU's parameter check (what another FMI
    tool setting zeta meets) agree."""
    from vbfmu.physics.bridge import BRIDGE_PARAMS, BridgeParams
    from vbfmu.physics.params import check_params

    ok = {"L": 10.0, "rho": 1.0, "EI": 1.0, "zeta": 0.99}
    BridgeParams(L=10.0, rho=1.0, EI=1.0, n=2, zeta=0.99)
    check_params(BRIDGE_PARAMS, ok)
    check_params(BRIDGE_PARAMS, {"L": 0.5, "rho": 0.5, "EI": 0.5, "zeta": 0.0})  # > 0 only
    for key in ("L", "rho", "EI"):
        with pytest.raises(ValueError, match=f"parameter {key} = 0"):
            check_params(BRIDGE_PARAMS, {**ok, key: 0.0})
    for z in (1.0, 1.5, -0.1):
        with pytest.raises(ValueError, match="zeta"):
            BridgeParams(L=10.0, rho=1.0, EI=1.0, n=2, zeta=z)
        with pytest.raises(ValueError, match="parameter zeta"):
            check_params(BRIDGE_PARAMS, {**ok, "zeta": z})


def test_a_contact_on_a_missing_dof_is_refused_with_the_range():
    from vbfmu.physics.vehicle import Contact, LinearVehicle

    M = np.eye(2)
    with pytest.raises(ValueError, match=r"dof 5 out of range 0\.\.1"):
        LinearVehicle("v", ("a", "b"), M, np.zeros((2, 2)), np.eye(2),
                      (Contact("c", 0.0, 5, 1.0),))


def test_default_extrapolation_is_order_1():
    """The README's default (master.extrapolation: 1) is what a run without the key does."""
    exp = {k: v for k, v in vbfmu.load_experiment(SEED).model_dump(exclude={"source"}).items()
           if v is not None}
    exp["master"] = {"step": 1e-3}
    exp["time"] = {"t_end": 0.05, "output_dt": 0.01}
    runs = {p: vbfmu.simulate({**exp, "master": {"step": 1e-3, "extrapolation": p}},
                              backend="inprocess") for p in (1, 2)}
    default = vbfmu.simulate(exp, backend="inprocess")
    np.testing.assert_array_equal(default["vehicle.y1"], runs[1]["vehicle.y1"])
    assert np.any(default["vehicle.y1"] != runs[2]["vehicle.y1"])


# -- run 2's survivors (docs/validation.md) ------------------------------------------------


def _sine_bridge(n=1, L=10.0, rho=500.0, EI=2.0e7, zeta=0.05):
    from vbfmu.physics.bridge import Bridge, BridgeParams

    return Bridge(BridgeParams(L=L, rho=rho, EI=EI, n=n, support="simply-supported",
                               basis="sine", zeta=zeta))


def test_an_unloaded_bridge_mode_decays_as_a_damped_oscillator():
    """A simply supported beam's mode k has omega_k = (k pi / L)^2 sqrt(EI / rho); with the
    modal damping ratio zeta and no load its coordinate is
    e^(-zeta w t) (eta0 cos(w_d t) + (eta0' + zeta w eta0) / w_d sin(w_d t)),
    w_d = w sqrt(1 - zeta^2)."""
    from vbfmu.physics.bridge_step import BridgeStepper

    L, rho, EI, zeta = 10.0, 500.0, 2.0e7, 0.05
    st = BridgeStepper(_sine_bridge(n=2, L=L, rho=rho, EI=EI, zeta=zeta), 1)
    w = (np.arange(1, 3) * np.pi / L) ** 2 * np.sqrt(EI / rho)
    wd = w * np.sqrt(1.0 - zeta**2)
    eta0 = np.array([[1e-3, 0.2], [-4e-4, 0.05]])
    u = np.array([-50.0, 0.0, 0.0, 0.0, 0.0])   # the contact parked off the span, F = 0
    eta, h = eta0.copy(), 0.01
    for k in range(1, 38):
        eta = st.step(eta, u, h)
        t = k * h
        a, b = eta0[:, 0], (eta0[:, 1] + zeta * w * eta0[:, 0]) / wd
        e = np.exp(-zeta * w * t)
        want = e * (a * np.cos(wd * t) + b * np.sin(wd * t))
        want_d = e * ((-zeta * w * a + wd * b) * np.cos(wd * t)
                      - (zeta * w * b + wd * a) * np.sin(wd * t))
        np.testing.assert_allclose(eta[:, 0], want, rtol=0, atol=1e-12 * np.abs(a).max())
        np.testing.assert_allclose(eta[:, 1], want_d, rtol=0,
                                   atol=1e-11 * np.abs(eta0[:, 1]).max())


def test_a_loaded_contact_off_the_span_leaves_the_bridge_at_rest():
    """Off the span a contact rides on rigid ground and puts no force on the bridge
    (physics/contact.py): one approaching at 20 m/s and one parked beyond the span, both
    pushing 10 kN, leave it at rest."""
    from vbfmu.physics.bridge_step import BridgeStepper

    st = BridgeStepper(_sine_bridge(n=3), 2)
    # [x1, x2, v1, v2, F1, F2, der_F1, der_F2, der2_F1, der2_F2]
    u = np.array([-5.0, 30.0, 20.0, 0.0, 1e4, 1e4, 0.0, 0.0, 0.0, 0.0])
    eta = st.step(np.zeros((3, 2)), u, 0.1)
    assert np.all(eta == 0.0)


def test_a_step_is_cut_where_a_contact_enters_the_span():
    """A contact entering the span inside a step loads the bridge only from the entry time
    on: one step of h equals a step to the entry (off the span, free vibration) and one
    from it (on the span), for a contact at 1 m/s with a slower parked one beside it."""
    from vbfmu.physics.bridge_step import BridgeStepper

    st = BridgeStepper(_sine_bridge(n=1), 2)
    eta0 = np.array([[2e-4, -0.01]])
    u = np.array([-0.03, 4.0, 1.0, 0.0, 2e4, 5e3, 0.0, 0.0, 0.0, 0.0])
    h, tc = 0.1, 0.03
    one = st.step(eta0, u, h)
    free = st.step(eta0, u, tc)
    two = st.step(free, st.advance(u, tc), h - tc)
    np.testing.assert_allclose(one, two, rtol=1e-12, atol=1e-16)


def test_substeps_keep_the_fastest_basis_wave_within_substep_phase():
    """The fastest basis function of a sine basis with n terms, sin(n pi x / L), moves
    n pi v hs / L rad under a contact at speed v in a substep hs: a step is split into the
    fewest equal substeps that keep this within SUBSTEP_PHASE."""
    import math

    from vbfmu.physics.bridge_step import SUBSTEP_PHASE, BridgeStepper

    L, n = 10.0, 3
    st = BridgeStepper(_sine_bridge(n=n, L=L), 1)
    for v, h in ((20.0, 0.1), (2.5, 0.01), (0.5, 0.2), (-7.0, 0.05)):
        subs = st.substeps([1.0 if v > 0 else 9.0], [v], h)
        m = max(1, math.ceil(h * abs(v) * n * np.pi / L / SUBSTEP_PHASE))
        assert len(subs) == m, (v, h)
        starts = [a for a, _ in subs]
        np.testing.assert_allclose([hs for _, hs in subs], h / m, rtol=1e-12)
        np.testing.assert_allclose(starts, np.arange(m) * h / m, rtol=0, atol=1e-15)


def test_ground_motion_and_rates_under_moving_contacts():
    """w(x, t) = sum_k q_k(t) sin(b_k x), b_k = k pi / L, seen along x_j + v_j t:
    der_w = w_t + v w_x; with the convective term wd = der_w and
    der_wd = w_tt + 2 v w_xt + v^2 w_xx, without it wd = w_t and der_wd = w_tt + v w_xt;
    unloaded, q_k'' = -omega_k^2 q_k - 2 zeta omega_k q_k' (M = rho L / 2 per term)."""
    from vbfmu.physics.bridge_step import BridgeStepper

    L, rho, EI, zeta = 10.0, 500.0, 2.0e7, 0.05
    br = _sine_bridge(n=3, L=L, rho=rho, EI=EI, zeta=zeta)
    b = np.arange(1, 4) * np.pi / L
    om = b**2 * np.sqrt(EI / rho)
    eta = np.array([[1e-3, 0.3], [-2e-4, 0.1], [5e-5, -0.02]])
    q, qd = eta[:, 0] / np.sqrt(rho * L / 2), eta[:, 1] / np.sqrt(rho * L / 2)
    qdd = -om**2 * q - 2 * zeta * om * qd
    x, v = np.array([2.0, 7.3]), np.array([12.0, 12.0])
    u = np.concatenate([x, v, np.zeros(6)])
    S, C = np.sin(np.outer(x, b)), np.cos(np.outer(x, b))
    w, wt, wtt = S @ q, S @ qd, S @ qdd
    wx, wxt, wxx = C @ (b * q), C @ (b * qd), -S @ (b * b * q)
    for convective in (True, False):
        out = BridgeStepper(br, 2, convective=convective).outputs(eta, u)
        np.testing.assert_allclose(out["q"], q, rtol=1e-13)
        np.testing.assert_allclose(out["w"], w, rtol=1e-12)
        np.testing.assert_allclose(out["der_w"], wt + v * wx, rtol=1e-12)
        if convective:
            wd, der_wd = wt + v * wx, wtt + 2 * v * wxt + v * v * wxx
        else:
            wd, der_wd = wt, wtt + v * wxt
        np.testing.assert_allclose(out["wd"], wd, rtol=1e-12)
        np.testing.assert_allclose(out["der_wd"], der_wd, rtol=1e-12)


def test_a_tabulated_profile_is_the_hermite_cubic_of_its_points():
    """Through every point, with the slope of the parabola through it and its neighbours
    (the first or last three at the ends), cubic Hermite in between - at a segment's middle
    r = (r0 + r1) / 2 + h (s0 - s1) / 8, r' = 3 (r1 - r0) / (2 h) - (s0 + s1) / 4,
    r'' = (s1 - s0) / h - on a uniform and on a non-uniform grid; a contact at speed v
    sees (r, v r', v^2 r'')."""
    from vbfmu.physics.road import TabulatedRoad

    r = np.array([0.0, 0.03, -0.01, 0.05, 0.02, -0.04, 0.0])
    for x in (3.0 + 0.5 * np.arange(7), np.array([0.0, 0.2, 0.9, 1.0, 1.8, 2.1, 3.0])):
        road = TabulatedRoad(x, r)
        s = np.empty(7)
        for i in range(7):
            j = min(max(i - 1, 0), 4)
            s[i] = np.polyval(np.polyder(np.polyfit(x[j:j + 3], r[j:j + 3], 2)), x[i])
        np.testing.assert_allclose(road.elevation(x), r, rtol=0, atol=1e-14)
        np.testing.assert_allclose(road.slope(x), s, rtol=1e-9, atol=1e-12)
        h = np.diff(x)
        xm = x[:-1] + h / 2
        rm = (r[:-1] + r[1:]) / 2 + h * (s[:-1] - s[1:]) / 8
        dm = 3 * (r[1:] - r[:-1]) / (2 * h) - (s[:-1] + s[1:]) / 4
        cm = (s[1:] - s[:-1]) / h
        np.testing.assert_allclose(road.elevation(xm), rm, rtol=0, atol=1e-13)
        np.testing.assert_allclose(road.slope(xm), dm, rtol=0, atol=1e-11)
        np.testing.assert_allclose(road.curvature(xm), cm, rtol=0, atol=1e-9)
        w, wd, wdd = road.motion(xm, 12.5, order=2)
        np.testing.assert_allclose(w, rm, rtol=0, atol=1e-13)
        np.testing.assert_allclose(wd, 12.5 * dm, rtol=0, atol=1e-9)
        np.testing.assert_allclose(wdd, 12.5**2 * cm, rtol=0, atol=1e-7)


def test_iso8608_class_levels_and_the_variance_of_a_road():
    """ISO 8608's geometric means G_d(n0 = 0.1 cycles/m): 16, 64, 256, ..., 262144
    x 1e-6 m^3 for classes A-H; each harmonic carries the variance G_d(n_k) dn, so a road's
    variance is that sum, and (Parseval) the mean square of its profile over a period."""
    from vbfmu.physics.road import iso8608_gd_n0

    for i, c in enumerate("ABCDEFGH"):
        assert iso8608_gd_n0(c) == pytest.approx((16, 64, 256, 1024, 4096, 16384, 65536,
                                                  262144)[i] * 1e-6, rel=1e-12)
    road = ISO8608Road("D", 3, 200.0, 0.05, 2.0)
    n = np.arange(10, 401) / 200.0
    want = float(np.sum(1024e-6 * (n / 0.1) ** -2.0 / 200.0))
    assert road.variance() == pytest.approx(want, rel=1e-12)
    x = np.linspace(0.0, 200.0, 4096, endpoint=False)
    assert np.mean(road.harmonic_sum(x) ** 2) == pytest.approx(want, rel=1e-9)
    assert np.mean(road.elevation(x) ** 2) == pytest.approx(want, rel=1e-2)


@pytest.mark.parametrize("length", [-10.0, 0.0, float("inf")])
def test_an_iso8608_road_needs_a_finite_positive_length(length):
    with pytest.raises(ValueError, match="ISO 8608 profile length must be > 0"):
        ISO8608Road("C", 0, length)


def test_a_parameter_out_of_bounds_is_named_with_its_rule_and_unit():
    """check_params' documented message: 'parameter m = -1 must be > 0 (mass [kg])', a
    dimensionless parameter's unit shown as '-'."""
    from vbfmu.physics.params import Param, check_params

    with pytest.raises(ValueError) as e:
        check_params([Param("m", "kg", "mass", gt=0.0)], {"m": -1})
    assert str(e.value) == "parameter m = -1 must be > 0 (mass [kg])"
    with pytest.raises(ValueError) as e:
        check_params([Param("zeta", "", "damping ratio", ge=0.0, lt=1.0)], {"zeta": 1.5})
    assert str(e.value) == "parameter zeta = 1.5 must be < 1 (damping ratio [-])"


def test_without_rates_two_samples_give_the_secant():
    """use_rates false, order 1: the line through the newest two values (extrapolation.py)
    - a signal linear in time is continued exactly from its second sample on."""
    from vbfmu.cosim.extrapolation import SignalHistory

    h = SignalHistory(2, order=1, use_rates=False)
    h.push(0.0, np.array([1.0, -2.0]))
    h.push(0.1, np.array([1.5, -2.2]))
    v, r, _ = h.poly(0.1)
    np.testing.assert_allclose(v, [1.5, -2.2])
    np.testing.assert_allclose(r, [5.0, -2.0], rtol=1e-12)
    h2 = SignalHistory(2, order=2, use_rates=False)
    h2.push(0.0, np.array([1.0, -2.0]))
    h2.push(0.1, np.array([1.5, -2.2]))
    np.testing.assert_allclose(h2.poly(0.1)[1], [5.0, -2.0], rtol=1e-12)  # order 2: too few


def test_the_iterative_algorithm_counts_the_steps_it_could_not_converge():
    """not_converged (summary.json): the steps whose passes still changed the coupling
    signals by more than iteration_tol after the last pass - none with a loose tolerance,
    every step with one no two passes meet."""
    loose = vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.02},
                           master={"algorithm": "iterative", "iterations": 3,
                                   "iteration_tol": 0.5})
    assert loose.counters["not_converged"] == 0
    assert loose.counters["iterations"] == 2 * loose.counters["steps"]  # converged at pass 2
    tight = vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.02},
                           master={"algorithm": "iterative", "iterations": 2,
                                   "iteration_tol": 1e-300})
    assert tight.counters["not_converged"] == tight.counters["steps"] == 20


def test_the_samples_just_before_and_after_an_impulse():
    """At an impulse off the output grid the result holds two samples at t_imp: the state
    just before it and just after it; the displacements agree and the velocities jump by
    M^-1 S^T I (impulse-momentum: nothing else acts in no time)."""
    r = vbfmu.simulate("experiments/seed_bridge_impulse.yaml", backend="inprocess",
                       time={"t_end": 0.05},
                       events={"impulse": {"I0": 1200.0, "contact": "front", "t": 0.0155}})
    veh = r.scenario.vehicle
    at = np.flatnonzero(np.isclose(r.time, 0.0155, rtol=0, atol=1e-12))
    assert at.size == 2
    u = np.column_stack([r[f"vehicle.{d}"] for d in veh.dofs])[at]
    ud = np.column_stack([r[f"vehicle.{d}_dot"] for d in veh.dofs])[at]
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(ud))
    np.testing.assert_allclose(u[1], u[0], rtol=0, atol=1e-12)
    kick = np.zeros(veh.nc)
    kick[[c.name for c in veh.contacts].index("front")] = 1200.0
    np.testing.assert_allclose(ud[1] - ud[0],
                               np.linalg.solve(veh.M, veh.contact_selector().T @ kick),
                               rtol=1e-9)


def test_the_energy_rise_message_gives_the_ratio_whatever_the_scale(monkeypatch):
    """'energy rose monotonically by x<last / first>': the factor is a ratio, the same
    for an energy of 2.5 kJ as of 1 J. (The ceiling rule, 1e4 times the run's energy
    scale, would stop these energies first; it is tested in test_cosim_stability.py and
    left out here.)"""
    import vbfmu.cosim.observers as observers
    from vbfmu.cosim.observers import StabilityMonitor
    from vbfmu.scenario import build_scenario

    monkeypatch.setattr(observers, "CEILING", float("inf"))

    sc = build_scenario(vbfmu.load_experiment(SEED))
    mon = StabilityMonitor(sc, None, window=4)
    it = iter([2500.0 * 3.0 ** k for k in range(12)])
    mon.energy = lambda: next(it)
    mon.c = SimpleNamespace(co=np.zeros(4), go=np.zeros(8), vstate=np.zeros(4),
                            gstate=np.zeros(6))
    v = [mon.check() for _ in range(12)]
    assert v[:9] == [None] * 9  # the rule needs nine samples
    assert v[9] == "energy rose monotonically by x6.56e+03 in 32 steps"  # 3^8


def test_a_vehicle_following_displaced_ground_stores_no_tyre_energy():
    """The stability monitor's energy (which decides whether a run is stopped as
    unstable) holds 1/2 k_j (u_cj - w_j)^2 per tyre: a vehicle moved bodily with the ground
    under it, at rest, has only its own elastic energy 1/2 u.K.u, with the tyres
    undeformed; 1 cm more ground under one tyre adds 1/2 k (1 cm)^2."""
    from vbfmu.cosim.observers import StabilityMonitor
    from vbfmu.scenario import build_scenario

    sc = build_scenario(vbfmu.load_experiment(SEED))
    veh = sc.vehicle
    S = veh.contact_selector()
    u = np.linalg.lstsq(S, np.array([0.013, 0.021]), rcond=None)[0]
    w = S @ u
    n = sc.bridge.n
    go = np.concatenate([w, np.zeros(6)])
    c = SimpleNamespace(nc=2, vehicle_states=lambda: (u, np.zeros(veh.nv)),
                        ground_states=lambda: (np.zeros(n), np.zeros(n)), go=go)
    mon = StabilityMonitor(sc, c, window=1)
    assert mon.energy() == pytest.approx(0.5 * u @ veh.K @ u, rel=1e-12, abs=1e-12)
    go[0] += 0.01
    assert mon.energy() == pytest.approx(0.5 * u @ veh.K @ u + 0.5 * veh.k_tire[0] * 1e-4,
                                         rel=1e-12)


def test_progress_true_shows_the_bar_without_a_terminal(monkeypatch, capsys):
    """progress=True (--progress): the bar is drawn on stderr even when it is not a
    terminal; False never, None only on a terminal (not here)."""
    import vbfmu.progress

    monkeypatch.setattr(vbfmu.progress, "DELAY_S", 0.0)
    for progress, shown in ((True, True), (False, False), (None, False)):
        vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.05}, progress=progress)
        assert ("cosim" in capsys.readouterr().err) is shown, progress


def test_an_fmu_backend_runs_fmus_not_the_in_process_models(monkeypatch):
    """backend 'inprocess' drives the models in this process; an FMU backend without FMU
    files given builds or takes them (vbfmu.fmu.ensure_fmus), as documented for
    run_cosim's backend."""
    import vbfmu.fmu

    class Asked(Exception):
        pass

    def ensure_fmus(scenario, **kw):
        raise Asked(kw.get("backend"))

    monkeypatch.setattr(vbfmu.fmu, "ensure_fmus", ensure_fmus)
    assert vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.01}).status == "success"
    with pytest.raises(Asked, match="pythonfmu"):
        vbfmu.simulate(SEED, backend="pythonfmu", time={"t_end": 0.01})


def test_a_run_is_sized_for_the_backend_that_runs_it(monkeypatch):
    """VBFMU_MAX_HOURS refuses a co-simulation whose steps would take longer than that
    with the backend that runs it: 100 steps in process (sizing.COSIM_STEP_S: 0.5 ms each)
    do not fit in 30 ms, whatever an FMU backend would take."""
    from vbfmu.errors import ConfigError
    from vbfmu.sizing import COSIM_STEP_S

    assert 100 * COSIM_STEP_S["inprocess"] > 0.03 > 100 * COSIM_STEP_S["pythonfmu"]
    monkeypatch.setenv("VBFMU_MAX_HOURS", str(0.03 / 3600))
    with pytest.raises(ConfigError, match="with the inprocess backend"):
        vbfmu.simulate(SEED, backend="inprocess", time={"t_end": 0.1})


@pytest.mark.parametrize(("section", "key"), [("master", "iteration_tol"),
                                              ("monolithic", "atol")])
def test_an_infinite_tolerance_is_refused(section, key):
    """Tolerances are finite numbers > 0 (allow_inf_nan=False): YAML's .inf is refused
    naming the key, not run with a test that always passes."""
    with pytest.raises(vbfmu.errors.ConfigError, match=key):
        vbfmu.load_experiment({**_seed_dict(), section: {key: float("inf")}})


def _seed_dict():
    exp = vbfmu.load_experiment(SEED).model_dump(exclude={"source"})
    return {k: v for k, v in exp.items() if v is not None}


def _fail_after(m, t_fail, how):
    """The monolithic right-hand side raising (``how='raise'``) or returning NaN
    (``how='nan'``) from ``t_fail`` on: a numerical failure at a known time."""
    from vbfmu.physics.coupled import ModalSystem

    make = ModalSystem.rhs_factory

    def rhs_factory(self, *a, **kw):
        f = make(self, *a, **kw)

        def g(t, z):
            if t >= t_fail:
                if how == "raise":
                    raise FloatingPointError("injected")
                return np.full_like(z, np.nan)
            return f(t, z)
        return g

    m.setattr(ModalSystem, "rhs_factory", rhs_factory)


@pytest.mark.parametrize("how", ["raise", "nan"])
def test_a_failing_monolithic_run_is_partial_with_samples_failed_without(monkeypatch, how):
    """A numerical failure never raises (solve_monolithic): the run is "failed" when it
    computed nothing past the initial state, "partial" with the samples up to the failing
    stretch otherwise (here the stretch to an impulse at 60 ms: t = 0, 0.05 s and the two
    samples at the impulse), and info says "partial" exactly then. Both ways a failure
    ends: an exception in the integration, a step the method gives up on (NaN rates)."""
    imp = {"events": {"impulse": {"I0": 1200.0, "contact": "front", "t": 0.06}},
           "time": {"t_end": 0.2, "output_dt": 0.05}, "monolithic": {"method": "DOP853"}}
    path = "experiments/seed_bridge_impulse.yaml"
    for t_fail, status, times in ((1e-9, "failed", [0.0]),
                                  (0.07, "partial", [0.0, 0.05, 0.06, 0.06])):
        with monkeypatch.context() as m:
            _fail_after(m, t_fail, how)
            r = vbfmu.simulate(path, solver="monolithic", **imp)
        assert r.status == status
        np.testing.assert_allclose(r.time, times)
        assert np.all(np.isfinite(r["vehicle.y1"]))
        assert r.info.get("partial") is True
    ok = vbfmu.simulate(path, solver="monolithic", **imp)
    assert ok.status == "success" and "partial" not in ok.info


def test_an_explicit_monolithic_run_warns_of_nothing():
    """DOP853 and RK45 take no Jacobian: a run passes none (scipy would warn that 'jac'
    has no effect, on the user's stderr)."""
    import warnings

    for method in ("DOP853", "RK45"):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = vbfmu.simulate(SEED, solver="monolithic", time={"t_end": 0.02},
                               monolithic={"method": method})
        assert r.status == "success"
        assert [str(w.message) for w in caught] == [], method


def test_lsoda_counts_its_steps_wherever_its_results_are_sampled():
    """LSODA steps past the output times and interpolates (monolithic/solver.py), so the
    steps it reports are the steps it took, whether the results are sampled every 1 ms
    or every 50 ms: both counts agree to a few steps, and each step costs at least one
    right-hand side evaluation."""
    steps = {}
    for dt in (1e-3, 5e-2):
        r = vbfmu.simulate(SEED, solver="monolithic", time={"t_end": 0.2, "output_dt": dt},
                           monolithic={"method": "LSODA"})
        assert r.status == "success"
        steps[dt] = r.counters["steps"]
        assert 0 < steps[dt] <= r.counters["nfev"]
    assert abs(steps[1e-3] - steps[5e-2]) <= 0.1 * steps[5e-2], steps


def test_the_comfort_dof_is_the_documented_one():
    """docs/models.md: the ride-comfort DOF of each registry vehicle (the half car's is
    its body heave xb, not its last DOF)."""
    from vbfmu.analysis.comfort import body_dof
    from vbfmu.scenario import build_scenario

    for path, dof in (("experiments/halfcar_on_bridge.yaml", "xb"), (SEED, "y2"),
                      ("experiments/quarter_car_iso_road.yaml", "zs")):
        sc = build_scenario(vbfmu.load_experiment(path))
        assert sc.vehicle.body_dof == dof
        assert body_dof(sc) == dof


def test_a_basis_needs_a_finite_positive_span():
    from vbfmu.physics.basis import make_basis

    make_basis("simply-supported", "sine", 2, 10.0)
    for L in (-10.0, 0.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="span L must be > 0 m"):
            make_basis("simply-supported", "sine", 2, L)


def test_every_input_polynomial_is_the_reference_history_of_its_samples(monkeypatch):
    """The master's fast path (one cached matrix per pattern of sample times) sends every
    unit, at every step, the polynomial SignalHistory makes of the samples (coupling.py:
    the history class stays the one definition) - here with an impulse and output times
    off the grid (uneven steps from the start), order 2 and order 1."""
    from vbfmu.cosim.coupling import _Link

    fill, seen = _Link.fill, []

    def checked(self, tk):
        fill(self, tk)
        v, r, c = self.history().poly(tk)
        want = np.concatenate([v, r, c][:self.order + 1])
        seen.append(float(np.max(np.abs(self.dest - want))
                          / (np.max(np.abs(want)) + 1e-300)))

    monkeypatch.setattr(_Link, "fill", checked)
    for order in (2, 1):
        r = vbfmu.simulate("experiments/seed_bridge_impulse.yaml", backend="inprocess",
                           time={"t_end": 0.06, "output_dt": 0.0073},
                           events={"impulse": {"I0": 1200.0, "contact": "front",
                                               "t": 0.0015}},
                           master={"step": 1e-3, "extrapolation": order})
        assert r.status == "success"
    assert len(seen) > 200 and max(seen) < 1e-9


def test_an_impulse_just_after_the_start_is_applied():
    """An impulse less than MERGE h after t_start (here 1e-10 s) is applied at the first
    communication point, not lost: the velocities there jump by M^-1 S^T I, and the run
    follows the monolithic solution (which applies it at 1e-10 s) afterwards."""
    kw = {"time": {"t_end": 0.05},
          "events": {"impulse": {"I0": 1200.0, "contact": "front", "t": 1e-10}}}
    path = "experiments/seed_bridge_impulse.yaml"
    co = vbfmu.simulate(path, backend="inprocess", **kw)
    mono = vbfmu.simulate(path, solver="monolithic", **kw)
    veh = co.scenario.vehicle
    ud = np.column_stack([co[f"vehicle.{d}_dot"] for d in veh.dofs])
    assert co.time[0] == co.time[1] == 0.0
    kick = np.zeros(veh.nc)
    kick[[c.name for c in veh.contacts].index("front")] = 1200.0
    np.testing.assert_allclose(ud[1] - ud[0],
                               np.linalg.solve(veh.M, veh.contact_selector().T @ kick),
                               rtol=1e-9)
    later = co.time >= 0.01
    for d in veh.dofs:
        a, b = co[f"vehicle.{d}_dot"][later], mono[f"vehicle.{d}_dot"][later]
        assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(b)), d


def test_a_vehicle_driving_onto_the_bridge_follows_the_monolithic_solution():
    """A vehicle starting 10 m before the bridge: each contact entering the span is an
    event (the inputs restart there); the co-simulation runs through both and agrees with
    the monolithic solution to the seed's comparison tolerances (1e-4 of the peak)."""
    kw = {"vehicle": {"x0": -10.0}, "time": {"t_end": 0.8}}
    co = vbfmu.simulate(SEED, backend="inprocess", **kw)
    mono = vbfmu.simulate(SEED, solver="monolithic", **kw)
    assert co.status == "success" and co.counters["events"] == 2
    np.testing.assert_allclose(co.info["events"], [(10 - 4.5) / 18, 10 / 18], rtol=1e-12)
    for c in ("vehicle.y1", "vehicle.y2", "bridge.w_mid"):
        assert np.max(np.abs(co[c] - mono[c])) < 1e-4 * np.max(np.abs(mono[c])), c


def test_energy_from_rest_is_no_growth_factor():
    """The 1e6 rule compares with the largest energy before the last 64 samples; after a
    system at rest (energy 0) there is no factor to compare, and a slow rise from rest
    (x9 over 8 samples: not the monotone rule either) is no verdict, not a division by
    zero."""
    from vbfmu.cosim.observers import StabilityMonitor
    from vbfmu.scenario import build_scenario

    sc = build_scenario(vbfmu.load_experiment(SEED))
    mon = StabilityMonitor(sc, None, window=1)
    energies = [0.0] * 70 + [1e-9 * k for k in range(1, 11)]
    it = iter(energies)
    mon.energy = lambda: next(it)
    mon.c = SimpleNamespace(co=np.zeros(4), go=np.zeros(8), vstate=np.zeros(4),
                            gstate=np.zeros(6))
    assert [mon.check() for _ in energies] == [None] * len(energies)
