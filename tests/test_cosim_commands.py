"""``vbfmu compare`` and ``vbfmu convergence`` (on the pure-Python slaves: no FMU build)."""

import functools
import json

import pytest

from vbfmu.analysis.compare import resolve_tolerances
from vbfmu.analysis.convergence import measured_order
from vbfmu.cli import main
from vbfmu.errors import ConfigError

SEED = "experiments/seed_bridge.yaml"


@pytest.fixture(autouse=True)
def fake_slaves(monkeypatch):
    import vbfmu.cosim as cosim

    monkeypatch.setattr(cosim, "run_cosim", functools.partial(cosim.run_cosim, backend="inprocess"))


def test_compare_passes_within_tolerance(tmp_path, capsys):
    rc = main(["compare", SEED, "--t-end", "0.3", "--out", str(tmp_path), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "vehicle.y1" in out and "bridge.w_mid" in out and "EXCEEDED" not in out
    data = json.loads((tmp_path / "compare.json").read_text())
    assert data["passed"] is True
    rows = {r["channel"]: r for r in data["channels"]}
    assert rows["vehicle.y1"]["tolerance"] == 1e-4
    assert rows["vehicle.y1"]["rel_peak"] < 1e-4
    assert (tmp_path / "compare.png").stat().st_size > 0


def test_compare_fails_when_a_tolerance_is_exceeded(tmp_path, capsys):
    rc = main(["compare", SEED, "--t-end", "1.0", "--step", "0.02", "--extrapolation", "0",
               "--out", str(tmp_path), "--quiet", "--no-plots"])
    cap = capsys.readouterr()
    assert rc == 1
    assert "EXCEEDED" in cap.out
    assert "exceed compare.tolerance" in cap.err and "bridge.w_mid" in cap.err
    assert json.loads((tmp_path / "compare.json").read_text())["passed"] is False


def test_compare_bad_override_is_a_one_line_error(tmp_path, capsys):
    rc = main(["compare", SEED, "--step", "-1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "master.step" in err and len(err.strip().splitlines()) == 1


def test_tolerance_patterns():
    chans = ["vehicle.y1", "vehicle.y2", "vehicle.y1_dot", "bridge.w_mid"]
    tol = resolve_tolerances({"vehicle.*": 1e-3, "vehicle.y*_dot": 1e-2, "vehicle.y1": 1e-5},
                             chans)
    assert tol == {"vehicle.y1": 1e-5, "vehicle.y2": 1e-3, "vehicle.y1_dot": 1e-2}
    with pytest.raises(ConfigError, match="compare.tolerance.bridge.wmid"):
        resolve_tolerances({"bridge.wmid": 1e-3}, chans, "x.yaml")


def test_convergence_command(tmp_path, capsys):
    rc = main(["convergence", SEED, "--steps", "2e-3", "1e-3", "--t-end", "0.3",
               "--orders", "0", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0 and "measured" in out
    data = json.loads((tmp_path / "convergence.json").read_text())
    orders = {r["extrapolation"]: r["measured_order"] for r in data["results"]}
    assert abs(orders[0] - 1.0) < 0.3 and abs(orders[1] - 2.0) < 0.4
    assert (tmp_path / "convergence.png").is_file() and (tmp_path / "convergence.csv").is_file()


def test_measured_order_is_the_log_log_slope():
    assert measured_order([4, 2, 1], [16, 4, 1]) == pytest.approx(2.0)
    assert measured_order([2, 1], [float("nan"), 1.0]) != measured_order([2, 1], [2.0, 1.0])


def test_run_with_a_failing_fmu_writes_a_partial_result_and_exits_1(tmp_path, capsys,
                                                                     monkeypatch):
    """The whole chain for a fault: the bridge's doStep fails at 0.2 s, ``vbfmu run``
    writes the samples so far marked partial, no plots, exit status 1."""
    import vbfmu.cosim as cosim
    from vbfmu.cosim import live_slaves
    from vbfmu.cosim.overrides import with_overrides

    real = cosim.run_cosim.func  # the fixture's partial(run_cosim, backend="inprocess")

    def failing(scenario, settings=None, **kw):
        def inject(role, slave):
            from vbfmu.cosim.faults import FailingSlave

            return FailingSlave(slave, 0.2) if role == "ground" else slave

        kw.setdefault("wrap", inject)
        return real(scenario, settings, **kw)

    monkeypatch.setattr(cosim, "run_cosim", functools.partial(failing, backend="inprocess"))
    exp = tmp_path / "short.yaml"
    import yaml

    from vbfmu.config import load_experiment

    data = with_overrides(load_experiment(SEED), {"time.t_end": 0.5}).model_dump(
        exclude_none=True)
    exp.write_text(yaml.safe_dump(data))
    rc = main(["run", str(exp), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1 and "partial" in err and "fmi2DoStep" in err
    first = (tmp_path / "out" / "results.csv").read_text().splitlines()[0]
    assert first.startswith("# status: partial")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "partial"
    assert not list((tmp_path / "out").glob("*.png"))
    assert not live_slaves()
