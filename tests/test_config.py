"""The experiment loader: every kind of bad input is one ConfigError naming file and key."""

import textwrap

import pytest
from config_helpers import assert_config_error

from vbfmu.config import load_experiment
from vbfmu.errors import ConfigError

SEED = "experiments/seed_bridge.yaml"


def _write(tmp_path, text):
    p = tmp_path / "exp.yaml"
    p.write_text(textwrap.dedent(text))
    return p


def _seed_with(tmp_path, old, new):
    text = open(SEED).read()
    assert old in text
    return _write(tmp_path, text.replace(old, new))


def test_seed_loads():
    exp = load_experiment(SEED)
    assert exp.name == "seed_bridge"
    assert exp.vehicle.type == "rigid_2dof"
    assert exp.bridge.n_modes == 3


@pytest.mark.parametrize(
    "old,new,key,words",
    [
        ("  m: 2500.0", "  m: -2500.0", "vehicle.m", "> 0"),
        ("  c1: 3600.0", "  c1: -1.0", "vehicle.c1", ">= 0"),
        ("  m: 2500.0", "  m: heavy", "vehicle.m", "number"),
        ("  m: 2500.0", "  mass: 2500.0", "vehicle.m", "missing"),
        ("  n_modes: 3", "  n_modes: 0", "bridge.n_modes", ">= 1"),
        ("  support: clamped-clamped", "  support: pinned", "bridge.support", "allowed"),
        ("  basis: cosine", "  basis: chebyshev", "bridge.basis", "allowed"),
        ("  L: 400.0", "  L: 4.0", "vehicle", "span"),
        ("  type: rigid_2dof", "  type: bicycle", "vehicle", "unknown type"),
        ("{y1: 0.02,", "{z9: 0.02,", "vehicle.initial.z9", "allowed"),
        ("options:", "optoins:", "optoins", "unknown key"),
    ],
)
def test_bad_input_names_file_and_key(tmp_path, old, new, key, words):
    assert_config_error(_seed_with(tmp_path, old, new), key, words)


def test_malformed_yaml_and_missing_file(tmp_path):
    p = _write(tmp_path, "vehicle: [unclosed\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_experiment(p)
    with pytest.raises(ConfigError, match="not found"):
        load_experiment(tmp_path / "nope.yaml")
