"""Deterministic road profiles: step, ramp, measured (CSV) data; slopes consistent with
elevations; bad profile input as one-line errors naming the key."""

import textwrap

import numpy as np
import pytest
from config_helpers import assert_config_error

from vbfmu.config import load_experiment
from vbfmu.errors import ConfigError
from vbfmu.physics.road import (
    FlatRoad,
    ISO8608Road,
    RampRoad,
    SineRoad,
    StepRoad,
    TabulatedRoad,
)

PROFILES = [
    SineRoad(0.08, 10.0),
    StepRoad(0.05, 2.0, 0.4),
    RampRoad(0.3, 6.0, 1.0),
    TabulatedRoad([0.0, 0.7, 1.5, 3.0, 3.2, 5.0], [0.0, 0.01, -0.02, 0.015, 0.0, 0.03]),
    ISO8608Road("D", seed=3, length=50.0, n_max=2.0),
]


@pytest.mark.parametrize("road", PROFILES, ids=lambda r: type(r).__name__)
def test_slope_is_the_derivative_of_the_elevation(road):
    x = np.linspace(-3.0, 60.0, 4001)
    x = x[np.all(np.abs(x[:, None] - road.breakpoints()[None, :]) > 1e-3, axis=1)]
    h = 1e-6
    fd = (road.elevation(x + h) - road.elevation(x - h)) / (2 * h)
    scale = max(np.max(np.abs(road.slope(x))), 1e-12)
    assert np.max(np.abs(fd - road.slope(x))) < 1e-5 * scale
    cubic = getattr(road, "_cubic", None)  # piecewise cubics: r'' jumps at the nodes
    if cubic is not None:
        xp = x if not isinstance(road, ISO8608Road) else np.mod(x, road.length)
        x = x[np.min(np.abs(xp[:, None] - cubic.xn[None, :]), axis=1) > 1e-4]
    fd2 = (road.slope(x + h) - road.slope(x - h)) / (2 * h)
    scale2 = max(np.max(np.abs(road.curvature(x))), 1e-12)
    assert np.max(np.abs(fd2 - road.curvature(x))) < 1e-4 * scale2
    r, rd = road.motion(x, 12.5)
    assert np.allclose(r, road.elevation(x)) and np.allclose(rd, 12.5 * road.slope(x))


def test_flat_road_is_zero():
    x = np.linspace(-5, 5, 11)
    assert not np.any(FlatRoad().elevation(x)) and not np.any(FlatRoad().slope(x))


def test_ideal_step():
    s = StepRoad(0.05, x0=2.0)
    assert np.array_equal(s.elevation([1.999, 2.0, 7.0]), [0.0, 0.05, 0.05])
    assert not np.any(s.slope(np.linspace(0, 4, 9)))
    assert np.array_equal(s.breakpoints(), [2.0])


def test_smooth_step_half_cosine():
    h, x0, ell = -0.04, 1.0, 0.5
    s = StepRoad(h, x0, ell)
    assert s.elevation(x0 - 1) == 0.0 and s.elevation(x0 + ell + 1) == pytest.approx(h)
    assert s.elevation(x0 + ell / 2) == pytest.approx(h / 2)
    # steepest at the middle: h pi / (2 length)
    assert s.slope(x0 + ell / 2) == pytest.approx(h * np.pi / (2 * ell))
    assert s.slope(x0) == 0.0 and s.slope(x0 + ell) == pytest.approx(0.0, abs=1e-15)
    assert s.breakpoints().size == 0
    with pytest.raises(ValueError, match="length"):
        StepRoad(0.1, 0.0, -1.0)


def test_ramp():
    r = RampRoad(0.3, 6.0, x0=1.0)
    assert np.allclose(r.elevation([0.0, 1.0, 4.0, 7.0, 10.0]), [0, 0, 0.15, 0.3, 0.3])
    assert np.allclose(r.slope([0.5, 2.0, 6.9, 7.5]), [0, 0.05, 0.05, 0])
    assert np.array_equal(r.breakpoints(), [1.0, 7.0])
    with pytest.raises(ValueError, match="length"):
        RampRoad(0.3, 0.0)


def test_tabulated_profile_reproduces_a_parabola_exactly():
    # node slopes are the exact derivatives of the parabola through three neighbours, so
    # the C1 cubic Hermite interpolant of a quadratic is the quadratic itself
    x = np.array([0.0, 0.3, 1.1, 1.5, 2.9, 3.0, 4.4])
    f = lambda x: 3 * x**2 - 2 * x + 0.5
    road = TabulatedRoad(x, f(x), offset=10.0)
    xs = np.linspace(10.0, 14.4, 301)
    assert np.allclose(road.elevation(xs), f(xs - 10), atol=1e-12)
    assert np.allclose(road.slope(xs), 6 * (xs - 10) - 2, atol=1e-11)
    # held constant outside the data
    assert road.elevation(5.0) == pytest.approx(f(0.0))
    assert road.elevation(20.0) == pytest.approx(f(4.4))
    assert road.slope(20.0) == 0.0
    assert np.array_equal(road.breakpoints(), [10.0, 14.4])


@pytest.mark.parametrize("x,r,words", [
    ([0.0, 1.0, 1.0, 2.0], [0, 0, 0, 0], "strictly increasing"),
    ([0.0, 2.0, 1.0], [0, 0, 0], "strictly increasing"),
    ([0.0, 1.0], [0.0], "same length"),
    ([0.0], [0.0], "at least 2"),
    ([0.0, np.nan], [0.0, 0.0], "finite"),
])
def test_tabulated_profile_rejects_bad_data(x, r, words):
    with pytest.raises(ValueError, match=words):
        TabulatedRoad(x, r)


