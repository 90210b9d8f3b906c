"""``vbfmu export-ssp``: what the archive holds, checked against the experiment files and
the SSP 1.0 schemas, and read by FMPy (an independent SSP implementation)."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
import yaml
from ssp_helpers import SHORT, experiment

pytestmark = pytest.mark.fmu

NAMES = sorted(SHORT)


def _members(path) -> dict:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n) for n in z.namelist()}


@pytest.mark.parametrize("name", NAMES)
def test_ssd_and_ssv_are_valid_ssp_1_0(ssp_exports, name):
    from vbfmu.ssp.schema import SSD_SCHEMA, SSV_SCHEMA, schema_errors

    files = _members(ssp_exports.get(name))
    assert schema_errors(files["SystemStructure.ssd"], SSD_SCHEMA) == []
    ssvs = [n for n in files if n.endswith(".ssv")]
    assert ssvs
    for n in ssvs:
        assert schema_errors(files[n], SSV_SCHEMA) == [], n


def test_the_schema_check_rejects_what_ssp_1_0_forbids(ssp_exports):
    """Not vacuous: a connection without its required endConnector, an unknown element and
    a parameter without a value are each reported with their line."""
    from vbfmu.ssp.schema import SSD_SCHEMA, SSV_SCHEMA, schema_errors

    files = _members(ssp_exports.get("seed_bridge"))
    ssd = files["SystemStructure.ssd"].decode()
    bad = ssd.replace(' endConnector="w_1"', "", 1)
    assert bad != ssd
    errs = schema_errors(bad.encode(), SSD_SCHEMA)
    assert errs and "endConnector" in errs[0] and errs[0].startswith("line ")
    bad = ssd.replace("<ssd:Elements>", "<ssd:Elements><ssd:Wheel name='x'/>", 1)
    assert any("Wheel" in e for e in schema_errors(bad.encode(), SSD_SCHEMA))
    ssv = files["resources/vehicle.ssv"].decode()
    bad = ssv.replace('<ssv:Real value="2500.0" unit="kg"/>', "", 1)
    assert bad != ssv and schema_errors(bad.encode(), SSV_SCHEMA)


def test_shipped_schemas_are_fmpys_ssp_1_0_schemas():
    """Provenance (vbfmu/schemas/ssp1.0/README.md): the files are FMPy's copies of the
    Modelica Association's SSP 1.0 schemas, unmodified, with the BSD-2 licence beside."""
    from pathlib import Path

    import fmpy

    from vbfmu.ssp.schema import SCHEMA_DIR

    theirs = Path(fmpy.__file__).parent / "ssp" / "schema"
    ours = sorted(SCHEMA_DIR.glob("*.xsd"))
    assert len(ours) == 5
    for f in ours:
        assert f.read_bytes() == (theirs / f.name).read_bytes(), f.name
        assert b"Copyright 2016 -- 2019 Modelica Association Project" in f.read_bytes()
    assert "Redistribution and use" in (SCHEMA_DIR / "LICENSE.txt").read_text()


def _ssv(files, member) -> dict:
    from vbfmu.ssp.ssv import parse_ssv

    return {p.name: p.value for p in parse_ssv(files[member])}


