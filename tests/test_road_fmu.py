"""The rigid-road FMU: FMI conformance, its outputs against the profile, and a vehicle FMU
coupled to it (by the vbfmu master and inside fmucontainer) giving the master's result."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from test_vehicles_monolithic import QC, _scenario

pytestmark = pytest.mark.fmu

def _simulate_in_subprocess(fmu, t_end, h, dt, names, out):
    """fmpy's simulate_fmu in a fresh Python: the container loads its own copies of the
    pythonfmu FMUs, which must not meet the instances this test process already made."""
    import subprocess
    import sys

    code = ("import sys, numpy as np; from fmpy import simulate_fmu; "
            "r = simulate_fmu(sys.argv[1], stop_time=float(sys.argv[2]), "
            "step_size=float(sys.argv[3]), output_interval=float(sys.argv[4])); "
            "np.savez(sys.argv[5], time=r['time'], "
            "**{n: r[n] for n in sys.argv[6:]})")
    subprocess.run([sys.executable, "-c", code, str(fmu), repr(t_end), repr(h), repr(dt),
                    str(out), *names], check=True, timeout=300)
    return dict(np.load(out))


ISO = {"profile": "iso8608", "class": "C", "seed": 3, "length": 200.0, "n_max": 2.0}


@pytest.fixture(scope="module")
def iso_case(fmu_dir):
    from vbfmu.fmu import ensure_fmu, road_spec, vehicle_spec

    sc = _scenario(QC, ISO, t_end=1.0, speed=20.0, output_dt=0.01)
    return sc, {"vehicle": ensure_fmu(vehicle_spec(sc), fmu_dir),
                "road": ensure_fmu(road_spec(sc), fmu_dir)}


def test_road_fmu_validates_and_declares_feedthrough(iso_case):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    _, fmus = iso_case
    assert validate_fmu(str(fmus["road"])) == []
    md = read_model_description(str(fmus["road"]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert deps["w_1"] == ["x_1"] and deps["der_wd_1"] == ["v_1", "x_1"]


def test_road_fmu_outputs_are_the_profile(iso_case):
    from fmu_helpers import Slave

    sc, fmus = iso_case
    road = Slave(fmus["road"], "road_out", {})
    try:
        x = np.array([-3.0, 0.0, 17.3, 150.0, 260.0])
        v = 20.0
        for xi in x:
            road.set({"x_1": xi, "v_1": v})
            w, wd, dw, dwd = road.get(["w_1", "wd_1", "der_w_1", "der_wd_1"])
            assert w == pytest.approx(float(sc.road.elevation(xi)), abs=1e-15)
            assert wd == pytest.approx(v * float(sc.road.slope(xi)), abs=1e-14)
            assert dw == wd
            assert dwd == pytest.approx(v * v * float(sc.road.curvature(xi)), abs=1e-12)
        # not set again, the contact moves on with v over a step
        road.set({"x_1": 10.0, "v_1": v})
        road.fmu.doStep(0.0, 0.05)
        assert road.get(["w_1"])[0] == pytest.approx(float(sc.road.elevation(11.0)), abs=1e-15)
    finally:
        road.close()


def test_master_with_the_road_fmu_equals_the_master_road(iso_case, fmu_dir):
    from vbfmu.cosim import run_cosim

    sc, fmus = iso_case
    own = run_cosim(sc, progress=False, fmu_dir=fmu_dir)
    with_fmu = run_cosim(sc, progress=False, fmus=fmus)
    assert own.success and with_fmu.success
    for k in ("vehicle.zs", "vehicle.zu", "contact.wheel.F"):
        assert np.allclose(with_fmu[k], own[k], rtol=0, atol=1e-12 * np.abs(own[k]).max()), k
    assert np.abs(own["vehicle.zs"]).max() > 1e-4  # the road moves the car


def test_vehicle_and_road_fmus_in_fmucontainer_give_the_master_result(iso_case, tmp_path,
                                                                     fmu_dir):
    """fmucontainer (fmu-manipulation-toolbox) couples the car and road FMUs by matching
    names (values and rates), both stepping on the outputs at t_k (parallel): the
    container reproduces the vbfmu master's Jacobi result with the same FMUs.

    Measured: 1e-14 of the peak up to t = 0.7 s, then 1.7e-8 (a master-side detail of
    which inputs it re-sends when), 3000 times below the Jacobi scheme's own error
    against the monolithic solution (5e-5 for zs, 4e-4 for zu): the same scheme."""
    from fmu_manipulation_toolbox.assembly import Assembly, AssemblyNode

    from vbfmu.cosim import MasterSettings, run_cosim
    from vbfmu.fmu import vehicle_start_values

    sc, fmus = iso_case
    h = 1e-3  # the container's step and the Jacobi master's below
    veh, road = fmus["vehicle"].name, fmus["road"].name
    shutil.copy(fmus["vehicle"], tmp_path / veh)
    shutil.copy(fmus["road"], tmp_path / road)
    node = AssemblyNode("car_on_road.fmu", step_size=h, auto_link=True, auto_input=False,
                        auto_output=False, sequential=False)
    node.add_fmu(veh)
    node.add_fmu(road)
    for k, v in vehicle_start_values(sc).items():
        node.add_start_value(veh, k, str(v).lower() if isinstance(v, bool) else repr(float(v)))
    # the container initializes the road before the car's outputs reach it: start the
    # road's contact inputs where the contacts are
    for j, x in enumerate(sc.contact_positions(sc.t_start), start=1):
        node.add_start_value(road, f"x_{j}", repr(float(x)))
        node.add_start_value(road, f"v_{j}", repr(float(sc.speed)))
    # the vehicle's states (its F_j output comes from its own extrapolated inputs, while
    # the master's contact.F channel is recomputed from the ground at t_k+1)
    outs = (("zs", "vehicle.zs"), ("zu", "vehicle.zu"), ("zs_dot", "vehicle.zs_dot"),
            ("zu_dot", "vehicle.zu_dot"))
    for n, _ in outs:
        node.add_output(veh, n, n)
    asm = Assembly(fmu_directory=tmp_path)
    asm.root = node
    asm.make_fmu()
    res = _simulate_in_subprocess(tmp_path / node.name, sc.t_end, h, 0.01,
                                  [n for n, _ in outs], tmp_path / "res.npz")
    jacobi = MasterSettings(algorithm="jacobi", step=h, extrapolation=1)
    ref = run_cosim(sc, jacobi, progress=False, fmus=fmus)
    assert np.allclose(res["time"], ref.time, rtol=0, atol=1e-9)
    for n, k in outs:
        err = np.abs(res[n] - ref[k]).max() / np.abs(ref[k]).max()
        assert err < 1e-6, (n, err)