# --- experiment files -----------------------------------------------------------------

BASE = """\
vehicle:
  type: quarter_car
  ms: 250.0
  mu: 35.0
  ks: 16000.0
  cs: 1000.0
  kt: 160000.0
  speed: 10.0
time:
  t_end: 2.0
road:
"""


def _exp(tmp_path, road: str):
    p = tmp_path / "exp.yaml"
    p.write_text(BASE + textwrap.indent(road, "  "))
    return p


def test_csv_profile_relative_to_the_experiment(tmp_path):
    (tmp_path / "prof.csv").write_text("# measured\nx,z,r\n0,9,0.0\n1,9,0.01\n2.5,9,-0.02\n"
                                       "4,9,0.0\n")
    exp = load_experiment(_exp(tmp_path, "profile: csv\nfile: prof.csv\nr_scale: 0.5\n"))
    road = exp.road.build()
    assert isinstance(road, TabulatedRoad)
    assert np.allclose(road.elevation([0, 1, 2.5, 4]), [0, 0.005, -0.01, 0])


@pytest.mark.parametrize("csv,road,key,words", [
    ("x,r\n0,0\n2,0\n1,0\n", "profile: csv\nfile: prof.csv\n", "road.file",
     "strictly increasing"),
    ("x,height\n0,0\n1,0\n", "profile: csv\nfile: prof.csv\n", "road.file", "no column 'r'"),
    ("x,r\n0,0\n1,abc\n", "profile: csv\nfile: prof.csv\n", "road.file", "line 3"),
    (None, "profile: csv\nfile: missing.csv\n", "road.file", "cannot read"),
    (None, "profile: iso8608\nclass: J\n", "road.class", "allowed"),
    (None, "profile: iso8608\nclass: C\nn_min: 0.5\nn_max: 0.1\n", "road", "n_min"),
    (None, "profile: iso8608\nclass: C\nlength: 10.0\nn_min: 0.01\nn_max: 0.05\n", "road",
     "no harmonic"),
    (None, "profile: ramp\nheight: 0.1\nlength: 0.0\n", "road.length", "> 0"),
    (None, "profile: step\nheight: 0.1\nlength: -1.0\n", "road.length", ">= 0"),
    (None, "profile: bumpy\n", "road", "unknown type"),
])
def test_bad_road_input_is_one_line_naming_the_key(tmp_path, csv, road, key, words):
    if csv is not None:
        (tmp_path / "prof.csv").write_text(csv)
    assert_config_error(_exp(tmp_path, road), key, words)


def test_road_profiles_from_yaml(tmp_path):
    for road, cls in [("profile: step\nheight: 0.05\nx0: 3.0\n", StepRoad),
                      ("profile: ramp\nheight: 0.05\nlength: 3.0\n", RampRoad),
                      ("profile: sine\ny0: 0.01\nwavelength: 6.0\n", SineRoad),
                      ("profile: iso8608\nclass: b\n", None),
                      ("profile: iso8608\nclass: B\nseed: 4\nlength: 200.0\n", ISO8608Road)]:
        p = _exp(tmp_path, road)
        if cls is None:  # classes are upper case letters only
            with pytest.raises(ConfigError):
                load_experiment(p)
            continue
        assert isinstance(load_experiment(p).road.build(), cls)


def test_scenario_events_at_road_breakpoints(tmp_path):
    from vbfmu.scenario import build_scenario

    p = _exp(tmp_path, "profile: ramp\nheight: 0.05\nlength: 3.0\nx0: 5.0\n")
    sc = build_scenario(load_experiment(p))
    # the wheel (x0 = 0, 10 m/s) reaches the ramp's ends at 0.5 s and 0.8 s
    assert np.allclose(sc.events, [0.5, 0.8])


@pytest.mark.parametrize("road", PROFILES + [FlatRoad()], ids=lambda r: type(r).__name__)
def test_spec_round_trip_rebuilds_the_same_profile(road):
    import json

    from vbfmu.physics.road import road_from_spec

    again = road_from_spec(json.loads(json.dumps(road.spec())))
    x = np.linspace(-10.0, 80.0, 2001)
    assert type(again) is type(road)
    assert np.array_equal(again.elevation(x), road.elevation(x))
    assert np.array_equal(again.slope(x), road.slope(x))
    with pytest.raises(ValueError, match="unknown road profile"):
        road_from_spec({"profile": "bumpy"})


@pytest.mark.parametrize("csv,road,words", [
    ("x,r\n0,0\n2,0\n1,0\n", "profile: csv\nfile: prof.csv\n", "strictly increasing"),
    ("x,z\n0,0\n1,0\n", "profile: csv\nfile: prof.csv\n", "no column 'r'"),
    (None, "profile: iso8608\nclass: K\n", "road.class"),
])
def test_cli_exits_2_with_one_line_on_bad_road_input(tmp_path, capsys, csv, road, words):
    from vbfmu.cli import main

    if csv is not None:
        (tmp_path / "prof.csv").write_text(csv)
    p = _exp(tmp_path, road)
    assert main(["run", str(p), "--solver", "monolithic", "--out", str(tmp_path / "o"),
                 "--quiet", "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("vbfmu: error: ") and words in err
    assert not (tmp_path / "o").exists()
