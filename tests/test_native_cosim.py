"""Native FMUs in vbfmu's co-simulation: the master passes rates the FMI way to an FMU
that can interpolate its inputs, the seed crossings keep their accuracy on both backends,
and the CLI builds and runs either backend (summary.json says which, and the files)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fmu_helpers import REPO

from vbfmu.config import load_experiment
from vbfmu.cosim import run_cosim
from vbfmu.monolithic import solve_monolithic
from vbfmu.scenario import build_scenario

pytestmark = pytest.mark.fmu

SEED = REPO / "experiments" / "seed_bridge.yaml"
IMPULSE = REPO / "experiments" / "seed_bridge_impulse.yaml"
KEYS = ("vehicle.y1", "vehicle.y2", "bridge.w_mid")


@pytest.fixture(scope="module")
def seed():
    exp = load_experiment(SEED)
    return exp, build_scenario(exp)


@pytest.fixture(scope="module")
def native_seed_fmus(seed, tmp_path_factory):
    from vbfmu.fmu import ensure_fmus

    exp, sc = seed
    return ensure_fmus(sc, tmp_path_factory.mktemp("native_seed"), backend="native",
                       step=exp.master.step)


@pytest.fixture(scope="module")
def rate_free_fmus(seed, tmp_path_factory):
    """The seed's native FMUs without any rate variable (no der_*, der2_* inputs or
    outputs): a host reaches the rates only through fmi2SetRealInputDerivatives and
    fmi2GetRealOutputDerivatives."""
    from vbfmu.fmu import scenario_specs
    from vbfmu.fmu.native import build_native

    exp, sc = seed
    folder = tmp_path_factory.mktemp("rate_free")
    out = {}
    for role, spec in scenario_specs(sc, exp.master.step).items():
        names = [v.name for v in spec.model().variables
                 if not v.name.startswith(("der_", "der2_"))]
        out[role] = build_native(spec, folder / f"{role}.fmu", exposed=names, win64=False)
    return out


def test_the_master_uses_the_standard_functions_when_an_fmu_declares_them(
        seed, native_seed_fmus, rate_free_fmus):
    """Second-order Gauss-Seidel through FMU2Slave's setRealInputDerivatives (orders 1, 2)
    and, where the FMU has no rate outputs, getRealOutputDerivatives: bit for bit the run
    through the FMUs' rate variables' slots."""
    from fmpy import read_model_description

    from vbfmu.cosim.coupling import Coupling
    from vbfmu.cosim.slave import _FmiInputDerivativePort, _FmiOutputDerivativePort

    exp, sc = seed
    assert exp.master.extrapolation == 2
    for path in rate_free_fmus.values():
        md = read_model_description(str(path))
        assert not [v.name for v in md.modelVariables if v.name.startswith("der")]
    ports = []
    original = Coupling.__init__

    def spy(self, *a, **k):
        original(self, *a, **k)
        ports.append((self.veh_in, self.gnd_in, self.veh_out, self.gnd_out))

    Coupling.__init__ = spy
    try:
        full = run_cosim(sc, exp.master, fmus=native_seed_fmus, progress=False)
        bare = run_cosim(sc, exp.master, fmus=rate_free_fmus, progress=False)
    finally:
        Coupling.__init__ = original
    assert full.success and bare.success
    assert all(isinstance(p, _FmiInputDerivativePort) for p in ports[0][:2] + ports[1][:2])
    assert all(isinstance(p, _FmiOutputDerivativePort) for p in ports[1][2:])
    for k in KEYS + ("contact.rear.F", "contact.front.w"):
        assert np.array_equal(full[k], bare[k]), k


def test_rates_through_the_rate_inputs_where_an_fmu_cannot_interpolate(seed):
    """The in-process models (and pythonfmu FMUs) take the der_*/der2_* inputs: the same
    coupling, the same numbers as the native FMUs to rounding."""
    from vbfmu.cosim.overrides import with_overrides

    exp, _ = seed
    short = build_scenario(with_overrides(exp, {"time.t_end": 2.0}))
    a = run_cosim(short, exp.master, backend="inprocess", progress=False)
    b = run_cosim(short, exp.master, backend="native", progress=False)
    for k in KEYS:
        assert np.abs(a[k] - b[k]).max() <= 1e-10 * np.abs(a[k]).max(), k


@pytest.mark.parametrize("path", [SEED, IMPULSE], ids=["seed", "impulse"])
def test_the_seed_crossings_keep_their_accuracy_with_native_fmus(path, tmp_path):
    """Whole crossing, h = 1 ms, order-2 Gauss-Seidel, against the monolithic solver at
    rtol 1e-11 (measured 4.9e-9 / 3.7e-9 / 1.8e-6 of the peaks for the seed, as the
    pythonfmu FMUs)."""
    exp = load_experiment(path)
    sc = build_scenario(exp)
    ref = solve_monolithic(sc, rtol=1e-11, atol=1e-14)
    res = run_cosim(sc, exp.master, backend="native", fmu_dir=tmp_path, progress=False)
    assert res.success, res.message
    assert res.info["backend"] == "native"
    e = res.compare(ref)
    err = [e[k]["rel_peak"] for k in KEYS]
    print(f"\n{path.stem}: {err}")
    limits = (1e-8, 1e-8, 4e-6) if path == SEED else (1e-7, 1e-7, 2e-7)
    assert all(x < lim for x, lim in zip(err, limits, strict=True)), err


@pytest.mark.parametrize("path", [SEED, IMPULSE], ids=["seed", "impulse"])
def test_cli_builds_and_runs_the_seed_experiments_with_both_backends(path, tmp_path):
    """What CI runs: ``vbfmu build EXP --backend B`` then ``vbfmu run EXP --backend B
    --fmu-dir DIR`` for both backends; summary.json records the backend and the FMU
    files, both backends' FMUs sit side by side in one folder, and the two runs agree."""
    from vbfmu.cli import main
    from vbfmu.results import SimulationResult

    fmus = tmp_path / "fmus"
    runs = {}
    for backend in ("native", "pythonfmu"):
        assert main(["build", str(path), "--out", str(fmus), "--backend", backend]) == 0
        suffix = "_native" if backend == "native" else ""
        out = tmp_path / backend
        assert main(["run", str(path), "--backend", backend, "--fmu-dir", str(fmus),
                     "--out", str(out), "--no-plots", "--quiet"]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["backend"] == backend and summary["status"] == "success"
        assert summary["fmus"]["vehicle"].endswith(f"vehicle_rigid_2dof{suffix}.fmu")
        assert summary["fmus"]["ground"].endswith(
            f"bridge_clamped-clamped_cosine_n3_nc2{suffix}.fmu")
        runs[backend] = SimulationResult.read_csv(out / "results.csv")
    assert sorted(p.name for p in fmus.glob("*.fmu")) == [
        "bridge_clamped-clamped_cosine_n3_nc2.fmu",
        "bridge_clamped-clamped_cosine_n3_nc2_native.fmu",
        "vehicle_rigid_2dof.fmu", "vehicle_rigid_2dof_native.fmu"]
    e = runs["native"].compare(runs["pythonfmu"])
    assert max(e[k]["rel_peak"] for k in KEYS) <= 1e-9, {k: e[k]["rel_peak"] for k in KEYS}


def test_the_default_backend_is_native_where_a_compiler_is(seed, monkeypatch):
    from vbfmu.fmu import resolve_backend
    from vbfmu.fmu.settings import FmuSettings

    assert FmuSettings().backend == "auto"
    assert resolve_backend("auto") == "native"
    from vbfmu.ssp import default_backend

    assert default_backend() == "native"
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CC", raising=False)
    assert resolve_backend("auto") == "pythonfmu"
    assert default_backend() == "pythonfmu"      # an SSP export without a compiler
    assert resolve_backend("pythonfmu") == "pythonfmu"


def test_the_comfort_psd_is_scipy_welch_without_scipy():
    """Every run writes the comfort PSD: numpy's Welch, equal to scipy.signal.welch (whose
    import alone cost ~0.5 s per run)."""
    from scipy.signal import welch

    from vbfmu.analysis.comfort import welch_psd

    rng = np.random.default_rng(4)
    for n, seg in ((7, None), (100, None), (1000, 0.5), (4097, None), (4097, 0.013)):
        a = rng.normal(size=n) + 3.0
        f, G = welch_psd(a, 200.0, seg)
        nper = max(min(256, n), n // 4) if seg is None else int(round(seg * 200.0))
        nper = min(max(8, min(nper, n)), n)
        f2, G2 = welch(a, fs=200.0, window="hann", nperseg=nper, noverlap=nper // 2,
                       detrend="constant", scaling="density")
        assert np.array_equal(f, f2)
        assert np.abs(G - G2).max() <= 1e-14 * np.abs(G2).max()


def test_a_run_does_not_import_scipy_signal(tmp_path):
    import subprocess
    import sys

    code = ("import sys; from vbfmu.cli import main; "
            f"rc = main(['run', {str(SEED)!r}, '--out', {str(tmp_path / 'o')!r}, '--no-plots', "
            f"'--quiet', '--fmu-dir', {str(tmp_path / 'f')!r}, '--backend', 'inprocess']); "
            "print(rc, 'scipy.signal' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, check=True).stdout.split()
    assert out == ["0", "False"], out


def test_native_fmus_are_cached_like_pythonfmu(tmp_path):
    """Reused when up to date; rebuilt (same file) when a start value changes, unless
    ``exact=False``; a structural change is a new file; ``force`` rebuilds."""
    from fmpy import read_model_description
    from fmu_helpers import seed_scenario

    from vbfmu.fmu import ensure_fmus
    from vbfmu.fmu.build import fmu_keys

    def start(path, name):
        md = read_model_description(str(path))
        return next(float(v.start) for v in md.modelVariables if v.name == name)

    sc = seed_scenario()
    first = ensure_fmus(sc, tmp_path, backend="native")
    stamp = {k: p.stat().st_mtime_ns for k, p in first.items()}
    assert {k: p.stat().st_mtime_ns for k, p in ensure_fmus(sc, tmp_path, backend="native")
            .items()} == stamp
    assert set(fmu_keys(first["bridge"])) == {"key", "structural_key"}
    sc2 = seed_scenario(bridge={"L": 300.0, "rho": 800.0, "EI": 7e8, "n_modes": 3})
    b2 = ensure_fmus(sc2, tmp_path, backend="native")["bridge"]
    assert b2 == first["bridge"] and start(b2, "L") == 300.0
    sc3 = seed_scenario(bridge={"L": 350.0, "rho": 800.0, "EI": 7e8, "n_modes": 3})
    b3 = ensure_fmus(sc3, tmp_path, backend="native", exact=False)["bridge"]
    assert start(b3, "L") == 300.0
    sc5 = seed_scenario(bridge={"L": 400.0, "rho": 800.0, "EI": 7e8, "n_modes": 5})
    assert ensure_fmus(sc5, tmp_path, backend="native")["bridge"].name == \
        "bridge_clamped-clamped_cosine_n5_nc2_native.fmu"
    before = first["vehicle"].stat().st_mtime_ns
    ensure_fmus(sc, tmp_path, backend="native", force=True)
    assert first["vehicle"].stat().st_mtime_ns != before


def test_the_experiments_fmu_backend_section_decides(tmp_path):
    import yaml

    from vbfmu.cli import main

    data = yaml.safe_load(SEED.read_text())
    data["time"] = {"t_end": 0.5, "output_dt": 0.01}
    for backend in ("native", "inprocess"):
        data["fmu"] = {"backend": backend}
        exp = tmp_path / f"{backend}.yaml"
        exp.write_text(yaml.safe_dump(data))
        out = tmp_path / backend
        assert main(["run", str(exp), "--out", str(out), "--no-plots", "--quiet",
                     "--fmu-dir", str(tmp_path / "fmus")]) == 0
        assert json.loads((out / "summary.json").read_text())["backend"] == backend
