"""The native generator: its inputs are the one definition (the FMU model's variable table,
the registry's matrices, the spec's structure), its modelDescription is the shared one,
and it refuses a table its kernel does not know."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from native_helpers import bridge_spec_of, fmu_pair, road_spec_of, vehicle_spec_of

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("native_generate")


def _md_table(path):
    from fmpy import read_model_description

    md = read_model_description(str(path))

    def start(v):
        if v.start is None:
            return None
        return float(v.start in ("true", True)) if v.type == "Boolean" else float(v.start)

    variables = [(v.name, v.valueReference, v.type, v.causality, v.variability, v.initial,
                  start(v), v.unit, v.description, v.min, v.max) for v in md.modelVariables]
    outputs = [(u.variable.name, sorted(x.name for x in u.dependencies)) for u in md.outputs]
    initial = [(u.variable.name, sorted(x.name for x in u.dependencies))
               for u in md.initialUnknowns]
    units = {u.name: (u.baseUnit.kg, u.baseUnit.m, u.baseUnit.s, u.baseUnit.rad)
             for u in md.unitDefinitions}
    return md, variables, outputs, initial, units


SPECS = {
    "vehicle": lambda: vehicle_spec_of({"type": "halfcar_5dof", "m": 75.0, "Mb": 1650.0,
                                        "Ib": 2330.0, "me": 200.0, "k": 2.5e5, "c": 1.48e3,
                                        "k1": 2.5e5, "c1": 2.73e3, "k2": 1.3e5,
                                        "c2": 1.02e3, "d": 1.65, "l1": 1.4, "l2": 1.3,
                                        "speed": 10.0}),
    "bridge": lambda: bridge_spec_of(4, "clamped-clamped", "cosine",
                                     road={"profile": "sine", "y0": 0.01, "Lr": 3.0}),
    "road": lambda: road_spec_of({"profile": "ramp", "height": 0.1, "length": 2.0,
                                  "x0": 1.0}),
    "impulse": lambda: _impulse_spec(),
}


def _impulse_spec():
    from fmu_helpers import REPO, seed_scenario

    from vbfmu.fmu import impulse_spec

    return impulse_spec(seed_scenario(REPO / "experiments" / "seed_bridge_impulse.yaml"),
                        1e-3)


def test_the_impulse_source_fires_at_t_imp_like_the_python_model(folder):
    """impulse_j = I0_j from the first communication point at or after t_imp (within the
    model's tolerance of a master's accumulated time), 0 before: both backends alike."""
    from fmu_helpers import Slave

    spec = _impulse_spec()
    t_imp = spec.start_values["t_imp"]
    rows = []
    for which, path in enumerate(fmu_pair(spec, folder)):
        s = Slave(path, f"imp{which}", {})
        try:
            out, t = [s.get(["impulse_1", "impulse_2"])], 0.0
            h = t_imp / 7.0
            for _ in range(12):                  # t += h: lands a rounding off t_imp
                s.fmu.doStep(t, h)
                t += h
                out.append(s.get(["impulse_1", "impulse_2"]))
            rows.append(np.array(out))
        finally:
            s.close()
    assert np.array_equal(rows[0], rows[1])
    fired = np.flatnonzero(np.abs(rows[1]).sum(axis=1) > 0)
    assert fired[0] == 7 and np.all(np.diff(fired) == 1)


@pytest.mark.parametrize("kind", sorted(SPECS))
def test_both_backends_declare_the_same_variables_and_structure(folder, kind):
    """Names, value references, types, causality, variability, initial, start, unit,
    description, min/max, Outputs and InitialUnknowns with their dependencies, unit
    definitions, DefaultExperiment: identical; only the capabilities differ."""
    py, na = fmu_pair(SPECS[kind](), folder)
    a, b = _md_table(py), _md_table(na)
    for x, y in zip(a[1:], b[1:], strict=True):
        assert x == y
    ma, mb = a[0], b[0]
    assert ma.defaultExperiment.stopTime == mb.defaultExperiment.stopTime
    assert ma.defaultExperiment.stepSize == mb.defaultExperiment.stepSize
    ca, cb = ma.coSimulation, mb.coSimulation
    assert (ca.canInterpolateInputs, ca.maxOutputDerivativeOrder) == (False, 0)
    assert (cb.canInterpolateInputs, cb.maxOutputDerivativeOrder) == (True, 2)
    assert cb.canGetAndSetFMUstate and cb.canSerializeFMUstate and not cb.needsExecutionTool
    assert not cb.canNotUseMemoryManagementFunctions
    srcs = mb.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert "model.c" in srcs and "vbfmu_fmi2.c" in srcs


def test_initial_unknowns_name_what_the_models_compute_them_from(folder):
    """The vehicle's DOFs follow only their start values, its speed only `speed`; the
    bridge at rest shows only its deck road and, in der_wd, the contact forces."""
    _, _, _, vinit, _ = _md_table(fmu_pair(SPECS["vehicle"](), folder)[1])
    v = dict(vinit)
    assert v["xb"] == ["xb_0"] and v["theta_b_dot"] == ["theta_b_dot_0"]
    assert v["v_1"] == ["speed"]
    assert {"w_1", "wd_1", "m", "gravity"} <= set(v["F_1"])
    _, _, _, binit, _ = _md_table(fmu_pair(SPECS["bridge"](), folder)[1])
    b = dict(binit)
    assert b["w_1"] == ["x_1"] and b["wd_2"] == ["v_2", "x_2"] and b["q1"] == []
    assert b["w_mid"] == [] and {"F_1", "F_2", "x_1", "EI"} <= set(b["der_wd_1"])


def test_every_registered_type_needs_no_hand_written_c():
    """model.c of every registry entry: its matrices printed from the definition."""
    from test_native_vehicle import TYPES, _vehicle

    from vbfmu.fmu.native.build import unit_of
    from vbfmu.fmu.native.generate import generate_model_c
    from vbfmu.vehicles import VEHICLES

    rng = np.random.default_rng(0)
    builtin = [name for name in VEHICLES if name in TYPES and name != "trailer_test"]
    assert {"rigid_2dof", "quarter_car", "halfcar_5dof", "sprung_mass", "linear",
            "moving_force"} <= set(builtin)
    for name in builtin:
        veh = _vehicle(name, rng)
        spec = vehicle_spec_of(veh | {"speed": 10.0})
        code = generate_model_c(spec.structure["model_identifier"], "{g}",
                                spec.model().variables, unit_of(spec))
        assert "static void vehicle_matrices" in code
        for p in VEHICLES[name].params:   # parameters are p_<i> in C (no name clash)
            assert f"/* {p.name} */" in code


def test_the_generator_refuses_a_table_its_kernel_does_not_know():
    from vbfmu.fmu.core.base import Variable
    from vbfmu.fmu.native.build import unit_of
    from vbfmu.fmu.native.generate import NativeBuildError, generate_model_c

    spec = SPECS["vehicle"]()
    variables, unit = spec.model().variables, unit_of(spec)
    ok = generate_model_c("m", "{g}", variables, unit)
    assert "vehicle_matrices" in ok
    with pytest.raises(NativeBuildError, match="lacks the outputs"):
        generate_model_c("m", "{g}", [v for v in variables if v.name != "xe"], unit)
    with pytest.raises(NativeBuildError, match="bogus"):
        generate_model_c("m", "{g}", variables + [Variable("bogus", "input")], unit)
    flipped = [dataclasses.replace(v, type="Real") if v.name == "gravity" else v
               for v in variables]
    with pytest.raises(NativeBuildError, match="gravity must be Boolean"):
        generate_model_c("m", "{g}", flipped, unit)
    with pytest.raises(NativeBuildError, match="only rate inputs"):
        generate_model_c("m", "{g}", variables, unit,
                         exposed=[v.name for v in variables if v.name != "w_1"])
    # rate inputs may be hidden: the host reaches them through SetRealInputDerivatives
    shown = [v.name for v in variables if not v.name.startswith(("der_w", "der2_w"))]
    code = generate_model_c("m", "{g}", variables, unit, exposed=shown)
    assert '"der_w_1"' not in code and '"w_1"' in code


def test_the_object_cache_is_a_user_cache_not_the_temp_folder(tmp_path, monkeypatch):
    """VBFMU_CACHE_DIR first, then $XDG_CACHE_HOME/vbfmu, then ~/.cache/vbfmu; the temp
    folder only when none can be written."""
    import tempfile

    from vbfmu.fmu.native.generate import object_cache

    monkeypatch.setenv("VBFMU_CACHE_DIR", str(tmp_path / "mine"))
    assert object_cache() == tmp_path / "mine" / "native-obj"
    monkeypatch.delenv("VBFMU_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert object_cache() == tmp_path / "xdg" / "vbfmu" / "native-obj"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert object_cache() == tmp_path / "home" / ".cache" / "vbfmu" / "native-obj"
    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("HOME", str(tmp_path / "file"))   # ~/.cache cannot be made
    assert object_cache().parent == Path(tempfile.gettempdir())
