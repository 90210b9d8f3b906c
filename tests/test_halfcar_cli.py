"""`vbfmu modal` and `vbfmu derive` end to end through vbfmu.cli.main, and bad input."""

import csv
import json

import numpy as np
import pytest

from models.halfcar_5dof import SEED as SEED_PARAMS
from vbfmu.cli import main
from vbfmu.vehicles import build_vehicle

SEED = "experiments/halfcar_seed.yaml"
GRID = "  speed: {start: 1.0, stop: 1200.0, num: 4000, scale: log}"


def _variant(tmp_path, old, new, name="exp.yaml"):
    text = open(SEED).read()
    assert old in text, old
    p = tmp_path / name
    p.write_text(text.replace(old, new))
    return p


def test_modal_writes_summary_csv_plots_and_report(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["modal", SEED, "--out", str(out)]) == 0
    report = capsys.readouterr().out
    assert "proportionally damped: no" in report and "damped modes" in report

    s = json.loads((out / "summary.json").read_text())
    for key in ("M", "C", "K", "proportionally_damped", "undamped", "damped"):
        assert key in s
    for key in ("omega_rad_s", "modes_unit", "orthogonality_M", "orthogonality_K"):
        assert key in s["undamped"]
    for key in ("eigenvalues_re", "eigenvalues_im", "natural_frequency_rad_s", "damping_ratio"):
        assert len(s["damped"][key]) == 10
    M, C, K = build_vehicle("halfcar_5dof", **SEED_PARAMS).rigid_ground_matrices()
    np.testing.assert_array_equal(np.array(s["K"]), K)
    np.testing.assert_array_equal(np.array(s["C"]), C)
    np.testing.assert_array_equal(np.array(s["M"]), M)
    assert s["proportionally_damped"] is False
    w = np.array(s["undamped"]["omega_rad_s"])
    assert np.all(np.diff(w) > 0)
    modes = np.array(s["undamped"]["modes_unit"])
    assert modes.shape == (5, 5)
    np.testing.assert_allclose(np.linalg.norm(modes, axis=1), 1.0, rtol=1e-12)
    for mode, wi in zip(modes, w, strict=True):  # each listed mode goes with its frequency
        np.testing.assert_allclose(K @ mode, wi**2 * M @ mode, rtol=0,
                                   atol=1e-9 * np.abs(K).max())

    with open(out / "frf.csv") as fh:
        rows = list(csv.reader(fh))
    dofs = ["xe", "x1", "x2", "xb", "theta_b"]
    assert rows[0] == ["omega_rad_s", "speed_m_s"] + [f"{d}_{q}" for d in dofs
                                                      for q in ("amplitude", "phase_rad")]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (4000, 12)
    np.testing.assert_allclose(data[:, 1], np.geomspace(1.0, 1200.0, 4000), rtol=1e-11)
    np.testing.assert_allclose(data[:, 0], data[:, 1] / 10.0, rtol=1e-11)  # omega = v / Lr
    assert np.all(np.abs(data[:, 3::2]) <= np.pi)
    for png in ("engine_amplitude.png", "engine_phase.png", "frf_amplitude.png",
                "frf_phase.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_modal_accepts_an_omega_grid_given_directly(tmp_path, capsys):
    p = _variant(tmp_path, GRID, "  omega: {points: [1.0, 10.0, 100.0]}")
    assert main(["modal", str(p), "--out", str(tmp_path / "o"), "--quiet", "--no-plots",
                 "--method", "direct"]) == 0
    assert capsys.readouterr().out == ""
    assert sorted(f.name for f in (tmp_path / "o").iterdir()) == ["frf.csv", "summary.json"]
    data = np.loadtxt(tmp_path / "o" / "frf.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, :2], [[1.0, 10.0], [10.0, 100.0], [100.0, 1000.0]])


def test_derive_prints_symbolic_matrices(capsys):
    assert main(["derive", "halfcar"]) == 0
    text = capsys.readouterr().out
    assert "M =" in text and "K =" in text and "c*y_1' + k*y_1" in text
    assert main(["derive", "halfcar", "--latex"]) == 0
    tex = capsys.readouterr().out
    assert "\\begin{matrix}" in tex and "k_{1} l_{2}" in tex


BAD = [
    # (old, new, key, words)
    ("  m: 75.0 ", "  m: 75.0\n  mass: 75.0 ", "vehicle.mass", "unknown key"),
    ("frequency_response:", "frequency_respons:", "frequency_respons", "unknown key"),
    ("  Mb: 1650.0", "  # Mb removed", "vehicle.Mb", "required value missing"),
    ("  Ib: 2330.0", "  Ib: heavy", "vehicle.Ib", "number"),
    ("  me: 200.0", "  me: 0.0", "vehicle.me", "> 0"),
    ("  m: 75.0 ", "  m: -75.0 ", "vehicle.m", "> 0"),
    ("  k2: 1.3e+5", "  k2: -1.3e+5", "vehicle.k2", ">= 0"),
    ("  c1: 2.73e+3", "  c1: -1.0", "vehicle.c1", ">= 0"),
    ("  Lr: 10.0", "  Lr: 0.0", "road.Lr", "> 0"),
    ("  Lr: 10.0", "  Lr: -10.0", "road.Lr", "> 0"),
    ("  y0: 0.08", "  y0: -0.08", "road.y0", ">= 0"),
    ("  Lr: 10.0", "  Lr: 10.0\n  wavelength: 62.8", "road", "at most one"),
    ("num: 4000", "num: 0", "frequency_response.speed.num", ">= 1"),
    (GRID, "  omega: {points: []}", "frequency_response.omega.points", "at least 1"),
    (GRID, "  omega: {points: [1.0, -2.0]}", "frequency_response.omega.points[1]", "> 0"),
    (GRID, "  omega: {points: [2.0, 1.0]}", "frequency_response.omega", "increasing"),
    ("stop: 1200.0", "stop: 0.5", "frequency_response.speed", "stop must be >= start"),
    (GRID, "", "frequency_response", "exactly one"),
    ("  axes: log", "  axes: loglog", "frequency_response.axes", "allowed"),
]


@pytest.mark.parametrize("old,new,key,words", BAD, ids=[b[2] + ":" + b[3] for b in BAD])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, old, new, key, words):
    p = _variant(tmp_path, old, new)
    assert main(["modal", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"vbfmu: error: {p}: {key}: "), err
    assert words in err
    assert not (tmp_path / "o").exists()  # validated before any work


def test_modal_needs_a_frequency_response_and_a_sine_road(tmp_path, capsys):
    text = open(SEED).read()
    head, _ = text.split("frequency_response:")
    p = tmp_path / "nofr.yaml"
    p.write_text(head)
    assert main(["modal", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vbfmu: error: {p}: frequency_response: ") and err.count("\n") == 1
    road = "road:\n  profile: sine    # r(x) = y0 sin(x / Lr): front y0 sin(wt), rear " \
           "delayed by (l1 + l2) / v\n  y0: 0.08         # m\n  Lr: 10.0         # m, so " \
           "omega = v / Lr\n"
    assert road in text
    p = tmp_path / "flat.yaml"
    p.write_text(text.replace(road, "road:\n  profile: flat\n"))
    assert main(["modal", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vbfmu: error: {p}: road: ") and "sine" in err
    assert main(["modal", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert main(["modal", SEED, "--out", str(blocker), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vbfmu: error: {blocker}: --out: ") and err.count("\n") == 1
