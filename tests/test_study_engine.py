"""The study engine's fault isolation, outputs and solvers: a run that raises and a run
that kills its worker are recorded as failed with their error and the study goes on;
statistics against numpy; figures; co-simulation runs against the monolithic ones."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from study_helpers import FAST_STUDY, crashing_batch

from vbfmu.cli import main
from vbfmu.config.loader import validate_experiment
from vbfmu.study.engine import run_study
from vbfmu.study.outputs import write_outputs
from vbfmu.study.spec import build_spec


def _spec(text=FAST_STUDY, **study):
    d = yaml.safe_load(text)
    d["study"].update(study)
    return build_spec(validate_experiment(d, "engine.yaml"))


def _small(**study):
    d = yaml.safe_load(FAST_STUDY)
    d["study"]["axes"] = {"vehicle.speed": {"points": [20.0, 30.0, 40.0]},
                          "bridge.damping_ratio": {"points": [0.0, 0.02]}}
    d["study"].update(free_vibration=0.5, rtol=1e-7, **study)
    return build_spec(validate_experiment(d, "engine.yaml"))


def test_a_run_that_raises_is_a_failed_row_and_the_study_goes_on(tmp_path, monkeypatch,
                                                                 capsys):
    import vbfmu.monolithic as mono

    real = mono.solve_monolithic

    def flaky(scenario, *args, **kw):
        if scenario.speed == 30.0:
            raise FloatingPointError("overflow in the test\nsecond line")
        return real(scenario, *args, **kw)

    monkeypatch.setattr(mono, "solve_monolithic", flaky)
    spec = _small()
    res = run_study(spec, tmp_path, serial=True, progress=False)
    assert len(res.rows) == 6 and len(res.failed) == 2
    for r in res.rows:
        if r["vehicle.speed"] == 30.0:
            assert r["status"] == "failed"
            assert r["error"] == "FloatingPointError: overflow in the test second line"
            assert np.isnan(r.get("DAF_w_mid", np.nan))
        else:
            assert r["status"] == "success" and r["error"] == "" and r["DAF_w_mid"] > 1.0
    write_outputs(spec, res, tmp_path, plots=False)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "failed" and s["n_failed"] == 2
    assert {f["vehicle.speed"] for f in s["failed_runs"]} == {30.0}
    t = pq.read_table(tmp_path / "study.parquet")
    assert t.column("status").to_pylist().count("failed") == 2
    # a failed run counts as finished; --retry-failed runs it again
    monkeypatch.setattr(mono, "solve_monolithic", real)
    again = run_study(spec, tmp_path, serial=True, progress=False, retry_failed=True)
    assert again.success and again.info["n_new"] == 2 and again.info["n_skipped"] == 4


def test_a_run_that_kills_its_worker_is_recorded_and_the_rest_finish(tmp_path):
    spec = _small(retries=0)
    res = run_study(spec, tmp_path, workers=1, batch_size=3, progress=False,
                    task=crashing_batch)
    bad = [r for r in res.rows if r["status"] != "success"]
    assert [(r["vehicle.speed"], r["bridge.damping_ratio"]) for r in bad] == [(30.0, 0.0)]
    assert "worker running it died" in bad[0]["error"]
    assert len(res.rows) == 6  # the other runs of its batch were run again, one by one


def test_statistics_figures_and_heat_map(tmp_path):
    spec = _small()
    res = run_study(spec, tmp_path, serial=True, progress=False)
    paths = write_outputs(spec, res, tmp_path, plots=True)
    assert [p.name for p in paths] == ["study.parquet", "summary.json", "daf_vs_speed.png",
                                       "daf_heatmap.png"]
    for p in paths[2:]:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["x_axis"] == "vehicle.speed"
    assert [e["vehicle.speed"] for e in s["statistics"]] == [20.0, 30.0, 40.0]
    for e in s["statistics"]:
        vals = [r["DAF_w_mid"] for r in res.rows if r["vehicle.speed"] == e["vehicle.speed"]]
        st = e["DAF_w_mid"]
        assert st["n"] == 2 and st["mean"] == pytest.approx(np.mean(vals), rel=1e-14)
        assert st["p5"] == pytest.approx(np.percentile(vals, 5), rel=1e-14)
        assert st["p95"] == pytest.approx(np.percentile(vals, 95), rel=1e-14)
        assert st["min"] <= st["p5"] <= st["p50"] <= st["p95"] <= st["max"]
    best = max(res.rows, key=lambda r: r["DAF_w_mid"])
    assert s["extremes"]["DAF_w_mid"]["max"] == best["DAF_w_mid"]
    worst = min(res.rows, key=lambda r: r["Fmin_ratio_wheel"])
    assert s["extremes"]["Fmin_ratio_wheel"]["min"] == worst["Fmin_ratio_wheel"]
    cs = s["bridge"]["critical_speeds"][0]
    assert cs["v_m_s"] == pytest.approx(2 * s["bridge"]["f1_Hz"] * 20.0, rel=1e-12)
    md = pq.read_schema(tmp_path / "study.parquet").metadata
    assert json.loads(md[b"vbfmu.study"])["complete"] is True
    assert not (tmp_path / "study.partial").exists() and not list(tmp_path.glob(".*"))


COSIM = """\
name: cosim_study
vehicle: {type: rigid_2dof, m: 2500.0, I: 320.0, a: 4.5, k1: 5.0e+5, k2: 5.0e+5,
          c1: 3600.0, c2: 3600.0, speed: 20.0}
