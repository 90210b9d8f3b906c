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
