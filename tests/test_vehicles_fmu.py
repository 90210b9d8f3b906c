"""The new vehicle FMUs (sprung_mass, quarter_car, halfcar_5dof, linear) in the co-simulation on a
rigid sine road, started on the closed-form steady state, stay on it."""

from __future__ import annotations

import numpy as np
import pytest
from test_vehicles_monolithic import HALFCAR, LINEAR3, QC, _harmonic_response, _scenario

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize("vehicle", [{"type": "sprung_mass", "m": 400.0, "k": 1.6e5,
                                      "c": 2e3}, QC, HALFCAR, LINEAR3],
                         ids=["sprung_mass", "quarter_car", "halfcar_5dof", "linear"])
def test_vehicle_fmu_steady_state_on_a_sine_road(vehicle, fmu_dir):
    from vbfmu.cosim import run_cosim

    y0, Lr, v = 0.01, 3.0, 15.0
    sc = _scenario(vehicle, {"profile": "sine", "y0": y0, "Lr": Lr}, t_end=1.0, speed=v)
    veh = sc.vehicle
    w = v / Lr
    U = _harmonic_response(veh, sc.x_ref0 + veh.offsets, v, [w], [-1j * y0])[0]
    sc.u0[:] = np.real(U)
    sc.ud0[:] = np.real(1j * w * U)
    res = run_cosim(sc, progress=False, fmu_dir=fmu_dir)
    assert res.success, res.message
    for i, d in enumerate(veh.dofs):
        exact = np.real(U[i] * np.exp(1j * w * res.time))
        # only the co-simulation's input reconstruction of r(x(t)) within each 1 ms step
        # separates it from exact (measured 4.5e-6 to 6.4e-6 of the amplitude)
        assert np.max(np.abs(res[f"vehicle.{d}"] - exact)) < 1e-5 * np.max(np.abs(U)), d
