"""One definition per vehicle type: everything else is derived from the registry entry.

* the generated FMU code evaluates the same definition as the numpy physics;
* the experiment schema carries each parameter with its unit, bounds and default;
* a vehicle type registered in this test alone (a 3-axle truck) runs through the YAML
  schema, the monolithic solver, the FMU build and the co-simulation, with no other edit.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from vbfmu.config import load_experiment
from vbfmu.config.vehicles import vehicle_config_class
from vbfmu.errors import ConfigError
from vbfmu.physics.vehicle import G
from vbfmu.vehicles import (
    VEHICLES,
    Param,
    Tyre,
    VehicleMatrices,
    VehicleType,
    build_vehicle,
    register_vehicle,
)


def _random_values(vt, rng, structure=None):
    vals = {}
    for p in vt.params:
        lo = p.gt if p.gt is not None else (p.ge if p.ge is not None else -2.0)
        lo = max(lo, 0.0) if (p.gt is not None or p.ge is not None) else lo
        vals[p.name] = float(rng.uniform(lo + 0.5, lo + 5.0)) * (
            1e4 if p.unit in ("N/m",) else 1e2 if p.unit in ("N.s/m", "kg", "kg.m2") else 1.0)
    return vals


LINEAR = {"M": [[35.0, 0.0], [0.0, 250.0]], "C": [[1e3, -1e3], [-1e3, 1e3]],
          "K": [[16e3, -16e3], [-16e3, 16e3]], "dofs": ["zu", "zs"],
          "contacts": [{"name": "wheel", "dof": "zu", "k": 160e3, "c": 10.0}]}
MOVING = {"forces": [1e5, 5e4], "offsets": [0.0, 3.0]}


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_generated_fmu_code_evaluates_the_definition(name):
    """The code an FMU bundles (generated from the definition on symbols) equals the
    definition evaluated on floats, at random parameter values."""
    from vbfmu.fmu.codegen import python_vehicle_module

    vt = VEHICLES[name]
    s = {"linear": LINEAR, "moving_force": MOVING}.get(name)
    structure = vt.structure.model_validate(s) if s else None
    ns: dict = {}
    src = python_vehicle_module(vt, structure).replace(
        "from ..physics.vehicle import", "from vbfmu.physics.vehicle import")
    exec(compile(src, f"<{name}>", "exec"), ns)
    rng = np.random.default_rng(3)
    for _ in range(3):
        vals = _random_values(vt, rng, structure)
        a, b = ns["make_vehicle"](vals), vt.build(vals, structure)
        assert a.dofs == b.dofs and a.contacts == b.contacts or all(
            ca.name == cb.name and ca.dof == cb.dof and math.isclose(ca.offset, cb.offset)
            and math.isclose(ca.k, cb.k, rel_tol=1e-15) and math.isclose(ca.c, cb.c,
                                                                         rel_tol=1e-15)
            for ca, cb in zip(a.contacts, b.contacts, strict=True))
        for x, y in ((a.M, b.M), (a.C, b.C), (a.K, b.K), (a.gravity_load, b.gravity_load)):
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=1e-14 * np.abs(y).max(initial=1))
        assert a.body_dof == b.body_dof and a.dof_units == b.dof_units


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_schema_carries_each_parameter_with_unit_bounds_and_default(name):
    vt = VEHICLES[name]
    fields = vehicle_config_class(vt).model_fields
    for p in vt.params:
        f = fields[p.name]
        assert f.description.startswith(p.doc)
        bounds = {k: getattr(m, k) for m in f.metadata for k in ("gt", "ge", "lt", "le")
                  if getattr(m, k, None) is not None}
        assert bounds == p.bounds(), p.name
        assert f.is_required() == (p.default is None)


# --- a new vehicle type, defined here and nowhere else ----------------------------------

TRUCK_SKETCH = """A 3-axle truck: body heave zb and pitch th on three axles (unsprung masses
zu1..zu3) at a1 (front), a2, a3 (rear) from the body centre, each on a suspension
(ks, cs) and a tyre (kt, ct)."""


def truck_matrices(p, structure=None) -> VehicleMatrices:
    a = (p.a1, p.a2, p.a3)
    # element between the body point above axle i (zb + a_i th) and the axle mass zu_i
    n = 5
    K = [[0 * p.M] * n for _ in range(n)]
    C = [[0 * p.M] * n for _ in range(n)]
    for i, ai in enumerate(a):
        e = [1, ai, 0, 0, 0]
        e[2 + i] = -1
        for r in range(n):
            for c in range(n):
                K[r][c] = K[r][c] + p.ks * e[r] * e[c]
                C[r][c] = C[r][c] + p.cs * e[r] * e[c]
    M = [[0 * p.M] * n for _ in range(n)]
    M[0][0], M[1][1], M[2][2], M[3][3], M[4][4] = p.M, p.J, p.mu, p.mu, p.mu
    tyres = tuple(Tyre(f"axle{i + 1}", f"zu{i + 1}", ai, p.kt, p.ct) for i, ai in enumerate(a))
    return VehicleMatrices(M=M, C=C, K=K, tyres=tyres,
                           gravity_load=[-p.M * G, 0 * p.M, -p.mu * G, -p.mu * G, -p.mu * G])


TRUCK = VehicleType(
    name="truck3_test",
    doc="3-axle truck (registered by a test)",
    params=(Param("M", "kg", "body mass", gt=0), Param("J", "kg.m2", "body pitch inertia", gt=0),
            Param("mu", "kg", "axle mass", gt=0), Param("ks", "N/m", "suspension", ge=0),
            Param("cs", "N.s/m", "suspension damping", ge=0), Param("kt", "N/m", "tyre", ge=0),
            Param("ct", "N.s/m", "tyre damping", ge=0, default=0.0),
            Param("a1", "m", "front axle ahead of the centre"),
            Param("a2", "m", "middle axle"), Param("a3", "m", "rear axle")),
    dofs=("zb", "th", "zu1", "zu2", "zu3"), matrices=truck_matrices, body_dof="zb",
    angular_dofs=("th",), sketch=TRUCK_SKETCH)

TRUCK_YAML = """\
name: truck3
vehicle:
  type: truck3_test
  M: 20000.0
  J: 1.2e+5
  mu: 800.0
  ks: 1.2e+6
  cs: 3.0e+4
  kt: 3.5e+6
  a1: 3.0
  a2: -1.5
  a3: -2.8
  speed: 20.0
  x0: 0.0
  initial: {zb: 0.01, th_dot: 0.02}
