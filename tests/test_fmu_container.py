"""The seed's car and bridge FMUs coupled inside a second FMI host: ``fmucontainer``
(fmu-manipulation-toolbox, a native container FMU run by fmpy), against a plain
fixed-step coupling of the same FMUs driven through fmpy's FMU2Slave."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from fmu_helpers import SEED, Slave

pytestmark = pytest.mark.fmu

H, T = 1e-3, 1.0
V2B = [f"{p}_{j}" for p in ("x", "v", "F", "der_F") for j in (1, 2)]
B2V = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in (1, 2)]
OUTS = ("y1", "y2", "w_mid", "q1")


def _fmt(v):
    return str(v).lower() if isinstance(v, bool) else repr(float(v))


def make_container(sc, fmus, folder, name: str, step: float, sequential: bool):
    """``folder/name``: a container FMU of the car and bridge FMUs ``fmus`` (copied into
    ``folder``) linked by matching names (values and rates), with the scenario's start
    values and OUTS as its outputs; ``sequential``: car first (Gauss-Seidel), else
    parallel (Jacobi)."""
    from fmu_manipulation_toolbox.assembly import Assembly, AssemblyNode

    from vbfmu.fmu import bridge_start_values, vehicle_start_values

    veh, br = fmus["vehicle"].name, fmus["bridge"].name
    shutil.copy(fmus["vehicle"], folder / veh)
    shutil.copy(fmus["bridge"], folder / br)
    node = AssemblyNode(name, step_size=step, auto_link=True, auto_input=False,
                        auto_output=False, sequential=sequential)
    node.add_fmu(veh)
    node.add_fmu(br)
    for k, v in vehicle_start_values(sc).items():
        node.add_start_value(veh, k, _fmt(v))
    for k, v in bridge_start_values(sc).items():
        node.add_start_value(br, k, _fmt(v))
    for n in OUTS[:2]:
        node.add_output(veh, n, n)
    for n in OUTS[2:]:
        node.add_output(br, n, n)
    asm = Assembly(fmu_directory=folder)
    asm.root = node
    asm.make_fmu()
    return folder / name


@pytest.fixture(scope="module")
def containers(seed_fmus, tmp_path_factory):
    """Container FMUs of car + bridge (links by matching names, values and rates):
    parallel (Jacobi) and sequential (car first, Gauss-Seidel) scheduling."""
    sc, fmus = seed_fmus
    d = tmp_path_factory.mktemp("container")
    out = {mode: make_container(sc, fmus, d, f"vbi_{mode}.fmu", h, seq)
           for mode, seq, h in (("jacobi", False, H), ("gauss-seidel", True, H),
                                ("jacobi-2h", False, 2 * H))}
    return sc, fmus, out


def _fixed_step(sc, fmus, mode):
    """Reference coupling: outputs at t_k (values and rates) -> inputs, then doStep."""
    from vbfmu.fmu import bridge_start_values, vehicle_start_values

    car = Slave(fmus["vehicle"], f"car_{mode}", vehicle_start_values(sc))
    bridge = Slave(fmus["bridge"], f"bridge_{mode}", bridge_start_values(sc))
    rows = []
    try:
        for k in range(int(round(T / H))):
            t = k * H
            if mode == "jacobi":
                vo, bo = car.get(V2B), bridge.get(B2V)
                car.set(dict(zip(B2V, bo, strict=True)))
                bridge.set(dict(zip(V2B, vo, strict=True)))
                car.fmu.doStep(t, H)
                bridge.fmu.doStep(t, H)
            else:
                car.set(dict(zip(B2V, bridge.get(B2V), strict=True)))
                car.fmu.doStep(t, H)
                bridge.set(dict(zip(V2B, car.get(V2B), strict=True)))
                bridge.fmu.doStep(t, H)
            rows.append(np.r_[car.get(OUTS[:2]), bridge.get(OUTS[2:])])
    finally:
        car.close()
        bridge.close()
    return np.array(rows)


@pytest.mark.parametrize("mode", ["jacobi", "gauss-seidel"])
def test_fmucontainer_agrees_with_fixed_step_coupling(containers, mode):
    from fmpy import simulate_fmu

    sc, fmus, cont = containers
    res = simulate_fmu(str(cont[mode]), stop_time=T, step_size=H, output_interval=H)
    got = np.column_stack([res[n] for n in OUTS])[1:]
    ref = _fixed_step(sc, fmus, mode)
    assert got.shape == ref.shape
    scale = np.abs(ref).max(axis=0)
    assert np.all(np.abs(got - ref).max(axis=0) < 1e-8 * scale), \
        np.abs(got - ref).max(axis=0) / scale
    # the car moves and the bridge deflects: the comparison is not between zeros
    assert scale[0] > 1e-3 and scale[2] > 0


def test_container_converges_to_the_monolithic_solution(containers):
    """Jacobi with the rate outputs linked is a first-order extrapolation: the error
    against the monolithic reference falls ~4x when h halves and, at h = 1 ms, is within
    the seed experiment's own comparison tolerance."""
    from fmpy import simulate_fmu
    from fmu_helpers import seed_scenario

    from vbfmu.monolithic.solver import solve_monolithic

    sc, _, cont = containers
    mono = solve_monolithic(seed_scenario(time={"t_end": T, "output_dt": 2 * H}))
    from vbfmu.config import load_experiment

    tol = load_experiment(SEED).compare.tolerance
    err = {}
    for mode in ("jacobi", "jacobi-2h"):
        res = simulate_fmu(str(cont[mode]), stop_time=T, step_size=H * (2 if "2h" in mode else 1),
                           output_interval=2 * H)
        assert np.allclose(res["time"], mono.time, rtol=0, atol=1e-9)
        err[mode] = {n: np.abs(res[n] - mono[f"vehicle.{n}"]).max()
                     / np.abs(mono[f"vehicle.{n}"]).max() for n in ("y1", "y2")}
    for n in ("y1", "y2"):
        assert err["jacobi"][n] < tol[f"vehicle.{n}"]
        assert err["jacobi-2h"][n] / err["jacobi"][n] > 3.0, err
