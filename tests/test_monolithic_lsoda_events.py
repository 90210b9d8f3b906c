"""Issue 11: LSODA (odeint) must never be handed an output time within rounding of an
event. The reported case: a 100 kN moving force at v = 47.1238898038469 m/s on a simply
supported beam (L = 20 m, rho = 1000 kg/m, EI = 1e9 N m^2, 20 sine modes), t_end = 0.6 s,
output_dt = 0.0001414710605261292 s, LSODA at rtol 1e-8, atol 1e-12: an output time one
rounding step after the load leaves the span (t = L / v) made odeint refuse ("Illegal
input detected"), the run came back partial with a garbage njev, and two points of the
Frýba DAF table were cut short (alpha = 1.2 came out 4.5 % low). Checked against Frýba's
closed-form series (tests/test_sweep.py:fryba_series)."""

from __future__ import annotations

import numpy as np
import pytest
from test_sweep import EI, FORCE, RHO, V_CR, L, P, _exp, fryba_series

import vbfmu
from vbfmu.analysis.sweep import sweep_experiment

CASE = {
    "vehicle": {"type": "moving_force", "forces": [P], "offsets": [0.0],
                "speed": 47.1238898038469},
    "bridge": {"L": L, "rho": RHO, "EI": EI, "n_modes": 20, "support": "simply-supported",
               "basis": "sine"},
    "time": {"t_end": 0.6, "output_dt": 0.0001414710605261292},
    "monolithic": {"method": "LSODA", "rtol": 1e-8, "atol": 1e-12},
}


def test_the_reported_lsoda_case_runs_through_the_event():
    res = vbfmu.simulate(CASE, "monolithic")
    sc = res.scenario
    t_exit = L / CASE["vehicle"]["speed"]
    assert sc.events == [pytest.approx(t_exit, rel=1e-12)]
    # an output time one rounding step after the event is on the grid: the trap
    k = np.argmin(np.abs(sc.t_out - t_exit))
    assert abs(sc.t_out[k] - t_exit) < 1e-12 * t_exit * 1e3
    assert res.status == "success", res.message
    assert res.time.size == sc.t_out.size and np.all(np.isfinite(res["bridge.w_mid"]))
    c = res.counters
    assert c["segments"] == 2 and 0 <= c["njev"] <= c["nfev"] and c["steps"] > 0
    # on the span the mid-span history is Frýba's (alpha = 0.3, 20 modes)
    alpha = CASE["vehicle"]["speed"] / V_CR
    assert alpha == pytest.approx(0.3, rel=1e-12)
    on = res.time <= t_exit
    daf = np.max(np.abs(res["bridge.w_mid"][on])) / (P * L**3 / (48 * EI))
    assert daf == pytest.approx(fryba_series(alpha, "mid"), rel=2e-3)


def test_fryba_table_at_alpha_1_2_is_the_closed_form():
    res = sweep_experiment(_exp(FORCE, [1.2], n=20, gravity=False, method="LSODA",
                                rtol=1e-8, responses=["w_mid"]))
    row = res.rows[0]
    assert row["status"] == "success", row["message"]
    assert row["DAF_w_mid"] == pytest.approx(fryba_series(1.2, "mid"), rel=2e-3)
