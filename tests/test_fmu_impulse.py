"""The impulse source FMU: the experiment's impulse as a time-triggered signal.

Checked against the experiment (t_imp and I0 of the scenario), in process and as a
pythonfmu FMU run by fmpy, and wired to the vehicle model: the velocity jump it causes at t_imp is
the rigid body's closed form.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmu_helpers import REPO, seed_scenario

IMPULSE = REPO / "experiments" / "seed_bridge_impulse.yaml"


def _scenario():
    return seed_scenario(IMPULSE)


def test_output_switches_at_t_imp_and_holds():
    from vbfmu.fmu import impulse_spec

    sc = _scenario()
    model = impulse_spec(sc).model()
    names = [v.name for v in model.variables]
    assert names == ["t_imp", "I0_1", "I0_2", "impulse_1", "impulse_2"]
    assert model.model_structure() == {"impulse_1": [], "impulse_2": []}
    model.setup_experiment(0.0)
    model.exit_initialization()
    assert list(model.output_values()) == [0.0, 0.0]
    t_imp, I0 = sc.impulse.t, sc.impulse.I0
    assert sc.impulse.contact == 1 and t_imp == pytest.approx(10.986111111111111)
    # steps that end just before t_imp (by more than the tolerance), at t_imp and after it
    t, seen = 0.0, []
    for t1 in (t_imp - 1e-3, t_imp - 1e-6, t_imp * (1 - 1e-13), t_imp + 1e-3, 20.0):
        assert model.do_step(t, t1 - t) is None
        seen.append(list(model.output_values()))
        t = t1
    assert seen == [[0.0, 0.0], [0.0, 0.0], [0.0, I0], [0.0, I0], [0.0, I0]]


def test_non_finite_t_imp_is_refused_at_initialization():
    from vbfmu.fmu import impulse_spec

    model = impulse_spec(_scenario()).model()
    model.set_parameter("t_imp", float("nan"))
    with pytest.raises(ValueError, match="t_imp"):
        model.exit_initialization()


def test_impulse_source_drives_the_vehicle_to_the_closed_form_jump():
    """Impulse source output -> vehicle impulse_j input at t_imp: the rigid car's
    velocities jump by M^-1 [0, I0] (front contact is y2's) at that point."""
    from vbfmu.fmu import impulse_spec, vehicle_spec, vehicle_start_values

    sc = _scenario()
    src, veh = impulse_spec(sc).model(), vehicle_spec(sc).model()
    for name, value in vehicle_start_values(sc).items():
        veh.set_parameter(name, value)
    for m in (src, veh):
        m.setup_experiment(sc.t_start)
        m.exit_initialization()
    imp = np.array([veh.in_index[f"impulse_{j}"] for j in (1, 2)])
    h, t = 1e-3, 0.0
    t_imp = sc.impulse.t
    jumps = []
    while t < t_imp + 2 * h:
        t1 = min(t + h, t_imp) if t < t_imp else t + h
        before = np.array([veh.get("y1_dot"), veh.get("y2_dot")])
        veh.set_inputs(imp, src.output_values())
        after = np.array([veh.get("y1_dot"), veh.get("y2_dot")])
        if np.any(after != before):
            jumps.append((t, after - before))
        assert veh.do_step(t, t1 - t) is None and src.do_step(t, t1 - t) is None
        t = t1
    assert len(jumps) == 1
    t_jump, dv = jumps[0]
    assert t_jump == t_imp
    p = vehicle_start_values(sc)
    # rigid body, I0 up at the front contact (a/2 ahead of the centre): the centre's
    # velocity jumps by I0/m, the pitch rate by I0 (a/2)/I; y1, y2 are the rear and front
    # contact points' displacements
    m, inertia, a, I0 = p["m"], p["I"], p["a"], sc.impulse.I0
    dvc, dw = I0 / m, I0 * a / 2 / inertia
    np.testing.assert_allclose(dv, [dvc - a / 2 * dw, dvc + a / 2 * dw], rtol=1e-12)


@pytest.mark.fmu
def test_pythonfmu_impulse_fmu_in_fmpy(fmu_dir):
    """The packaged FMU (validated by fmpy at build) run by fmpy.simulate_fmu with a step
    that lands on t_imp: 0 up to the point before it, I0 from t_imp on."""
    from fmpy import read_model_description, simulate_fmu

    from vbfmu.fmu import ensure_fmu, impulse_spec

    sc = _scenario()
    t_imp, I0 = sc.impulse.t, sc.impulse.I0
    n = 50
    h = (t_imp - 10.0) / n                    # 10 s .. t_imp in n steps
    path = ensure_fmu(impulse_spec(sc, 1e-3), fmu_dir)
    md = read_model_description(str(path))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units == {"t_imp": "s", "I0_1": "N.s", "I0_2": "N.s", "impulse_1": "N.s",
                     "impulse_2": "N.s"}
    res = simulate_fmu(str(path), start_time=10.0, stop_time=t_imp + 5 * h, step_size=h,
                       output_interval=h, output=["impulse_1", "impulse_2"])
    on = res["impulse_2"] != 0.0
    assert np.all(res["impulse_1"] == 0.0)
    first = int(np.argmax(on))
    assert res["time"][first] == pytest.approx(t_imp, abs=1e-9)
    assert np.all(on[first:]) and not np.any(on[:first])
    assert np.all(res["impulse_2"][first:] == I0)
