"""The Python API: vbfmu.simulate / load_experiment / build_fmus / compare and the result's
to_csv / to_dataframe / plot, against the CLI and the solvers they wrap."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from fmu_helpers import REPO, SEED

import vbfmu
from vbfmu.cli import main
from vbfmu.errors import ConfigError
from vbfmu.results import SimulationResult

SHORT = {"time": {"t_end": 1.0, "output_dt": 0.01}}


def test_simulate_takes_a_path_a_mapping_or_an_experiment():
    import yaml

    a = vbfmu.simulate(SEED, "monolithic", **SHORT)
    data = yaml.safe_load(SEED.read_text())
    b = vbfmu.simulate(data, "monolithic", **SHORT)
    c = vbfmu.simulate(vbfmu.load_experiment(SEED, **SHORT), "monolithic")
    for r in (b, c):
        assert r.names() == a.names()
        np.testing.assert_array_equal(r["vehicle.y1"], a["vehicle.y1"])
    assert a.scenario.name == "seed_bridge" and a.scenario.t_end == 1.0


def test_overrides_merge_a_section_or_set_one_key():
    exp = vbfmu.load_experiment(SEED, master={"step": 5e-4}, vehicle__speed=20.0)
    assert exp.master.step == 5e-4 and exp.master.extrapolation == 2  # merged, kept
    assert exp.vehicle.speed == 20.0 and exp.vehicle.m == 2500.0
    with pytest.raises(ConfigError) as ei:
        vbfmu.load_experiment(SEED, vehicle__speeed=20.0)
    assert ei.value.key == "vehicle.speeed" and "unknown key" in str(ei.value)
    with pytest.raises(ConfigError, match="master.step"):
        vbfmu.simulate(SEED, master={"step": -1.0})


def test_simulate_cosim_in_process_is_the_coupled_answer():
    ref = vbfmu.simulate(SEED, "monolithic", **SHORT)
    cos = vbfmu.simulate(SEED, backend="inprocess", **SHORT)
    assert cos.solver == "cosim" and cos.info["backend"] == "inprocess"
    err = cos.compare(ref)
    assert err["vehicle.y1"]["rel_peak"] < 1e-6 and err["bridge.w_mid"]["rel_peak"] < 1e-4


def test_to_csv_is_the_cli_results_csv(tmp_path):
    exp = tmp_path / "seed.yaml"
    exp.write_text(SEED.read_text().replace("output_dt: 0.01", "output_dt: 0.01\n  t_end: 0.5"))
    res = vbfmu.simulate(exp, "monolithic")
    res.to_csv(tmp_path / "api.csv")
    assert main(["run", str(exp), "--solver", "monolithic", "--out", str(tmp_path / "cli"),
                 "--no-plots", "--quiet"]) == 0
    assert (tmp_path / "api.csv").read_text() == (tmp_path / "cli" / "results.csv").read_text()
    back = SimulationResult.read_csv(tmp_path / "api.csv")
    np.testing.assert_allclose(back["bridge.w_mid"], res["bridge.w_mid"], rtol=1e-11)


def test_to_dataframe(monkeypatch):
    res = vbfmu.simulate(SEED, "monolithic", **SHORT)
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if pandas were not installed
    with pytest.raises(ImportError, match="pip install pandas"):
        res.to_dataframe()
    monkeypatch.undo()
    pd = pytest.importorskip("pandas")  # an optional third-party dependency
    df = res.to_dataframe()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == ["event", *res.names()]
    np.testing.assert_array_equal(df.index.to_numpy(), res.time)


def test_plot_returns_a_figure_or_writes_the_run_figures(tmp_path):
    res = vbfmu.simulate(SEED, "monolithic", **SHORT)
    fig = res.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "vehicle.y1 [m]", "vehicle.y2 [m]", "bridge.w_mid [m]"]
    files = res.plot(tmp_path / "figs")
    assert sorted(p.name for p in files) == ["contacts.png", "crossing.gif", "deflection.png",
                                             "vehicle.png"]
    with pytest.raises(KeyError, match="no channel 'bridge.w'"):
        res.plot(channels=["bridge.w"])


def test_build_fmus_carries_the_experiment_step(tmp_path):
    from fmpy import read_model_description

    fmus = vbfmu.build_fmus(SEED, tmp_path, master={"step": 2e-3})
    assert set(fmus) == {"vehicle", "bridge"}
    md = read_model_description(str(fmus["vehicle"]))
    assert float(md.defaultExperiment.stepSize) == 2e-3
    road = vbfmu.build_fmus(REPO / "experiments" / "quarter_car_iso_road.yaml", tmp_path)
    assert set(road) == {"vehicle", "road"}  # the road FMU a rigid-road experiment needs


def test_compare_runs_both_solvers():
    c = vbfmu.compare(SEED, backend="inprocess", **SHORT)
    assert c.passed and c.error("vehicle.y1") < 1e-6
    assert c.cosim.solver == "cosim" and c.reference.solver == "monolithic"


def test_the_example_script_runs(tmp_path):
    out = subprocess.run([sys.executable, str(REPO / "examples" / "seed_crossing.py"),
                          "--t-end", "0.5", "--out", str(tmp_path / "ex")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "bridge.w_mid" in out.stdout and (tmp_path / "ex" / "results.csv").is_file()