bridge: {L: 60.0, rho: 4000.0, EI: 2.0e+10, n_modes: 8, support: simply-supported,
         basis: sine}
options: {gravity: true}
time: {t_end: 1.5, output_dt: 0.005}
monolithic: {rtol: 1.0e-10, atol: 1.0e-13}
master: {step: 1.0e-3, extrapolation: 2}
"""


@pytest.fixture
def truck():
    register_vehicle(TRUCK)
    yield TRUCK
    VEHICLES.unregister(TRUCK.name)


def test_a_type_registered_in_a_test_runs_through_schema_solvers_and_fmus(truck, tmp_path):
    from vbfmu.cosim import run_cosim
    from vbfmu.fmu import ensure_fmus
    from vbfmu.monolithic import solve_monolithic
    from vbfmu.scenario import build_scenario

    path = tmp_path / "truck.yaml"
    path.write_text(TRUCK_YAML)
    exp = load_experiment(path)
    veh = exp.vehicle.build()
    assert veh.dofs == truck.dofs and [c.name for c in veh.contacts] == [
        "axle1", "axle2", "axle3"]
    # independent truth: the axle loads carry the whole weight (whatever their split)
    assert veh.static_weights().sum() == pytest.approx((20000.0 + 3 * 800.0) * G, rel=1e-12)
    sc = build_scenario(exp)
    mono = solve_monolithic(sc, exp.monolithic)
    assert mono.success, mono.message
    fmus = ensure_fmus(sc, tmp_path / "fmus", step=exp.master.step)
    # the default backend: native when a C compiler is installed (no hand-written code)
    assert fmus["vehicle"].name in ("vehicle_truck3_test.fmu", "vehicle_truck3_test_native.fmu")
    cos = run_cosim(sc, exp.master, fmus=fmus, progress=False)
    assert cos.success, cos.message
    err = cos.compare(mono)
    for ch in ("vehicle.zb", "vehicle.th", "vehicle.zu1", "bridge.w_mid"):
        assert err[ch]["rel_peak"] < 1e-4, (ch, err[ch])


def test_a_bad_value_of_a_registered_type_is_one_config_error(truck, tmp_path):
    path = tmp_path / "truck.yaml"
    path.write_text(TRUCK_YAML.replace("mu: 800.0", "mu: -1.0"))
    with pytest.raises(ConfigError) as ei:
        load_experiment(path)
    assert ei.value.key == "vehicle.mu" and "> 0" in str(ei.value)


def test_an_unregistered_type_is_rejected_with_the_registered_names(tmp_path):
    path = tmp_path / "x.yaml"
    path.write_text(textwrap.dedent("""\
        vehicle: {type: truck3_test, speed: 10.0}
        time: {t_end: 1.0}
        """))
    with pytest.raises(ConfigError) as ei:
        load_experiment(path)
    assert ei.value.key == "vehicle" and "rigid_2dof" in str(ei.value)


def test_build_vehicle_names_bad_values():
    with pytest.raises(ValueError, match="quarter_car: ms must be > 0"):
        build_vehicle("quarter_car", ms=0.0, mu=35.0, ks=1.0, cs=1.0, kt=1.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        build_vehicle("sprung_mass", m=1.0, k=1.0, q=2.0)
    with pytest.raises(ValueError, match="unknown vehicle type 'bus'"):
        build_vehicle("bus")


def test_the_vehicle_docs_are_generated_from_the_registry():
    """docs/models.md holds what `vbfmu describe --markdown` prints (regenerate it with
    `vbfmu describe --update docs/models.md` after changing a vehicle type)."""
    from pathlib import Path

    from vbfmu.describe import vehicles_markdown

    text = (Path(__file__).resolve().parents[1] / "docs" / "models.md").read_text()
    assert vehicles_markdown() in text
