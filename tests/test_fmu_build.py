"""The build step: bundle naming, cache, CLI, and two FMU versions in one process."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from fmu_helpers import SEED, Slave, seed_scenario

import vbfmu.fmu.build as fb
from vbfmu.cli import main
from vbfmu.fmu import ensure_fmu, ensure_fmus, vehicle_spec, vehicle_start_values

pytestmark = pytest.mark.fmu


def test_bundle_is_uniquely_named_and_free_of_vbfmu_imports(seed_fmus):
    sc, fmus = seed_fmus
    with zipfile.ZipFile(fmus["vehicle"]) as z:
        names = z.namelist()
        module = z.read("resources/slavemodule.txt").decode().strip()
        sources = {n: z.read(n).decode() for n in names if n.endswith(".py")
                   and not n.startswith("resources/pythonfmu/")}
    h = fb._hash({**fb.bundle_sources(vehicle_spec(sc)), "kind": "vehicle"})[:10]
    assert module == f"vbfmu_vehicle_{h}"
    for rel in ("physics/vehicle.py", "physics/vehicle_step.py", "fmu/core/vehicle.py",
                "fmu/pythonfmu_slave.py", "fmu/vehicle_def.py"):
        assert f"resources/vbfmu_b{h}/{rel}" in names, rel
    import re

    for n, text in sources.items():
        assert not re.search(r"^\s*(from|import)\s+(vbfmu|models)\b", text, re.M), n


def _start(path, name):
    from fmpy import read_model_description

    md = read_model_description(str(path))
    return next(float(v.start) for v in md.modelVariables if v.name == name)


def test_cache_reuses_and_rebuilds_on_structure_start_values_or_force(tmp_path):
    sc = seed_scenario()
    first = ensure_fmus(sc, tmp_path, backend="pythonfmu")
    stamp = {k: p.stat().st_mtime_ns for k, p in first.items()}
    again = ensure_fmus(sc, tmp_path, backend="pythonfmu")
    assert {k: p.stat().st_mtime_ns for k, p in again.items()} == stamp  # reused
    # a parameter value is a start value of the FMU: same file, rebuilt to carry it
    sc2 = seed_scenario(bridge={"L": 300.0, "rho": 800.0, "EI": 7e8, "n_modes": 3})
    b2 = ensure_fmus(sc2, tmp_path, backend="pythonfmu")["bridge"]
    assert b2 == first["bridge"] and _start(b2, "L") == 300.0
    # ... unless only the structure must match (a master that sets every start value)
    sc3 = seed_scenario(bridge={"L": 350.0, "rho": 800.0, "EI": 7e8, "n_modes": 3})
    b3 = ensure_fmus(sc3, tmp_path, exact=False, backend="pythonfmu")["bridge"]
    assert _start(b3, "L") == 300.0
    # the number of modes is structural: a new file whose name says so
    sc5 = seed_scenario(bridge={"L": 400.0, "rho": 800.0, "EI": 7e8, "n_modes": 5})
    p5 = ensure_fmus(sc5, tmp_path, backend="pythonfmu")["bridge"]
    assert p5.name == "bridge_clamped-clamped_cosine_n5_nc2.fmu" and p5 != first["bridge"]
    # a stale key (e.g. an FMU of an older build) is rebuilt
    key = fb.fmu_key(first["vehicle"])
    fb._rezip(first["vehicle"], {"resources/vbfmu_structure.json": json.dumps({"key": "old"})})
    assert ensure_fmus(sc, tmp_path, backend="pythonfmu")["vehicle"] == first["vehicle"]
    assert fb.fmu_key(first["vehicle"]) == key


def test_a_definition_change_changes_the_key_and_both_versions_run_side_by_side(
        tmp_path, seed_vehicle_fmu):
    """A build from an edited vehicle definition gets its own module and package names, so
    both FMUs can live in one process and each runs its own code."""
    import dataclasses

    from vbfmu.vehicles import VEHICLES, VehicleMatrices, register_vehicle

    sc, original = seed_vehicle_fmu
    vt = VEHICLES["rigid_2dof"]

    def heavier(p, s=None) -> VehicleMatrices:
        m = vt.matrices(p, s)
        return dataclasses.replace(m, M=[[2 * x for x in row] for row in m.M])

    register_vehicle(dataclasses.replace(vt, matrices=heavier), replace=True)
    try:
        spec = vehicle_spec(sc)
        assert fb.cache_key(spec) != fb.fmu_key(original)
        edited = ensure_fmu(spec, tmp_path / "out")
    finally:
        register_vehicle(vt, replace=True)
    sv = vehicle_start_values(sc)
    a, b = Slave(original, "orig", sv), Slave(edited, "edited", sv)
    try:
        for k in range(200):
            a.fmu.doStep(k * 1e-3, 1e-3)
            b.fmu.doStep(k * 1e-3, 1e-3)
        ya, yb = a.get(["y1", "y2"]), b.get(["y1", "y2"])
    finally:
        a.close()
        b.close()
    # heave frequency sqrt(2k/m) differs by sqrt(2): the responses must differ clearly
    assert np.abs(ya - yb).max() > 1e-3 * np.abs(ya).max()


def test_cli_build_writes_and_reuses(tmp_path, capsys):
    assert main(["build", str(SEED), "--out", str(tmp_path), "--backend", "pythonfmu"]) == 0
    out = capsys.readouterr().out
    assert "vehicle_rigid_2dof.fmu (built)" in out
    assert "bridge_clamped-clamped_cosine_n3_nc2.fmu (built)" in out
    # default: the seed experiment
    assert main(["build", "--out", str(tmp_path), "--backend", "pythonfmu"]) == 0
    assert capsys.readouterr().out.count("(up to date)") == 2


def test_cli_build_bad_input_exits_2(tmp_path, capsys):
    assert main(["build", str(tmp_path / "missing.yaml"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vbfmu: error:") and "missing.yaml" in err
