"""The ``study:`` section: axes, draws, combination, run keys, and bad input as one line
naming the file and key (exit 2, no traceback). No runs are solved here."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml
from study_helpers import FAST_STUDY, free_port

from vbfmu.cli import main
from vbfmu.config.loader import validate_experiment
from vbfmu.config.study import AxisConfig
from vbfmu.errors import ConfigError
from vbfmu.study.spec import build_spec


def _data(**study):
    d = yaml.safe_load(FAST_STUDY)
    d["study"].update(study)
    return d


def _spec(d, src="s.yaml"):
    return build_spec(validate_experiment(d, src))


# -- axes and combination ----------------------------------------------------------------


def test_grid_points_and_log_grid_values():
    assert AxisConfig(start=1.0, stop=2.0, num=3).values() == [1.0, 1.5, 2.0]
    assert AxisConfig(start=1.0, stop=100.0, num=3, scale="log").values() == \
        pytest.approx([1.0, 10.0, 100.0])
    assert AxisConfig(points=[3, "B", True]).values() == [3, "B", True]


def test_random_draws_are_reproducible_and_follow_their_distribution():
    a = AxisConfig(distribution="normal", mean=5e5, std=5e4, count=4000, seed=7)
    v = np.array(a.values())
    assert v.tolist() == AxisConfig(**a.model_dump()).values()  # same seed, same draws
    assert v.tolist() != AxisConfig(**{**a.model_dump(), "seed": 8}).values()
    # sampling error of the mean ~ std / sqrt(n) = 790
    assert abs(v.mean() - 5e5) < 4 * 5e4 / np.sqrt(4000)
    assert v.std() == pytest.approx(5e4, rel=0.06)
    ln = np.array(AxisConfig(distribution="lognormal", mean=2.0, std=0.5, count=4000,
                             seed=1).values())
    assert ln.min() > 0 and ln.mean() == pytest.approx(2.0, rel=0.03)
    assert ln.std() == pytest.approx(0.5, rel=0.08)
    u = np.array(AxisConfig(distribution="uniform", low=-1.0, high=3.0, count=2000).values())
    assert u.min() >= -1.0 and u.max() < 3.0 and u.mean() == pytest.approx(1.0, abs=0.1)
    ints = AxisConfig(distribution="integers", low=1, high=30, count=30, seed=3).values()
    assert sorted(ints) == list(range(1, 31))  # without repetition


def test_product_and_zip_combine_the_axes_in_file_order():
    spec = _spec(_data())
    assert spec.paths == ["vehicle.speed", "bridge.damping_ratio"]
    assert len(spec) == 40 and len(set(spec.keys)) == 40
    assert spec.runs[0] == {"vehicle.speed": 20.0, "bridge.damping_ratio": 0.0}
    assert spec.runs[1] == {"vehicle.speed": 20.0, "bridge.damping_ratio": 0.01}
    z = _spec(_data(combine="zip", axes={"vehicle.speed": {"points": [20.0, 30.0]},
                                         "bridge.damping_ratio": {"points": [0.0, 0.02]}}))
    assert z.runs == [{"vehicle.speed": 20.0, "bridge.damping_ratio": 0.0},
                      {"vehicle.speed": 30.0, "bridge.damping_ratio": 0.02}]


def test_integer_keys_take_whole_numbers_from_a_grid():
    d = _data(axes={"road.seed": {"start": 1, "stop": 4, "num": 4}})
    d["road"] = {"profile": "iso8608", "class": "B", "seed": 0, "length": 30.0}
    spec = _spec(d)
    assert [r["road.seed"] for r in spec.runs] == [1, 2, 3, 4]
    assert all(type(r["road.seed"]) is int for r in spec.runs)


def test_run_keys_follow_the_parameters_not_the_axes():
    a = _spec(_data())
    b = _spec(_data(axes={"bridge.damping_ratio": {"start": 0.0, "stop": 0.07, "num": 8},
                          "vehicle.speed": {"points": [20.0, 30.0, 40.0, 50.0, 60.0, 70.0]}}))
    key_a = dict(zip([tuple(sorted(r.items())) for r in a.runs], a.keys, strict=True))
    key_b = dict(zip([tuple(sorted(r.items())) for r in b.runs], b.keys, strict=True))
    assert all(key_b[k] == v for k, v in key_a.items())  # reordered and extended: same keys
    c = _spec(_data(rtol=1e-8))  # a setting that changes the numbers: new keys
    assert not set(c.keys) & set(a.keys)
    d = _spec(_data(batch_size=3, retries=1))  # bookkeeping only: same keys
    assert d.keys == a.keys


def test_a_sweep_section_runs_as_a_one_axis_study():
    from vbfmu.config import load_experiment

    exp = load_experiment("experiments/fryba_moving_force_sweep.yaml")
    spec = build_spec(exp)
    assert spec.paths == ["vehicle.speed"] and len(spec) == 30
    assert spec.settings.window == "on_span" and spec.settings.rtol == 1e-8
    assert spec.runs[0]["vehicle.speed"] == pytest.approx(7.853981633974483)


# -- bad input -----------------------------------------------------------------------------


def _cli_error(tmp_path, capsys, data, *opts) -> str:
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    rc = main(["study", str(p), "--out", str(tmp_path / "o"), "--quiet", *opts])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"vbfmu: error: {p}: ") or "--scheduler" in err, err
    return err


@pytest.mark.parametrize("axes,key,words", [
    ({"vehicle.kk": {"points": [1.0]}}, "study.axes.vehicle.kk", "unknown path"),
    ({"vehicle.speed.x": {"points": [1.0]}}, "study.axes.vehicle.speed.x", "is a value"),
    ({"bridge": {"points": [1.0]}}, "study.axes.bridge", "not a scalar"),
    ({"vehicle.initial": {"points": [1.0]}}, "study.axes.vehicle.initial", "not a scalar"),
    ({"time.t_end": {"points": [1.0]}}, "study.axes.time.t_end", "not set"),
    ({"study.rtol": {"points": [1e-6]}}, "study.axes.study.rtol", "cannot be varied"),
    ({"vehicle.speed": {"points": []}}, "study.axes.vehicle.speed.points", "at least 1"),
    ({"vehicle.speed": {}}, "study.axes.vehicle.speed", "exactly one of"),
    ({"vehicle.speed": {"start": 1.0, "stop": 2.0, "num": 0}},
     "study.axes.vehicle.speed.num", "must be >= 1"),
    ({"vehicle.speed": {"distribution": "uniform", "low": 1.0, "high": 2.0, "count": 0}},
     "study.axes.vehicle.speed.count", "must be >= 1"),
    ({"vehicle.k": {"distribution": "normal", "mean": 1e5, "std": -1.0, "count": 3}},
     "study.axes.vehicle.k", "std > 0"),
    ({"vehicle.k": {"distribution": "uniform", "low": 2.0, "high": 1.0, "count": 3}},
     "study.axes.vehicle.k", "low < high"),
    ({"vehicle.k": {"distribution": "normal", "mean": 1e5, "low": 1.0, "count": 3}},
     "study.axes.vehicle.k", "normal takes mean, std"),
    ({"vehicle.k": {"distribution": "gamma", "count": 3}}, "study.axes.vehicle.k.distribution",
     "allowed"),
    ({"vehicle.speed": {"points": [10.0, 10.0]}}, "study.axes.vehicle.speed", "not repeat"),
    ({"vehicle.speed": {"points": ["fast"]}}, "study.axes.vehicle.speed", "takes numbers"),
    ({"vehicle.k": {"points": [1e5, -1.0]}}, "study.axes.vehicle.k", "run 1"),
    ({}, "study.axes", "at least 1"),
])
def test_bad_axis_is_one_line_naming_the_key(tmp_path, capsys, axes, key, words):
    err = _cli_error(tmp_path, capsys, _data(axes=axes))
    assert f": {key}: " in err and words in err, err


@pytest.mark.parametrize("study,key,words", [
    ({"combine": "zip", "axes": {"vehicle.speed": {"points": [20.0, 30.0]},
                                 "vehicle.k": {"points": [1e5]}}}, "study", "one length"),
    ({"responses": ["daf"]}, "study.responses[0]", "allowed"),
    ({"solver": "cosim", "backend": "nope"}, "study.backend", "unknown FMU backend"),
    ({"unknown": 1}, "study.unknown", "unknown key"),
    ({"retries": -1}, "study.retries", "must be >= 0"),
])
def test_bad_study_setting_is_one_line_naming_the_key(tmp_path, capsys, study, key, words):
    err = _cli_error(tmp_path, capsys, _data(**study))
    assert f": {key}: " in err and words in err, err


def test_a_study_needs_a_bridge_a_load_and_no_end_time(tmp_path, capsys):
    d = _data()
    del d["bridge"]
    d["time"] = {"t_end": 1.0}
    d["study"]["axes"] = {"vehicle.speed": {"points": [10.0]}}
    assert ": bridge: " in _cli_error(tmp_path, capsys, d)
    d = _data()
    d["options"]["gravity"] = False
    assert ": options.gravity: " in _cli_error(tmp_path, capsys, d)
    d = _data()
    d["time"] = {"t_end": 1.0}
    assert ": time.t_end: " in _cli_error(tmp_path, capsys, d)
    d = _data()
    del d["study"]
    assert ": study: " in _cli_error(tmp_path, capsys, d)
    with pytest.raises(ConfigError, match="study.axes.vehicle.kk"):
        _spec(_data(axes={"vehicle.kk": {"points": [1.0]}}))


def test_bad_options_and_an_unreachable_scheduler(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(FAST_STUDY)
    for opts, key in ((["--workers", "0"], "--workers"), (["--batch-size", "0"],
                                                           "--batch-size")):
        assert main(["study", str(p), *opts]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and key in err
    t0 = time.monotonic()
    addr = f"tcp://127.0.0.1:{free_port()}"  # nothing listens there
    err = _cli_error(tmp_path, capsys, yaml.safe_load(FAST_STUDY), "--scheduler", addr)
    assert time.monotonic() - t0 < 10.0
    assert "cannot reach the Dask scheduler" in err and addr in err
    assert not (tmp_path / "o" / "study.parquet").exists()
