"""``vbfmu run --solver monolithic``: files written, summary contents, bad input, failure."""

import json

import numpy as np
import pytest
import yaml

from vbfmu.channels import channel_names, make_channels
from vbfmu.cli import main
from vbfmu.config import load_experiment
from vbfmu.output import dynamic_amplification, write_run
from vbfmu.results import SimulationResult
from vbfmu.scenario import build_scenario

EXP = {
    "name": "small",
    "vehicle": {"type": "rigid_2dof", "m": 2000.0, "I": 1500.0, "a": 3.0, "k1": 4e5,
                "k2": 4e5, "c1": 3000.0, "c2": 3000.0, "speed": 15.0,
                "initial": {"y1": 0.01}},
    "bridge": {"L": 30.0, "rho": 1000.0, "EI": 1e9, "n_modes": 5,
               "support": "clamped-clamped", "basis": "eigen"},
    "time": {"t_end": 0.6, "output_dt": 0.01},
    "solver": "cosim",
}


def _write(tmp_path, data, name="exp.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def _with(**sections):
    d = json.loads(json.dumps(EXP))
    for k, v in sections.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k].update(v)
        else:
            d[k] = v
    return d


def test_run_monolithic_writes_results_summary_and_plots(tmp_path, capsys):
    exp = _write(tmp_path, _with(options={"gravity": True}))
    out = tmp_path / "out"
    assert main(["run", str(exp), "--solver", "monolithic", "--out", str(out)]) == 0
    for f in ("results.csv", "summary.json", "deflection.png", "vehicle.png", "contacts.png",
              "crossing.gif"):
        assert (out / f).is_file(), f
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    sc = build_scenario(load_experiment(exp))
    assert header == ["time", "event", *channel_names(sc)]
    assert header[2:6] == ["vehicle.y1", "vehicle.y2", "vehicle.y1_dot", "vehicle.y2_dot"]
    s = json.loads((out / "summary.json").read_text())
    assert s["solver"] == "monolithic" and s["status"] == "success"
    assert s["counters"]["nfev"] > 0 and s["counters"]["steps"] > 0
    assert s["error_control"]["rtol"] == 1e-9 and s["wall_time_s"] > 0
    assert s["dynamic_amplification"]["DAF"] > 0
    assert "peaks" in s and "bridge.w_mid" in s["peaks"]
    res = SimulationResult.read_csv(out / "results.csv")
    assert res.time[-1] == pytest.approx(0.6)


def test_solver_flag_overrides_yaml_and_default_out_dir(tmp_path, monkeypatch):
    exp = _write(tmp_path, _with(solver="monolithic"))
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(exp), "--no-plots", "--quiet"]) == 0
    assert (tmp_path / "results" / "small" / "results.csv").is_file()
    assert not (tmp_path / "results" / "small" / "deflection.png").exists()


