"""Every event has two output samples, just before and just after it, also when it falls
within rounding of a grid time: both solvers then record the state before the impulse
and the state after it, whose velocities differ by M^-1 S^T I (impulse-momentum)."""

from __future__ import annotations

import numpy as np
import pytest

import vbfmu
from vbfmu.scenario import with_event_samples

SEED = "experiments/seed_bridge.yaml"


def test_a_grid_sample_within_rounding_of_an_event_is_its_after_sample():
    t = np.linspace(0.0, 1.0, 101)
    for e in (0.25 - 5e-10, 0.25, 0.25 + 5e-10):
        times, kinds = with_event_samples(t, [e])
        at = np.flatnonzero(np.abs(times - 0.25) < 1e-6)
        assert times.size == t.size + 1 and list(kinds[at]) == [-1, 0]
        assert list(times[at]) == [0.25, 0.25]       # the grid's time, both samples
    times, kinds = with_event_samples(t, [0.25 + 3e-9])   # off the grid: two new samples
    at = np.flatnonzero(np.abs(times - 0.25) < 1e-6)
    assert times.size == t.size + 2 and list(kinds[at]) == [0, -1, 1]
    assert list(times[at]) == [0.25, 0.25 + 3e-9, 0.25 + 3e-9]


@pytest.mark.parametrize("offset", [-5e-10, 0.0, 5e-10, 3e-9])
@pytest.mark.parametrize("solver", ["monolithic", "cosim"])
def test_the_impulse_jump_is_between_its_two_samples(solver, offset):
    I0, t_imp = 500.0, 0.25 + offset
    over = {"time": {"t_end": 0.5, "output_dt": 0.01},
            "events": {"impulse": {"I0": I0, "t": t_imp}}}
    kw = {"backend": "inprocess"} if solver == "cosim" else {}
    r = vbfmu.simulate(SEED, solver=solver, **over, **kw)
    veh = r.scenario.vehicle
    before = int(np.flatnonzero(r.scenario.out_event == -1)[0])
    ud = np.column_stack([r[f"vehicle.{d}_dot"] for d in veh.dofs])
    kick = np.zeros(veh.nc)
    kick[r.scenario.impulse.contact] = I0
    want = np.linalg.solve(veh.M, veh.contact_selector().T @ kick)
    np.testing.assert_allclose(ud[before + 1] - ud[before], want, rtol=1e-9, atol=1e-12)