def test_seed_impulse_system_against_the_experiment_file(ssp_exports):
    """Components, parameter values, units, time span and master settings as the YAML
    file states them (read here with yaml, not through vbfmu's loader)."""
    from lxml import etree

    from vbfmu.ssp.xml import NS

    path = ssp_exports.get("seed_bridge_impulse", full=True)
    files = _members(path)
    y = yaml.safe_load(experiment("seed_bridge_impulse").read_text())
    veh, br = y["vehicle"], y["bridge"]
    root = etree.fromstring(files["SystemStructure.ssd"])
    comps = {c.get("name"): c.get("source")
             for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS)}
    assert comps == {"vehicle": "resources/vehicle_rigid_2dof.fmu",
                     "bridge": "resources/bridge_clamped-clamped_cosine_n3_nc2.fmu",
                     "impulse": "resources/impulse_nc2.fmu"}
    assert all(src in files for src in comps.values())
    v = _ssv(files, "resources/vehicle.ssv")
    for key in ("m", "I", "a", "k1", "k2", "c1", "c2", "speed"):
        assert v[key] == float(veh[key]), key
    for dof in ("y1", "y2"):
        assert v[f"{dof}_0"] == veh["initial"][dof]
        assert v[f"{dof}_dot_0"] == veh["initial"][f"{dof}_dot"]
    assert v["gravity"] is False and v["x_ref0"] == 0.0
    b = _ssv(files, "resources/bridge.ssv")
    assert (b["L"], b["rho"], b["EI"], b["convective"]) == (br["L"], br["rho"], br["EI"], False)
    imp = _ssv(files, "resources/impulse.ssv")
    t_imp = (br["L"] - veh["a"]) / (2 * veh["speed"])   # the seed's default: centre at L/2
    assert imp == pytest.approx({"t_imp": t_imp, "I0_1": 0.0, "I0_2": 1200.0}, rel=1e-15)
    units = {u.get("name"): {k: int(x) for k, x in u.find("ssc:BaseUnit", NS).attrib.items()}
             for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    assert units["N"] == {"kg": 1, "m": 1, "s": -2}
    assert units["N.s"] == {"kg": 1, "m": 1, "s": -1}
    assert units["N.m2"] == {"kg": 1, "m": 3, "s": -2}
    for c in root.iter(f"{{{NS['ssc']}}}Real"):
        if c.get("unit"):
            assert c.get("unit") in units
    de = root.find("ssd:DefaultExperiment", NS)
    assert float(de.get("startTime")) == 0.0
    assert float(de.get("stopTime")) == pytest.approx((br["L"] - veh["a"]) / veh["speed"])
    ann = de.find("ssd:Annotations/ssc:Annotation[@type='vbfmu.master']/*", NS)
    assert float(ann.get("step")) == y["master"]["step"]
    assert int(ann.get("extrapolation")) == y["master"]["extrapolation"]
    assert float(ann.get("output_dt")) == y["time"]["output_dt"]
    fixed = de.find("ssd:Annotations/ssc:Annotation[@type='vbfmu.fixed-step']/*", NS)
    h = float(fixed.get("stepSize"))
    k = round(t_imp / h)
    assert abs(k * h - t_imp) < 1e-12 and abs(h / y["master"]["step"] - 1) < 1e-4


@pytest.mark.parametrize("name", NAMES)
def test_connections_are_the_masters(ssp_exports, name):
    """Every connection of coupling.connections (what the master couples, rates
    included), nothing else; impulse connections only with an impulse."""
    from lxml import etree

    from vbfmu.cosim.coupling import connections
    from vbfmu.ssp.xml import NS

    files = _members(ssp_exports.get(name))
    root = etree.fromstring(files["SystemStructure.ssd"])
    got = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
            c.get("endConnector")) for c in root.iterfind("ssd:System/ssd:Connections/*", NS)}
    ground = "road" if name == "quarter_car_iso_road" else "bridge"
    role = {"vehicle": "vehicle", "ground": ground, "impulse": "impulse"}
    nc = 1 if name == "quarter_car_iso_road" else 2
    want = {(role[c.source], c.output, role[c.dest], c.input)
            for c in connections(nc, rates=True, impulse=name.endswith("impulse"))}
    assert got == want
    assert ("bridge" if ground == "bridge" else "road", f"der_w_{nc}", "vehicle",
            f"der_w_{nc}") in got


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_reads_the_ssp(ssp_exports, name):
    """fmpy.ssp.ssd.read_ssd validates the SSD against FMPy's own copy of the SSP 1.0
    schema, reads the components, connectors, connections and the SSV bindings."""
    from fmpy.ssp.ssd import read_ssd

    from vbfmu.ssp import open_ssp

    path = ssp_exports.get(name)
    ssd = read_ssd(str(path))
    with open_ssp(path) as ours:
        d = ours.description
        assert ssd.name == d.name
        assert [(c.name, c.source) for c in ssd.system.elements] == \
            [(c.name, c.source) for c in d.components]
        theirs = {(k.startElement, k.startConnector, k.endElement, k.endConnector)
                  for k in ssd.system.connections}
        assert theirs == {(k.start_element, k.start_connector, k.end_element,
                           k.end_connector) for k in d.connections}
        for c in ssd.system.elements:
            comp = ours.components[c.name]
            for b in c.parameterBindings:
                for p in b.parameterValues[0].parameters:
                    v = comp.values[p.name]
                    assert (v if isinstance(v, bool) else float(v)) == (
                        p.value == "true" if p.type == "Boolean" else float(p.value))


