"""Speed sweeps and dynamic amplification (vbfmu.analysis.sweep, ``vbfmu sweep``).

Independent truth: Frýba's closed-form series for a constant force crossing a simply
supported undamped beam (evaluated here, not by the package), the closed-form static
deflections P L^3 / (48 EI), P L^3 / (192 EI) and the two-load influence line, the exact
beam frequencies, the slow-speed limit DAF -> 1, the soft-suspension limit (a vehicle on a
very soft spring loads the bridge like a constant force), and a finite-difference
derivative for the vehicle accelerations.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from vbfmu.analysis.sweep import (
    critical_speeds,
    peak_abs,
    static_reference,
    sweep_experiment,
    vehicle_accelerations,
)
from vbfmu.cli import main
from vbfmu.config.loader import validate_experiment
from vbfmu.errors import ConfigError
from vbfmu.physics.bridge import Bridge, BridgeParams

# a simply supported test beam: f1 = pi / (2 L^2) sqrt(EI / rho) = 3.93 Hz
L, RHO, EI, P = 20.0, 1000.0, 1.0e9, 1.0e5
F1 = math.pi / (2.0 * L**2) * math.sqrt(EI / RHO)
V_CR = 2.0 * F1 * L  # alpha = v / V_CR


def _exp(vehicle, alphas, n=5, support="simply-supported", basis="sine", gravity=True,
         **sweep):
    d = {"vehicle": {"speed": 10.0, **vehicle},
         "bridge": {"L": L, "rho": RHO, "EI": EI, "n_modes": n, "support": support,
                    "basis": basis},
         "options": {"gravity": gravity},
         "sweep": {"rtol": 1e-7, "speeds": {"points": [a * V_CR for a in alphas]}, **sweep}}
    return validate_experiment(d, "test_sweep.yaml")


FORCE = {"type": "moving_force", "forces": [P], "offsets": [0.0]}


def fryba_series(alpha, where="mid", terms=101, nt=20001):
    """Frýba's moving-force solution on 0 <= t <= L / v, as max |w| / (P L^3 / 48 EI).

    w(x, t) = w0 sum_j [sin(j w t) - (alpha / j) sin(w_j t)] sin(j pi x / L)
              / (j^2 (j^2 - alpha^2)),   w0 = 2 P L^3 / (pi^4 EI),  w = pi v / L,
    with w t = pi tau, w_j t = j^2 pi tau / alpha (tau = v t / L), and the resonant term
    j = alpha taken by its limit. ``where``: "mid" (x = L/2) or "load" (x = v t).
    """
    tau = np.linspace(0.0, 1.0, nt)
    w = np.zeros(nt)
    for j in range(1, terms + 1):
        shape = math.sin(j * math.pi / 2) if where == "mid" else np.sin(j * math.pi * tau)
        if abs(j - alpha) < 1e-12:
            wjt = j * j * math.pi * tau / alpha
            term = (np.sin(wjt) / j - j * (math.pi * tau / alpha) * np.cos(wjt)) / (2 * j**3)
        else:
            term = ((np.sin(j * math.pi * tau) - alpha / j * np.sin(j * j * math.pi * tau / alpha))
                    / (j**2 * (j**2 - alpha**2)))
        w += shape * term
    w0 = 2.0 * P * L**3 / (math.pi**4 * EI)
    return float(np.max(np.abs(w0 * w))) / (P * L**3 / (48.0 * EI))


# -- dynamic amplification vs the closed form --------------------------------------------


@pytest.fixture(scope="module")
def fryba_sweep():
    alphas = (0.1, 0.25, 0.5, 1.0)
    return alphas, sweep_experiment(_exp(FORCE, alphas, gravity=False))


def test_alpha_column_is_v_over_2_f1_L(fryba_sweep):
    alphas, res = fryba_sweep
    assert np.allclose(res.column("alpha"), alphas, rtol=1e-12)


@pytest.mark.parametrize("i", range(4))
def test_midspan_daf_matches_fryba_series(fryba_sweep, i):
    alphas, res = fryba_sweep
    assert res.rows[i]["status"] == "success"
    exact = fryba_series(alphas[i], "mid")
    assert res.rows[i]["DAF_w_mid"] == pytest.approx(exact, rel=5e-3)


@pytest.mark.parametrize("i", range(4))
def test_daf_under_the_load_matches_fryba_series(fryba_sweep, i):
    alphas, res = fryba_sweep
    exact = fryba_series(alphas[i], "load")
    assert res.rows[i]["DAF_w_contact"] == pytest.approx(exact, rel=5e-3)


def test_contact_force_ratios_are_the_extremes_of_the_force_over_its_load(monkeypatch):
    """DAF_F and Fmin_ratio from a contact force known in closed form: the solver is
    replaced by F(t) = P (1 + 0.3 sin(2 pi t / T)), whose extremes 1.3 P and 0.7 P fall
    between samples (the maximum is refined by the parabola, the minimum is a sample)."""
    import vbfmu.monolithic as mono
    from vbfmu.results import SimulationResult

    def known_force(sc, **kw):
        t = sc.t_out
        T = (sc.t_end - sc.t_start) / 2.3
        F = P * (1.0 + 0.3 * np.sin(2 * np.pi * (t - sc.t_start) / T))
        chans = {f"contact.{c.name}.F": F for c in sc.vehicle.contacts}
        return SimulationResult(t, chans, "monolithic", scenario=sc)

    monkeypatch.setattr(mono, "solve_monolithic", known_force)
    res = sweep_experiment(_exp(FORCE, [0.5], gravity=False, responses=["contact_force"]))
    row = res.rows[0]
    assert row["F_p1_static_N"] == P
    assert row["DAF_F_p1"] == pytest.approx(1.3, abs=1e-5)
    assert row["Fmin_ratio_p1"] == pytest.approx(0.7, abs=2e-3)
    assert row["Fmin_ratio_p1"] >= 0.7


def test_soft_suspension_loads_like_a_moving_force():
    # f_vehicle = f1 / 30: the sprung mass barely follows the deck, its tire force stays
    # within k max|w| / (m g) ~ 0.2 % of the weight, so the beam sees Frýba's constant force
    m = 1000.0
    veh = {"type": "sprung_mass", "m": m, "k": m * (2 * math.pi * F1 / 30) ** 2, "c": 0.0}
    res = sweep_experiment(_exp(veh, [0.5]))
    row = res.rows[0]
    assert row["status"] == "success"
    assert row["F_wheel_static_N"] == pytest.approx(m * 9.80665, rel=1e-12)
    assert row["DAF_w_mid"] == pytest.approx(fryba_series(0.5, "mid"), rel=5e-3)
    assert abs(row["DAF_F_wheel"] - 1.0) < 5e-3


def test_slow_speed_limit_daf_tends_to_one():
    # Frýba's series: the free-vibration part is of relative size ~ alpha, so
    # |DAF - 1| <= ~alpha (1 + alpha) as alpha -> 0; the same holds for a stiff vehicle
    # (its tire force changes by O(v) at the span entry)
    m = 1000.0
    stiff = {"type": "sprung_mass", "m": m, "k": m * (2 * math.pi * 5.0) ** 2, "c": 0.0}
    for veh, gravity in ((FORCE, False), (stiff, True)):
        res = sweep_experiment(_exp(veh, [0.01, 0.02], n=1, gravity=gravity))
        d = np.abs(res.column("DAF_w_mid") - 1.0)
        assert d[0] <= 1.5 * 0.01 and d[1] <= 1.5 * 0.02
        assert d[0] < d[1]
        name = "p1" if veh is FORCE else "wheel"
        assert np.all(np.abs(res.column(f"DAF_F_{name}") - 1.0) <= 1.5 * np.array([0.01, 0.02]))


# -- static reference vs closed forms ---------------------------------------------------


def _bridge(support, basis, n):
    return Bridge(BridgeParams(L=L, rho=RHO, EI=EI, n=n, support=support, basis=basis))


@pytest.mark.parametrize("support,basis,n,coef", [
    ("simply-supported", "sine", 101, 48.0),
    ("clamped-clamped", "eigen", 101, 192.0),
    ("clamped-clamped", "cosine", 101, 192.0),
])
def test_static_midspan_deflection_of_a_crossing_load(support, basis, n, coef):
    st = static_reference(_bridge(support, basis, n), [0.0], [P], 0.0, L)
    exact = P * L**3 / (coef * EI)
    assert st.w_mid_max == pytest.approx(exact, rel=2e-6)
    assert st.w_mid_travel == pytest.approx(L / 2, abs=1e-6 * L)
    assert st.w_contact_max == pytest.approx(exact, rel=2e-6)


def test_static_two_loads_follow_the_influence_line():
    # mid-span influence line of a simply supported beam: w(xi) = xi (3 L^2 - 4 xi^2)/(48 EI)
    # for a unit load at xi <= L/2; two equal loads d apart are worst placed symmetrically
    d = 4.0
    st = static_reference(_bridge("simply-supported", "sine", 101), [0.0, d], [P, P],
                          -d, L)
    xi = (L - d) / 2
    exact = 2 * P * xi * (3 * L**2 - 4 * xi**2) / (48 * EI)
    assert st.w_mid_max == pytest.approx(exact, rel=2e-6)
    assert st.w_mid_travel == pytest.approx(xi, abs=1e-6 * L)


# -- critical speeds, peaks, accelerations ------------------------------------------------


def test_critical_speeds_simply_supported_and_clamped():
    exp = _exp(FORCE, [1.0], gravity=False)
    cs = critical_speeds(exp.bridge, 4)
    assert [c["alpha"] for c in cs] == pytest.approx([1.0, 2.0, 3.0, 4.0], rel=1e-12)
    assert cs[0]["v_m_s"] == pytest.approx(V_CR, rel=1e-12)
    cc = _exp(FORCE, [1.0], support="clamped-clamped", basis="eigen", gravity=False)
    f1 = 4.730040744862704**2 / (2 * math.pi * L**2) * math.sqrt(EI / RHO)
    assert critical_speeds(cc.bridge, 1)[0]["v_m_s"] == pytest.approx(2 * f1 * L, rel=1e-12)


def test_peak_refinement_recovers_the_amplitude_of_a_coarse_sine():
    t = np.linspace(0.0, 1.0, 21)  # 20 samples per period
    y = -3.0 * np.sin(2 * math.pi * t + 0.05 * math.pi)  # peak between samples
    assert abs(np.max(np.abs(y)) - 3.0) > 1e-2  # the bare samples miss the peak
    assert peak_abs(t, y) == pytest.approx(3.0, rel=5e-4)  # error O(h^4)


def test_vehicle_accelerations_are_the_derivative_of_the_velocities():
    from vbfmu.analysis.sweep import _speed_experiment
    from vbfmu.monolithic import solve_monolithic
    from vbfmu.scenario import build_scenario

    car = {"type": "rigid_2dof", "m": 2500.0, "I": 320.0, "a": 4.5, "k1": 5e5, "k2": 5e5,
           "c1": 3600.0, "c2": 3600.0}
    exp = _exp(car, [0.3])
    sc = build_scenario(_speed_experiment(exp, 0.3 * V_CR))
    res = solve_monolithic(sc, rtol=1e-10, atol=1e-12, method="LSODA")
    acc = vehicle_accelerations(sc, res)
    for i, dof in enumerate(sc.vehicle.dofs):
        fd = np.gradient(res[f"vehicle.{dof}_dot"], res.time, edge_order=2)
        scale = np.max(np.abs(acc[:, i]))
        assert scale > 0
        assert np.max(np.abs(fd - acc[:, i])[2:-2]) < 2e-2 * scale


# -- bad input ----------------------------------------------------------------------------


def _bad(data):
    with pytest.raises(ConfigError) as ei:
        exp = validate_experiment(data, "bad.yaml")
        sweep_experiment(exp)
    msg = str(ei.value)
    assert "\n" not in msg and msg.startswith("bad.yaml")
    return msg


def _base(**sweep):
    return {"vehicle": {"speed": 10.0, **FORCE},
            "bridge": {"L": L, "rho": RHO, "EI": EI, "n_modes": 1,
                       "support": "simply-supported", "basis": "sine"},
            "sweep": {"speeds": {"points": [100.0]}, **sweep}}


@pytest.mark.parametrize("sweep,key", [
    ({"speeds": {"points": [10.0, 5.0]}}, "sweep.speeds"),
    ({"speeds": {"points": [0.0, 5.0]}}, "sweep.speeds.points[0]"),
    ({"speeds": {"start": 5.0, "stop": 1.0, "num": 3}}, "sweep.speeds"),
    ({"speeds": {"start": 5.0}}, "sweep.speeds"),
    ({"responses": ["deflection"]}, "sweep.responses[0]"),
    ({"responses": []}, "sweep.responses"),
    ({"responses": ["w_mid", "w_mid"]}, "sweep"),
    ({"window": "forever"}, "sweep.window"),
    ({"points_per_period": 2}, "sweep.points_per_period"),
    ({"free_vibration": -1.0}, "sweep.free_vibration"),
    ({"rtol": 2.0}, "sweep.rtol"),
    ({"speed": [1.0]}, "sweep.speed"),
])
def test_bad_sweep_section_is_a_one_line_error(sweep, key):
    assert f": {key}: " in _bad(_base(**sweep))


def test_sweep_needs_a_bridge_a_load_a_sweep_section_and_no_end_time():
    d = _base()
    del d["sweep"]
    assert "sweep" in _bad(d)
    d = _base()
    del d["bridge"]
    assert ": bridge: " in _bad(d)
    d = _base()
    d["vehicle"] = {"speed": 10.0, "type": "sprung_mass", "m": 1000.0, "k": 1e6}
    assert ": options.gravity: " in _bad(d)  # no weight, no preload: nothing to compare with
    d = _base()
    d["time"] = {"t_end": 1.0}
    assert ": time.t_end: " in _bad(d)
    exp = validate_experiment(_base(), "bad.yaml")
    with pytest.raises(ConfigError, match="jobs"):
        sweep_experiment(exp, jobs=0)
    with pytest.raises(ConfigError, match="speeds"):
        sweep_experiment(exp, speeds=[-1.0])


def test_cli_bad_input_exits_2_with_one_line(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text("vehicle: {type: moving_force, forces: [1.0], offsets: [0.0], speed: 1.0}\n"
                 "bridge: {L: 10.0, rho: 1.0, EI: 1.0}\n"
                 "sweep: {speeds: {points: [2.0, 1.0]}}\n")
    assert main(["sweep", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "sweep.speeds" in err and "Traceback" not in err


# -- the command end to end ---------------------------------------------------------------


def test_cli_writes_csv_summary_and_plot(tmp_path, capsys):
    p = tmp_path / "fryba.yaml"
    p.write_text(
        "vehicle: {type: moving_force, forces: [1.0e+5], offsets: [0.0], speed: 50.0}\n"
        f"bridge: {{L: {L}, rho: {RHO}, EI: {EI}, n_modes: 3, support: simply-supported,"
        " basis: sine}\n"
        f"sweep: {{speeds: {{points: [{1.0 * V_CR!r}, {1.5 * V_CR!r}]}}, window: exit,"
        " free_vibration: 0.5}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(p), "--out", str(out), "--jobs", "2", "--quiet"]) == 0
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["alpha"]) for r in rows] == pytest.approx([1.0, 1.5], rel=1e-9)
    for col in ("speed_m_s", "DAF_w_mid", "DAF_w_contact", "DAF_F_p1", "w_mid_static_max_m",
                "status"):
        assert col in rows[0]
    assert all(r["status"] == "success" for r in rows)
    assert float(rows[0]["w_mid_static_max_m"]) == pytest.approx(P * L**3 / (48 * EI),
                                                                  rel=5e-3)  # 3 modes
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "success" and s["jobs"] == 2
    assert s["critical_speeds"][0]["v_m_s"] == pytest.approx(V_CR, rel=1e-12)
    assert s["maxima"]["DAF_w_mid"]["speed_m_s"] in [float(r["speed_m_s"]) for r in rows]
    png = (out / "daf_vs_speed.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert [p.name for p in out.glob(".*")] == [".vbfmu-result"]  # no temporary files
    assert not list(out.parent.glob(f".{out.name}.*"))  # nor beside the folder


def test_a_failed_run_is_marked_and_exits_1(tmp_path, monkeypatch, capsys):
    import vbfmu.monolithic as mono
    from vbfmu.results import SimulationResult

    def failing(scenario, **kw):
        return SimulationResult(np.zeros(0), {}, solver="monolithic", status="failed",
                                message="LSODA failed (test)")

    monkeypatch.setattr(mono, "solve_monolithic", failing)
    p = tmp_path / "f.yaml"
    p.write_text("vehicle: {type: moving_force, forces: [1.0e+5], offsets: [0.0], speed: 50.0}\n"
                 f"bridge: {{L: {L}, rho: {RHO}, EI: {EI}, n_modes: 1,"
                 " support: simply-supported, basis: sine}\n"
                 "sweep: {speeds: {points: [100.0]}}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(p), "--out", str(out), "--quiet"]) == 1
    assert "LSODA failed (test)" in capsys.readouterr().err
    with open(out / "sweep.csv") as fh:
        row = next(csv.DictReader(fh))
    assert row["status"] == "failed" and math.isnan(float(row["DAF_w_mid"]))
    # the static reference does not depend on the dynamic run
    assert float(row["w_mid_static_max_m"]) == pytest.approx(
        P * L**3 / EI * 2 / math.pi**4, rel=1e-12)  # one sine mode: 2 P L^3 / (pi^4 EI)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["failed_speeds_m_s"] == [100.0]
