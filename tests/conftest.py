"""Shared pytest fixtures."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

# The native backend's compiled runtime objects (a cache, vbfmu.fmu.native.generate.
# object_cache) go to one folder of the test sessions, not into the user's ~/.cache and
# never into the per-run TMPDIR the CLI tests check is left empty (a machine whose HOME
# cannot be written would fall back to the temp folder)
os.environ.setdefault("VBFMU_CACHE_DIR", str(Path(tempfile.gettempdir()) /
                                             f"vbfmu-test-cache-{os.getuid()}"))


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """One folder for the FMUs of the whole session (the build cache reuses them)."""
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def seed_vehicle_fmu(fmu_dir):
    """The seed experiment's scenario and its pythonfmu vehicle FMU: ``(scenario, Path)``
    (the native FMUs have fixtures of their own in the test_native_* files)."""
    from fmu_helpers import SEED_STEP, seed_scenario

    from vbfmu.fmu import ensure_fmu, vehicle_spec

    sc = seed_scenario()
    return sc, ensure_fmu(vehicle_spec(sc, SEED_STEP), fmu_dir, backend="pythonfmu")


@pytest.fixture(scope="session")
def seed_fmus(fmu_dir):
    """The seed scenario and its pythonfmu FMUs: ``(scenario, {"vehicle": Path,
    "bridge": Path})``."""
    from fmu_helpers import SEED_STEP, seed_scenario

    from vbfmu.fmu import ensure_fmus

    sc = seed_scenario()
    return sc, ensure_fmus(sc, fmu_dir, step=SEED_STEP, backend="pythonfmu")


@pytest.fixture(scope="session")
def cli_fmu_work(tmp_path_factory):
    """A folder whose fmus/ holds the built FMUs of a short seed experiment ``fmu.yaml``
    there: ``(folder, experiment path)``; a run in that folder loads real FMU files and
    builds nothing."""
    from cli_harness import experiment, run_inproc

    d = tmp_path_factory.mktemp("fmu_work")
    p = experiment(d, t_end=0.05, backend=None, name="fmu.yaml")
    o = run_inproc(["build", p, "--out", d / "fmus"], d)
    assert o.rc == 0, o.err
    return d, p


@pytest.fixture(scope="session")
def ssp_exports(tmp_path_factory, fmu_dir):
    """SSP archives of the experiments, each exported once per session
    (``ssp_exports.get("seed_bridge")``; ``full=True``: the whole crossing)."""
    from ssp_helpers import Exports

    return Exports(tmp_path_factory.mktemp("ssp"), fmu_dir)