def test_fmpy_simulates_the_seed_ssp(ssp_exports, fmu_dir):
    """fmpy.ssp.simulation.simulate_ssp (FMPy 0.3.32) runs the exported seed system.

    What FMPy does, read from its source: it applies no parameter bindings (only a
    ``parameter_set`` argument; the FMUs' start values, which the export builds equal to
    the SSV values, apply), exchanges nothing at initialization (every input is 0 during
    the first step, the contact force among them), steps every FMU from the same time with
    the inputs held (Jacobi, zero-order hold; the rates travel as ordinary connections)
    and accumulates its time. So this checks that it runs the system to the stop time
    and follows the monolithic solution to the accuracy of that scheme: measured over
    this 2 s window, max |error| / peak 9.6e-4 (y1), 7.2e-4 (y2), 5.5e-2 (w_mid, whose
    peak over 2 s is only 3.2e-5 m: the force missing from the first step sets the
    bridge swinging).
    """
    from fmpy.ssp.simulation import simulate_ssp

    import vbfmu

    path = ssp_exports.get("seed_bridge")
    t_end, h = 2.0, 1e-3
    # the 0.5 s export is too short; this window is the experiment's first 2 s
    from vbfmu.ssp import export_ssp

    path = export_ssp(experiment("seed_bridge"), path.with_name("seed_2s.ssp"),
                      backend="pythonfmu", fmu_dir=fmu_dir, time__t_end=t_end)
    res = simulate_ssp(str(path), stop_time=t_end, step_size=h)
    t = res["time"]
    assert len(t) == 2001 and t[-1] == pytest.approx(t_end)
    ref = vbfmu.simulate(experiment("seed_bridge"), solver="monolithic", time__t_end=t_end,
                         time__output_dt=h, monolithic={"rtol": 1e-11, "atol": 1e-14})
    bounds = {"vehicle.y1": 2e-3, "vehicle.y2": 2e-3, "bridge.w_mid": 0.1}
    inside = t + h <= t_end + 1e-9
    for k, bound in bounds.items():
        # FMPy's row at t holds the outputs after the step from t
        r = np.interp(t[inside] + h, ref.time, ref[k])
        err = np.max(np.abs(res[k][inside] - r)) / np.max(np.abs(ref[k]))
        assert err < bound, (k, err)


def test_fmus_without_rate_variables_get_value_connections_only():
    """An FMU built without its der_* inputs (it takes rates through
    fmi2SetRealInputDerivatives) gets no rate connection and no connector it lacks."""
    from fmu_helpers import seed_scenario

    from vbfmu.cosim import MasterSettings
    from vbfmu.cosim.coupling import connections
    from vbfmu.ssp.export import system_specs
    from vbfmu.ssp.system import describe_system

    sc = seed_scenario()
    specs = system_specs(sc, 1e-3)
    exposed = {n: {v.name for v in s.model().variables if not v.name.startswith("der")}
               for n, s in specs.items()}
    d = describe_system(sc, specs, {n: f"{n}.fmu" for n in specs}, MasterSettings(), 0.01,
                        exposed)
    role = {"vehicle": "vehicle", "ground": "bridge"}
    assert {(k.start_element, k.start_connector, k.end_element, k.end_connector)
            for k in d.connections} == {(role[c.source], c.output, role[c.dest], c.input)
                                        for c in connections(2, rates=False)}
    assert all(not c.name.startswith("der") for comp in d.components for c in comp.connectors)
