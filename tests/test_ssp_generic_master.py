"""The exported seed systems run by a generic FMI master (tests/ssp_generic_master.py:
reads only the SSD and SSVs, FMI standard functions only, Jacobi) meet the project's
seed bounds against the monolithic solver: y1, y2 <= 1e-4 and w_mid <= 1e-3 of the peak
(max |error| / peak over the whole crossing).

The pythonfmu FMUs cannot implement fmi2SetRealInputDerivatives, so their rates are
ordinary outputs and inputs (``der_*``) the SSD connects: a first-order coupling. FMUs
that declare ``canInterpolateInputs`` get the derivatives through the standard functions
as well (the generic master does that where declared).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from ssp_generic_master import GenericMaster
from ssp_helpers import experiment

pytestmark = pytest.mark.fmu

RECORD = [("vehicle", "y1"), ("vehicle", "y2"), ("bridge", "w_mid")]
CHANNELS = ["vehicle.y1", "vehicle.y2", "bridge.w_mid"]
BOUNDS = {"vehicle.y1": 1e-4, "vehicle.y2": 1e-4, "bridge.w_mid": 1e-3}


def _step_for_generic_masters(path) -> float:
    """The step docs/ssp.md tells a user of another tool to set (the SSD's fixed-step
    annotation), read as that user would, from the XML."""
    import zipfile

    from lxml import etree

    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    (e,) = root.iter("{urn:vbfmu:ssp:1}FixedStepMaster")
    return float(e.get("stepSize"))


def _errors(name, times, samples) -> dict:
    """max |generic - monolithic| / peak per channel, the monolithic solver (rtol 1e-11)
    sampled at the generic master's communication points."""
    import vbfmu
    from vbfmu.monolithic import solve_monolithic
    from vbfmu.scenario import build_scenario, with_event_samples

    exp = vbfmu.load_experiment(experiment(name))
    sc = build_scenario(exp)
    t = np.minimum(np.asarray(times), sc.t_end)
    ref_sc = sc.copy()
    ref_sc.t_out, ref_sc.out_event = with_event_samples(t, sc.events)
    ref = solve_monolithic(ref_sc, dataclasses.replace(exp.monolithic, rtol=1e-11,
                                                       atol=1e-14))
    after = ref_sc.out_event != -1    # the master samples after the connections at t_imp
    assert int(after.sum()) == len(t)
    got = np.asarray(samples)
    return {k: float(np.max(np.abs(got[:, i] - ref[k][after])) / np.max(np.abs(ref[k])))
            for i, k in enumerate(CHANNELS)}


@pytest.mark.parametrize("name", ["seed_bridge", "seed_bridge_impulse"])
def test_generic_jacobi_master_meets_the_seed_bounds(ssp_exports, name):
    """pythonfmu FMUs (no input derivatives: the rates are the der_* connections, a
    first-order coupling). Measured (h = 1 ms; the impulse case at the SSD's fixed step
    1.0000101 ms, which lands on t_imp = 10.986 s): seed 5.4e-7 / 4.1e-7 / 7.6e-4,
    impulse 2.8e-5 / 2.3e-5 / 6.5e-5 (y1 / y2 / w_mid)."""
    path = ssp_exports.get(name, full=True)
    h = _step_for_generic_masters(path)
    if name == "seed_bridge":
        assert h == 1e-3
    with GenericMaster(path, h, RECORD) as m:
        assert all(not ders for *_, ders in m.stages)  # pythonfmu: no input derivatives
        times, samples = m.run()
    errs = _errors(name, times, samples)
    for k, bound in BOUNDS.items():
        assert errs[k] <= bound, errs


#: native FMUs, second-order coupling through FMI's standard functions: measured seed
#: 2.5e-9 / 1.9e-9 / 1.0e-6, impulse 6.3e-8 / 5.7e-8 / 8.9e-8 (y1 / y2 / w_mid); a
#: regression to the first-order coupling (7.6e-4) or a lost rate fails these bounds
SECOND_ORDER = {"vehicle.y1": 1e-7, "vehicle.y2": 1e-7, "bridge.w_mid": 1e-5}


@pytest.mark.parametrize("name", ["seed_bridge", "seed_bridge_impulse"])
def test_generic_master_with_input_derivatives_on_the_default_native_export(ssp_exports,
                                                                            name):
    """The native FMUs (export-ssp's default) declare canInterpolateInputs and
    maxOutputDerivativeOrder 2: the generic master passes orders 1 and 2 of every
    connection with fmi2GetRealOutputDerivatives / fmi2SetRealInputDerivatives (the rate
    inputs der_* too, whose own rates the FMUs accept), as a tool such as OMSimulator
    does, and the coupling becomes second order."""
    path = ssp_exports.get(name, full=True, backend="native")
    with GenericMaster(path, _step_for_generic_masters(path), RECORD) as m:
        ders = [d for *_, stage in m.stages for d in stage]
        assert ders and all(orders == 2 for *_, orders in ders)
        times, samples = m.run()
    errs = _errors(name, times, samples)
    for k, bound in SECOND_ORDER.items():
        assert errs[k] <= bound, errs


def test_generic_master_orders_by_model_structure(ssp_exports):
    """The ground's outputs and the impulse source's (no dependencies) are passed before
    the vehicle's force is read (it depends on w, wd and impulse), positions anywhere."""
    with GenericMaster(ssp_exports.get("seed_bridge_impulse"), 1e-3, RECORD) as m:
        names = {id(u.fmu): u.name for u in m.units.values()}
        vr = {u.name: {v: k for k, v in u.vr.items()} for u in m.units.values()}

        def read(stage):
            gets, _, _ = stage
            return {(names[id(f)], vr[names[id(f)]][o]) for f, outs in gets for o in outs}

        first, second = (read(s) for s in m.stages)
    assert {("bridge", "w_1"), ("impulse", "impulse_2"), ("vehicle", "x_1")} <= first
    assert second == {("vehicle", f"{p}_{j}") for p in ("F", "der_F") for j in (1, 2)}