bridge: {L: 25.0, rho: 2000.0, EI: 1.0e+9, n_modes: 3, support: clamped-clamped,
         basis: cosine}
options: {gravity: true}
master: {algorithm: gauss-seidel, step: 1.0e-3, extrapolation: 2}
study:
  axes:
    vehicle.speed: {points: [20.0, 30.0]}
  responses: [w_mid, contact_force]
  window: exit
  points_per_period: 20
  rtol: 1.0e-9
"""


@pytest.mark.fmu
@pytest.mark.parametrize("backend", ["pythonfmu", "native"])
def test_cosim_study_reuses_its_fmus_and_agrees_with_the_monolithic_one(seed_fmus, fmu_dir,
                                                                       tmp_path, capsys,
                                                                       backend):
    # the seed's car and bridge FMUs (rigid_2dof, clamped-clamped cosine n = 3, two
    # contacts): span, mass and stiffness are FMU parameters, so they are reused as built
    from fmu_helpers import SEED_STEP

    from vbfmu.fmu import ensure_fmus

    ensure_fmus(seed_fmus[0], fmu_dir, step=SEED_STEP, backend=backend)
    exp = tmp_path / "cosim_study.yaml"
    exp.write_text(COSIM)
    mono = tmp_path / "mono"
    assert main(["study", str(exp), "--serial", "--out", str(mono), "--no-plots",
                 "--quiet"]) == 0
    cos = yaml.safe_load(COSIM)
    cos["study"].update(solver="cosim", backend=backend)
    exp.write_text(yaml.safe_dump(cos))
    out = tmp_path / "cosim"
    built = {p: p.stat().st_mtime_ns for p in fmu_dir.glob("*.fmu")}
    assert main(["study", str(exp), "--serial", "--fmu-dir", str(fmu_dir), "--out",
                 str(out), "--no-plots", "--quiet"]) == 0
    assert {p: p.stat().st_mtime_ns for p in fmu_dir.glob("*.fmu")} == built  # reused
    a = pq.read_table(mono / "study.parquet").to_pylist()
    b = pq.read_table(out / "study.parquet").to_pylist()
    assert a[0]["run_key"] != b[0]["run_key"]  # another solver: other runs
    for ra, rb in zip(a, b, strict=True):
        assert rb["status"] == "success"
        for c in ("DAF_w_mid", "DAF_F_rear", "DAF_F_front", "Fmin_ratio_front"):
            assert rb[c] == pytest.approx(ra[c], rel=2e-3), c
