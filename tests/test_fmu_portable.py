"""The FMUs run in a fresh virtual environment that has only numpy (no vbfmu, no fmpy),
driven by a standard-library ctypes host."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmu_helpers import Slave

pytestmark = pytest.mark.fmu

HOST = Path(__file__).with_name("fmu_ctypes_host.py")
_NO_NETWORK = ("NewConnectionError", "Temporary failure in name resolution",
               "Network is unreachable", "No matching distribution found",
               "Could not find a version", "ConnectTimeout", "ReadTimeout",
               "Failed to establish a new connection", "ProxyError")


@pytest.fixture(scope="module")
def numpy_only_python(tmp_path_factory):
    """Python of a new venv (same base interpreter) with numpy installed by pip."""
    venv = tmp_path_factory.mktemp("numpy_only") / "venv"
    base = getattr(sys, "_base_executable", None) or sys.executable
    subprocess.run([base, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q",
                        "--disable-pip-version-check", "numpy"],
                       capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        if any(s in r.stderr for s in _NO_NETWORK):
            pytest.skip(f"pip cannot reach a package index: {r.stderr.strip()[-200:]}")
        pytest.fail(f"pip install numpy failed: {r.stderr}")
    for mod in ("vbfmu", "fmpy", "pythonfmu", "scipy"):
        probe = subprocess.run([str(py), "-c", f"import {mod}"], capture_output=True,
                               cwd=venv)
        assert probe.returncode != 0, f"{mod} must not be importable in the fresh venv"
    return py


def _host(py, fmu, steps, h, start, outs, series=None):
    args = [str(py), str(HOST), str(fmu), str(steps), repr(h), json.dumps(start),
            json.dumps(outs)]
    if series:
        args.append(json.dumps(series))
    r = subprocess.run(args, capture_output=True, text=True, timeout=120, cwd=Path(py).parent)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["numpy_only"]
    return np.array(out["rows"])


def _inprocess(fmu, steps, h, start, outs, series=None):
    s = Slave(fmu, "portable_ref", start)
    rows = []
    try:
        for k in range(steps):
            s.set({n: v[k] for n, v in (series or {}).items()})
            s.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(s.get(outs))
    finally:
        s.close()
    return np.array(rows)


def test_car_and_bridge_fmus_run_with_only_numpy(seed_fmus, numpy_only_python):
    from vbfmu.fmu import bridge_start_values, vehicle_start_values

    sc, fmus = seed_fmus
    steps, h = 200, 1e-3
    outs = ["y1", "y2", "F_1", "x_2"]
    start = vehicle_start_values(sc)
    got = _host(numpy_only_python, fmus["vehicle"], steps, h, start, outs)
    ref = _inprocess(fmus["vehicle"], steps, h, start, outs)
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-15)
    assert np.abs(got[:, 0]).max() > 1e-3  # the car moved

    t = h * np.arange(steps)
    series = {"x_1": list(18.0 * t), "x_2": list(4.5 + 18.0 * t), "v_1": [18.0] * steps,
              "v_2": [18.0] * steps, "F_1": [1e4] * steps, "F_2": [2e4] * steps}
    bouts = ["q1", "q2", "q3", "w_1", "w_mid"]
    bstart = bridge_start_values(sc)
    gotb = _host(numpy_only_python, fmus["bridge"], steps, h, bstart, bouts, series)
    refb = _inprocess(fmus["bridge"], steps, h, bstart, bouts, series)
    assert np.allclose(gotb, refb, rtol=1e-12, atol=1e-18)
    assert np.abs(gotb[:, 0]).max() > 0


def test_car_fmu_runs_in_a_native_host_with_libpython_preloaded(seed_fmus, numpy_only_python,
                                                               tmp_path):
    """What the README tells users of non-Python FMI tools: preload libpython and put a
    numpy on PYTHONPATH. The host is a 60-line C program (compiled here if gcc exists)."""
    import os
    import shutil as sh
    import sysconfig
    import zipfile

    from fmpy import read_model_description

    from vbfmu.fmu import vehicle_start_values

    gcc = sh.which("gcc") or sh.which("cc")
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / (
        sysconfig.get_config_var("INSTSONAME") or "")
    if gcc is None or not libpython.is_file():
        pytest.skip("needs a C compiler and a shared libpython")
    exe = tmp_path / "host"
    subprocess.run([gcc, "-O1", "-o", str(exe), str(HOST.with_name("fmu_native_host.c")),
                    "-ldl"], check=True)
    sc, fmus = seed_fmus
    d = tmp_path / "car"
    zipfile.ZipFile(fmus["vehicle"]).extractall(d)
    md = read_model_description(str(fmus["vehicle"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    sv = {k: v for k, v in vehicle_start_values(sc).items() if not isinstance(v, bool)}
    outs = ["y1", "y2", "F_1"]
    steps, h = 100, 1e-3
    site = subprocess.run([str(numpy_only_python), "-c",
                           "import numpy, os; print(os.path.dirname(os.path.dirname("
                           "numpy.__file__)))"], capture_output=True, text=True, check=True)
    env = {"PATH": os.environ.get("PATH", ""), "LD_PRELOAD": str(libpython),
           "PYTHONPATH": site.stdout.strip()}
    args = [str(exe), str(d), md.coSimulation.modelIdentifier, md.guid, str(steps), repr(h),
            *[f"{vr[k]}={v!r}" for k, v in sv.items()], "--", *[str(vr[n]) for n in outs]]
    r = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    got = np.array([[float(x) for x in line.split()] for line in r.stdout.splitlines()])
    assert np.allclose(got, _inprocess(fmus["vehicle"], steps, h, vehicle_start_values(sc),
                                       outs), rtol=1e-12, atol=1e-15)
