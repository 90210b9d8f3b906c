"""The seed experiments (Task 2, sections 2.3 and 2.4) through the monolithic solver."""

import numpy as np
import pytest

from vbfmu.config import load_experiment
from vbfmu.monolithic import solve_monolithic
from vbfmu.scenario import build_scenario


@pytest.fixture(scope="module")
def seed():
    sc = build_scenario(load_experiment("experiments/seed_bridge.yaml"))
    return sc, solve_monolithic(sc, method="LSODA", rtol=1e-8)


def test_seed_crossing(seed):
    sc, r = seed
    assert r.status == "success", r.message
    # the seed's interval 0 <= t <= (L - a) / v0, both contacts on the span throughout
    assert r.time[0] == 0.0 and r.time[-1] == pytest.approx((400.0 - 4.5) / 18.0)
    assert sc.events == []
    np.testing.assert_allclose(r["contact.rear.x"], 18.0 * r.time)
    np.testing.assert_allclose(r["contact.front.x"], 18.0 * r.time + 4.5)
    # initial conditions (66)-(67), bridge at rest
    assert [r[c][0] for c in ("vehicle.y1", "vehicle.y1_dot", "vehicle.y2", "vehicle.y2_dot")] \
        == pytest.approx([0.02, 0.6, 0.05, -0.3])
    assert r["bridge.w_mid"][0] == 0.0
    # the car's vibration dies out (seed: "the vibrations get damped out eventually")
    first, last = r.time < 1.0, r.time > 15.0
    for d in ("y1", "y2"):
        assert np.abs(r[f"vehicle.{d}"][last]).max() < 1e-2 * np.abs(r[f"vehicle.{d}"][first]).max()
    # the three cosine coordinates and the mid-span deflection are reported
    assert set(r.channels) >= {"bridge.q1", "bridge.q2", "bridge.q3", "bridge.w_mid"}


def test_seed_impulse_jump_and_upward_deflection(seed):
    sc0, r0 = seed
    sc = build_scenario(load_experiment("experiments/seed_bridge_impulse.yaml"))
    assert sc.impulse.t == pytest.approx((400.0 - 4.5) / 36.0)  # car centre at mid-span
    assert sc.events == [pytest.approx(sc.impulse.t)]
    r = solve_monolithic(sc, method="LSODA", rtol=1e-8)
    assert r.status == "success"
    g = r.on_grid()
    before = g.time < sc.impulse.t
    for ch in ("vehicle.y1", "vehicle.y2", "bridge.w_mid"):
        np.testing.assert_allclose(g[ch][before], r0[ch][before], rtol=0,
                                   atol=1e-6 * np.abs(r0[ch]).max())
    # the jump the result shows at t_imp (samples just before and after it) is the rigid
    # bar's: heave I0/m plus pitch (a/2) I0 / I about the centre, tens of m/s on y2 with
    # I = 320 kg m^2 (docs/seed-notes.md)
    m, I, a, I0 = 2500.0, 320.0, 4.5, 1200.0
    i = int(np.flatnonzero(r.event == -1)[0])
    assert r.time[i] == r.time[i + 1] == sc.impulse.t
    dv2 = r["vehicle.y2_dot"][i + 1] - r["vehicle.y2_dot"][i]
    dv1 = r["vehicle.y1_dot"][i + 1] - r["vehicle.y1_dot"][i]
    assert dv2 == pytest.approx(I0 / m + (a / 2) ** 2 * I0 / I, rel=1e-9) and dv2 > 10.0
    assert dv1 == pytest.approx(I0 / m - (a / 2) ** 2 * I0 / I, rel=1e-9)
    # the seed's Figure 8: the impulse lifts the beam (deflection upward after the impulse)
    assert g["bridge.w_mid"][~before].max() > 10 * np.abs(r0["bridge.w_mid"]).max()