@pytest.mark.parametrize("change,key", [
    (dict(vehicle={"speed": 0.0}), "vehicle.speed"),
    (dict(vehicle={"speed": -3.0}), "vehicle.speed"),
    (dict(vehicle={"a": 31.0}), "vehicle"),
    (dict(bridge={"n_modes": 0}), "bridge.n_modes"),
    (dict(events={"impulse": {"I0": 100.0, "t": 5.0}}), "events.impulse"),
    (dict(events={"impulse": {"I0": 100.0, "x": 100.0}}), "events.impulse"),
    (dict(bridge={"basis": "nope"}), "bridge.basis"),
])
def test_bad_input_one_line_error_exit_2(tmp_path, capsys, change, key):
    exp = _write(tmp_path, _with(**change))
    code = main(["run", str(exp), "--solver", "monolithic", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_impulse_on_a_moving_force_is_rejected(tmp_path, capsys):
    exp = _write(tmp_path, _with(vehicle={"type": "moving_force", "forces": [1e4],
                                          "offsets": [0.0], "speed": 15.0},
                                 events={"impulse": {"I0": 10.0, "contact": "p1", "t": 0.3}}))
    d = yaml.safe_load(exp.read_text())
    d["vehicle"] = {"type": "moving_force", "forces": [1e4], "offsets": [0.0], "speed": 15.0}
    exp = _write(tmp_path, d)
    code = main(["run", str(exp), "--solver", "monolithic", "--out", str(tmp_path / "o")])
    assert code == 2
    assert "no vehicle DOF" in capsys.readouterr().err


def test_failed_run_is_marked_and_gets_no_plots(tmp_path, monkeypatch, capsys):
    import vbfmu.monolithic as mono

    exp = _write(tmp_path, _with(solver="monolithic"))
    sc = build_scenario(load_experiment(exp))

    def broken(scenario, settings=None, **kw):
        t = scenario.t_out[:5]
        nv, n = scenario.vehicle.nv, scenario.bridge.n
        ch = make_channels(scenario, t, np.zeros((5, n)), np.zeros((5, n)),
                           np.zeros((5, nv)), np.zeros((5, nv)))
        return SimulationResult(t, ch, solver="monolithic", status="partial",
                                message="DOP853 failed at t = 0.04 s: step size too small")

    monkeypatch.setattr(mono, "solve_monolithic", broken)
    out = tmp_path / "o"
    assert main(["run", str(exp), "--out", str(out)]) == 1
    assert "partial" in capsys.readouterr().err
    assert (out / "results.csv").read_text().startswith("# status: partial")
    assert json.loads((out / "summary.json").read_text())["status"] == "partial"
    assert not (out / "deflection.png").exists()
    paths = write_run(broken(sc), sc, tmp_path / "o2")
    assert [p.name for p in paths] == ["results.csv", "summary.json"]


def test_daf_only_with_constant_loads(tmp_path):
    from vbfmu.monolithic import solve_monolithic

    sc = build_scenario(load_experiment(_write(tmp_path, _with())))
    assert dynamic_amplification(solve_monolithic(sc, rtol=1e-6), sc) is None


def test_rigid_road_run(tmp_path):
    """No bridge: the vehicle on a rigid sine road; no bridge channels, plots still work."""
    d = _with(road={"profile": "sine", "y0": 0.01, "Lr": 2.0})
    del d["bridge"]
    exp = _write(tmp_path, d)
    out = tmp_path / "o"
    assert main(["run", str(exp), "--solver", "monolithic", "--out", str(out), "--quiet"]) == 0
    header = (out / "results.csv").read_text().splitlines()[0]
    assert "bridge." not in header and "contact.front.w" in header
    assert (out / "vehicle.png").is_file() and not (out / "crossing.gif").exists()


@pytest.mark.parametrize("method", ["DOP853", "LSODA"])
def test_numerical_failure_is_a_status_not_an_exception(tmp_path, monkeypatch, method):
    """A right-hand side that blows up (non-finite) mid-run: status partial, message, the
    samples before the failing stretch (here up to the impulse at 0.2 s) kept; no
    exception."""
    from vbfmu.monolithic import solve_monolithic
    from vbfmu.physics.coupled import ModalSystem

    orig = ModalSystem.rhs_factory

    def poisoned(self, on_span):
        f = orig(self, on_span)

        def g(t, z):
            out = f(t, z)
            if t > 0.3:
                out = out * np.inf
            return out

        return g

    monkeypatch.setattr(ModalSystem, "rhs_factory", poisoned)
    exp = _write(tmp_path, _with(events={"impulse": {"I0": 10.0, "t": 0.2}}))
    sc = build_scenario(load_experiment(exp))
    with np.errstate(all="ignore"):
        r = solve_monolithic(sc, method=method)
    assert r.status in ("partial", "failed") and r.message
    assert r.status == "partial" and r.time[-1] == pytest.approx(0.2)
    assert ("non-finite" in r.message) or ("step size" in r.message)
    assert np.all(np.isfinite(r["vehicle.y1"]))


def test_cosim_solver_path_writes_the_same_columns(tmp_path):
    """``--solver cosim`` goes through vbfmu.cosim.run_cosim (here with the FMU models in
    process, ``--backend inprocess``: no FMU build) and writes the same columns as the
    monolithic run."""
    exp = _write(tmp_path, _with(master={"step": 2e-3}, time={"t_end": 0.1}))
    assert main(["run", str(exp), "--out", str(tmp_path / "c"), "--no-plots", "--quiet",
                 "--backend", "inprocess"]) == 0
    assert main(["run", str(exp), "--solver", "monolithic", "--out", str(tmp_path / "m"),
                 "--no-plots", "--quiet"]) == 0
    c = SimulationResult.read_csv(tmp_path / "c" / "results.csv")
    m = SimulationResult.read_csv(tmp_path / "m" / "results.csv")
    assert c.names() == m.names()
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["solver"] == "cosim"
    err = c.compare(m)["vehicle.y1"]["rel_peak"]
    assert err < 1e-2  # a coupled answer, not a copy (the master's own tests bound it)
