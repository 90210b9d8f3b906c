"""Property-based tests of the experiment schema (hypothesis): random valid experiments
run or are refused with one line; random mutations of a valid file and random bytes never
give a traceback (only a ConfigError, exit 2). A 10^4-input fuzz run of the loader is
``tools/fuzz_loader.py`` (by hand)."""

from __future__ import annotations

import string

import yaml
from cli_harness import SEED_TEXT, one_line, run_inproc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vbfmu.config.loader import parse_yaml, validate_experiment
from vbfmu.errors import ConfigError
from vbfmu.scenario import build_scenario


def SETTINGS(n):
    return settings(deadline=None, derandomize=True, max_examples=n, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def _pos(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _log(lo, hi):
    return st.integers(int(lo), int(hi)).map(lambda e: 10.0 ** e) | _pos(10.0 ** lo, 10.0 ** hi)


VEHICLES = st.one_of(
    st.fixed_dictionaries({"type": st.just("rigid_2dof"), "m": _log(0, 5), "I": _log(0, 4),
                           "a": _pos(0.5, 8), "k1": _log(3, 8), "k2": _log(3, 8),
                           "c1": _pos(0, 1e4), "c2": _pos(0, 1e4)}),
    st.fixed_dictionaries({"type": st.just("sprung_mass"), "m": _log(0, 5), "k": _log(3, 8),
                           "c": _pos(0, 1e4)}),
    st.fixed_dictionaries({"type": st.just("quarter_car"), "ms": _log(1, 3),
                           "mu": _log(0, 2), "ks": _log(3, 6), "cs": _pos(0, 5e3),
                           "kt": _log(4, 7), "ct": _pos(0, 100)}),
    st.fixed_dictionaries({"type": st.just("moving_force"),
                           "forces": st.lists(_pos(-1e6, 1e6), min_size=1, max_size=3)}),
)
BRIDGES = st.one_of(
    st.none(),
    st.fixed_dictionaries({
        "L": _pos(10, 500), "rho": _log(1, 4), "EI": _log(6, 12),
        "n_modes": st.integers(1, 6), "damping_ratio": _pos(0, 0.2)}).flatmap(
        lambda b: st.sampled_from([("clamped-clamped", "cosine"), ("clamped-clamped", "eigen"),
                                   ("simply-supported", "sine")]).map(
            lambda sb: {**b, "support": sb[0], "basis": sb[1]})),
)


@st.composite
def experiments(draw):
    veh = dict(draw(VEHICLES))
    veh["speed"] = draw(_pos(0.5, 60))
    if veh["type"] == "moving_force":
        veh["offsets"] = [float(i) for i in range(len(veh["forces"]))]
    bridge = draw(BRIDGES)
    exp = {"name": "prop", "vehicle": veh,
           "time": {"t_end": draw(_pos(0.02, 0.3)), "output_dt": draw(_pos(0.002, 0.05))},
           "options": {"gravity": draw(st.booleans())}, "solver": "monolithic",
           "monolithic": {"method": draw(st.sampled_from(["DOP853", "LSODA", "Radau"])),
                          "rtol": 1e-6, "atol": 1e-9}}
    if bridge is not None:
        exp["bridge"] = bridge
    else:
        exp["road"] = {"profile": "sine", "y0": draw(_pos(0, 0.05)), "Lr": draw(_pos(1, 20))}
    return exp


@SETTINGS(25)
@given(experiments())
def test_random_valid_experiments_run_or_are_refused_with_one_line(tmp_path_factory, exp):
    w = tmp_path_factory.mktemp("prop")
    p = w / "exp.yaml"
    p.write_text(yaml.safe_dump(exp))
    # a run estimated longer than ~2 s is refused, with its estimate (keeps the test short)
    o = run_inproc(["run", p, "--quiet", "--no-plots", "--out", w / "o"], w,
                   env={"VBFMU_MAX_HOURS": "0.0005"})
    assert o.rc in (0, 1, 2), o.err
    assert o.tmp_left == []
    if o.rc == 0:
        assert o.err == "" and (w / "o" / "summary.json").is_file()
    else:
        one_line(o.err, "vbfmu: ")
        if o.rc == 2:
            assert not (w / "o").exists()
        else:
            assert "# status:" in (w / "o" / "results.csv").read_text().split("\n", 1)[0]


# -- mutations of a valid file -------------------------------------------------------------
TOKENS = ["true", "false", '"2500"', "-1", "0", "1e400", "-1e400", ".nan", ".inf", "[1, 2]",
          "{a: 1}", "", "~", "null", "1e-320", "5e5", "abc", "'", "[", "&a 1", "*a",
          "!!binary aGk=", "2024-01-01", "0x10", "1_000", "1:30", "- x", "|", ">",
          "\t", "\x00", "é", "100000000000000000000000000000000000000"]


@st.composite
def mutated(draw):
    lines = SEED_TEXT.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["value", "delete", "duplicate", "indent", "key",
                                     "garbage", "swap"]))
        line = lines[i]
        if kind == "value" and ":" in line:
            key = line.split(":", 1)[0]
            lines[i] = f"{key}: {draw(st.sampled_from(TOKENS))}"
        elif kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, line)
        elif kind == "indent":
            lines[i] = draw(st.sampled_from(["", " ", "    ", "\t"])) + line.lstrip()
        elif kind == "key" and ":" in line:
            lines[i] = draw(st.text(string.ascii_letters + "._", min_size=1, max_size=8)) \
                + ":" + line.split(":", 1)[1]
        elif kind == "garbage":
            lines[i] = line[:draw(st.integers(0, len(line)))] + draw(st.text(max_size=6))
        elif kind == "swap" and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        if not lines:
            break
    return "\n".join(lines) + "\n"


def _load_and_build(text: str):
    """Parse, validate and build the scenario: returns it, or raises ConfigError only."""
    data = parse_yaml(text, "m.yaml")
    exp = validate_experiment(data if data is not None else {}, "m.yaml")
    return build_scenario(exp)


@SETTINGS(300)
@given(mutated())
def test_mutated_yaml_is_a_scenario_or_one_config_error(text):
    try:
        _load_and_build(text)
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("m.yaml")


@SETTINGS(15)
@given(mutated())
def test_mutated_yaml_through_the_cli_is_never_a_traceback(tmp_path_factory, text):
    w = tmp_path_factory.mktemp("mut")
    p = w / "m.yaml"
    p.write_text(text.replace("time:\n", "time:\n  t_end: 0.05\n", 1), errors="replace")
    o = run_inproc(["run", p, "--solver", "monolithic", "--quiet", "--no-plots",
                    "--out", w / "o"], w, env={"VBFMU_MAX_HOURS": "0.0005"})
    assert o.rc in (0, 1, 2) and "Traceback" not in o.err and o.tmp_left == []
    if o.rc:
        one_line(o.err, "vbfmu: ")


@SETTINGS(300)
@given(st.one_of(st.binary(max_size=300).map(lambda b: b.decode("utf-8", "replace")),
                 st.text(max_size=300),
                 st.text(string.printable, max_size=300)))
def test_random_text_is_a_scenario_or_one_config_error(text):
    try:
        _load_and_build(text)
    except ConfigError as exc:
        assert "\n" not in str(exc)
