"""The stability monitor's energy scale and its rules at the ends of the range: a
system at rest meeting its excitation is not unstable however fast its energy rises
from 0; an oscillating growth a hundred times past what the excitation can produce is,
even in a run too short for the rise rules."""

from __future__ import annotations

import copy

import pytest

import vbfmu
from vbfmu.cosim.observers import CEILING, energy_scale
from vbfmu.errors import UnstableStepError
from vbfmu.scenario import build_scenario

SEED = "experiments/seed_bridge.yaml"
QUARTER_CAR_STEP = {
    "name": "quarter_car_step",
    "vehicle": {"type": "quarter_car", "ms": 250.0, "mu": 35.0, "ks": 16000.0, "cs": 1000.0,
                "kt": 160000.0, "ct": 0.0, "speed": 20.0, "x0": 0.0},
    "road": {"profile": "step", "height": 0.05, "x0": 10.0, "length": 2.0},
    "time": {"t_end": 1.0, "output_dt": 0.01}, "master": {"step": 1e-3}}
AT_REST = {"initial": {"y1": 0.0, "y2": 0.0, "y1_dot": 0.0, "y2_dot": 0.0}}


def _scale(exp, **over):
    return energy_scale(build_scenario(vbfmu.load_experiment(exp, **over)
                                       if over else vbfmu.load_experiment(exp)))


def test_energy_scale_closed_forms():
    # a car at rest on a rigid road of height h: the tyre's 1/2 k_t h^2
    assert _scale(QUARTER_CAR_STEP) == pytest.approx(0.5 * 160000.0 * 0.05 ** 2, rel=1e-12)
    # the same car on a flat road with an impulse I0 on its wheel: the wheel's
    # 1/2 I0^2 / m_u (the wheel is the contact DOF, M diagonal)
    flat = copy.deepcopy(QUARTER_CAR_STEP)
    flat["road"] = {"profile": "flat"}
    flat["events"] = {"impulse": {"I0": 70.0, "t": 0.5, "contact": "wheel"}}
    assert _scale(flat) == pytest.approx(0.5 * 70.0 ** 2 / 35.0, rel=1e-12)
    # the seed car's initial state alone, 1/2 ud.M.ud + 1/2 u.K.u + tyres on flat ground
    sc = build_scenario(vbfmu.load_experiment(SEED))
    veh, u, ud = sc.vehicle, sc.u0, sc.ud0
    _, _, Kt = veh.rigid_ground_matrices()
    assert energy_scale(sc) == pytest.approx(0.5 * (ud @ veh.M @ ud + u @ Kt @ u), rel=1e-12)
    # nothing to excite a car at rest: no scale
    flat.pop("events")
    assert _scale(flat) == 0.0


def test_a_car_at_rest_meeting_a_smooth_step_runs_and_follows_the_monolithic_solver():
    co = vbfmu.simulate(QUARTER_CAR_STEP, backend="inprocess")
    mono = vbfmu.simulate(QUARTER_CAR_STEP, solver="monolithic")
    assert co.status == "success"
    assert co.compare(mono)["vehicle.zs"]["rel_peak"] < 1e-3


def test_settling_under_gravity_from_rest_is_not_unstable():
    """The seed car put on the bridge at rest with gravity on: the energy rises from 0 by
    any factor as the car and the bridge sag; at h = 0.25 s the co-simulation is coarse
    (the modes are slow) but stable and within 5 % of the monolithic peak."""
    over = {"options": {"gravity": True}, "vehicle": AT_REST}
    co = vbfmu.simulate(SEED, backend="inprocess", master={"step": 0.25},
                        time={"output_dt": 0.25}, **over)
    mono = vbfmu.simulate(SEED, solver="monolithic", **over)
    assert co.status == "success"
    peak = abs(mono["bridge.w_mid"]).max()
    assert abs(abs(co["bridge.w_mid"]).max() - peak) < 0.05 * peak


def test_an_oscillating_growth_past_the_ceiling_is_unstable_in_a_short_run():
    """h = 0.5 s: 44 steps, the energy growing with oscillations (not monotone over 8
    samples, too few samples for the 64-sample rule) to amplitudes of ~900 m against the
    monolithic 15 m: stopped by the ceiling, naming the factor and the step to try."""
    with pytest.raises(UnstableStepError) as ei:
        vbfmu.simulate(SEED, backend="inprocess", master={"step": 0.5},
                       time={"output_dt": 0.5}, options={"gravity": True},
                       vehicle=AT_REST)
    msg = str(ei.value)
    assert "what the excitation can put in" in msg and "master.step" in msg
    factor = float(msg.split("J, x")[1].split(" ")[0])
    assert factor > CEILING
