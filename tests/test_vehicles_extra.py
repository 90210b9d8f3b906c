"""rigid_2dof, sprung_mass, quarter_car and linear vehicles: matrices against hand-derived
closed forms, natural frequencies against the 2-DOF closed form, and bad matrices as clear
errors."""

import textwrap

import numpy as np
import pytest
from config_helpers import assert_config_error

from vbfmu.config import load_experiment
from vbfmu.errors import ConfigError
from vbfmu.physics.vehicle import G
from vbfmu.vehicles import build_vehicle

QC = dict(ms=250.0, mu=35.0, ks=16000.0, cs=1000.0, kt=160000.0, ct=50.0)


def test_sprung_mass_closed_form():
    m, k, c = 1200.0, 3.0e5, 2.0e3
    v = build_vehicle("sprung_mass", m=m, k=k, c=c)
    Mt, Ct, Kt = v.rigid_ground_matrices()
    assert v.dofs == ("z",) and v.nc == 1 and v.offsets[0] == 0.0
    assert np.array_equal(Mt, [[m]]) and np.array_equal(Ct, [[c]]) and np.array_equal(Kt, [[k]])
    w = np.sqrt(np.linalg.eigvals(np.linalg.solve(Mt, Kt)).real)
    assert w[0] == pytest.approx(np.sqrt(k / m))
    assert v.static_weights()[0] == pytest.approx(m * G)


def test_quarter_car_closed_form_matrices():
    ms, mu, ks, cs, kt, ct = (QC[k] for k in ("ms", "mu", "ks", "cs", "kt", "ct"))
    v = build_vehicle("quarter_car", **QC)
    assert v.dofs == ("zu", "zs")
    Mt, Ct, Kt = v.rigid_ground_matrices()
    # hand-derived: T = (mu zu'^2 + ms zs'^2)/2,
    # V = (kt zu^2 + ks (zs - zu)^2)/2, R = (ct zu'^2 + cs (zs' - zu')^2)/2
    assert np.array_equal(Mt, [[mu, 0], [0, ms]])
    assert np.array_equal(Kt, [[ks + kt, -ks], [-ks, ks]])
    assert np.array_equal(Ct, [[cs + ct, -cs], [-cs, cs]])
    # the whole weight rests on the one tire
    assert v.static_weights()[0] == pytest.approx((ms + mu) * G)


def test_quarter_car_natural_frequencies():
    ms, mu, ks, kt = QC["ms"], QC["mu"], QC["ks"], QC["kt"]
    # det(K - w^2 M) = 0:  mu ms w^4 - (ms (ks + kt) + mu ks) w^2 + ks kt = 0
    a, b, c = mu * ms, -(ms * (ks + kt) + mu * ks), ks * kt
    w2 = np.sort(np.roots([a, b, c]).real)
    Mt, _, Kt = build_vehicle("quarter_car", **QC).rigid_ground_matrices()
    ev = np.sort(np.linalg.eigvals(np.linalg.solve(Mt, Kt)).real)
    assert np.allclose(ev, w2, rtol=1e-12)
    # limits: body on the series spring, wheel on both springs (mu << ms)
    f_body = np.sqrt(ks * kt / (ks + kt) / ms) / (2 * np.pi)
    f_hop = np.sqrt((ks + kt) / mu) / (2 * np.pi)
    f = np.sqrt(ev) / (2 * np.pi)
    assert f[0] == pytest.approx(f_body, rel=0.02)
    assert f[1] == pytest.approx(f_hop, rel=0.02)


def test_rigid_2dof_mass_matrix_is_the_bar_kinetic_energy():
    # the seed's car: a rigid bar of mass m and pitch inertia I, DOFs the vertical
    # displacements y1, y2 above the contacts a apart: T = m yc'^2/2 + I theta'^2/2
    m, I, a = 2500.0, 320.0, 4.5
    v = build_vehicle("rigid_2dof", m=m, I=I, a=a, k1=5e5, k2=4e5, c1=3600.0, c2=3000.0)
    Mt, Ct, Kt = v.rigid_ground_matrices()
    assert np.array_equal(Kt, np.diag([5e5, 4e5])) and np.array_equal(Ct, np.diag([3600, 3000]))
    assert np.allclose(v.offsets, [0.0, a])
    assert v.static_weights() == pytest.approx([m * G / 2, m * G / 2])
    yd = np.array([1.0, 1.0])  # pure heave at 1 m/s: T = m/2
    assert 0.5 * yd @ Mt @ yd == pytest.approx(m / 2, rel=1e-14)
    yd = np.array([-a / 2, a / 2])  # pure pitch at 1 rad/s: T = I/2
    assert 0.5 * yd @ Mt @ yd == pytest.approx(I / 2, rel=1e-12)


def test_linear_vehicle_given_rigid_2dof_matrices_equals_rigid_2dof():
    ref = build_vehicle("rigid_2dof", m=2500.0, I=320.0, a=4.5, k1=5e5, k2=4e5, c1=3600.0,
                        c2=3000.0)
    v = build_vehicle("linear", M=ref.M, C=ref.C, K=ref.K, dofs=["y1", "y2"],
                      contacts=[{"name": "rear", "dof": "y1", "offset": 0.0, "k": 5e5,
                                 "c": 3600.0},
                                {"name": "front", "dof": 1, "offset": 4.5, "k": 4e5,
                                 "c": 3000.0}],
                      gravity_load=ref.gravity_load)
    for x, y in zip(v.rigid_ground_matrices(), ref.rigid_ground_matrices(), strict=True):
        assert np.array_equal(x, y)
    assert np.array_equal(v.offsets, ref.offsets)
    assert v.static_weights() == pytest.approx(ref.static_weights(), rel=1e-14)


def test_linear_vehicle_default_names():
    v = build_vehicle("linear", M=np.eye(2) * 10, C=np.zeros((2, 2)),
                      K=[[2.0, -1.0], [-1.0, 1.0]],
                      contacts=[{"name": "w", "offset": 0.5, "dof": 0, "k": 100.0, "c": 1.0},
                                {"dof": 1, "k": 50.0}])
    assert v.dofs == ("q1", "q2")
    assert [c.name for c in v.contacts] == ["w", "c2"]


@pytest.mark.parametrize("M,C,K,contacts,words", [
    ([[1, 0.5], [0.4, 1]], None, None, None, "M must be symmetric"),
    ([[1, 0], [0, -1]], None, None, None, "M must be positive definite"),
    ([[1, 0], [0, 0]], None, None, None, "M must be positive definite"),
    (None, [[1, 2], [2, 1]], None, None, "C must be positive semidefinite"),
    (None, None, [[1, 0], [1, 1]], None, "K must be symmetric"),
    (None, None, [[-1, 0], [0, 1]], None, "K must be positive semidefinite"),
    (None, None, np.eye(3), None, "K is 3x3, M is 2x2"),
    ([[1, 2, 3]], None, None, None, "square"),
    (None, None, None, [{"dof": 2, "k": 1.0}], "contacts[0].dof = 2 out of range 0..1"),
    (None, None, None, [{"dof": "zz", "k": 1.0}], "'zz' is not a DOF"),
    (None, None, None, [], "at least one contact"),
    (None, None, None, [{"dof": 0, "k": -1.0}], ">= 0"),
    (None, None, np.zeros((2, 2)), [{"dof": 0, "k": 1.0}], "free rigid-body motion"),
])
def test_linear_vehicle_rejects_bad_input(M, C, K, contacts, words):
    M = np.eye(2) if M is None else M
    C = np.zeros((2, 2)) if C is None else C
    K = np.array([[1.0, -1.0], [-1.0, 1.0]]) if K is None else K
    contacts = [{"dof": 0, "k": 1e3}] if contacts is None else contacts
    with pytest.raises(ValueError) as ei:
        build_vehicle("linear", M=M, C=C, K=K, contacts=contacts)
    assert words in str(ei.value)


# --- experiment files -----------------------------------------------------------------

LINEAR = """\
vehicle:
  type: linear
  speed: 15.0
  dofs: [zu, zs]
  M: [[35.0, 0.0], [0.0, 250.0]]
  C: [[1000.0, -1000.0], [-1000.0, 1000.0]]
  K: [[16000.0, -16000.0], [-16000.0, 16000.0]]
  gravity_load: [-343.2, -2451.7]
  contacts:
    - {name: wheel, dof: zu, offset: 0.0, k: 160000.0, c: 0.0}
road: {profile: flat}
time: {t_end: 1.0}
"""


def _write(tmp_path, text):
    p = tmp_path / "exp.yaml"
    p.write_text(textwrap.dedent(text))
    return p


def test_linear_quarter_car_from_yaml_equals_quarter_car(tmp_path):
    exp = load_experiment(_write(tmp_path, LINEAR))
    a = exp.vehicle.build().rigid_ground_matrices()
    b = build_vehicle("quarter_car", ms=250.0, mu=35.0, ks=16000.0, cs=1000.0,
                      kt=160000.0).rigid_ground_matrices()
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("old,new,key,words", [
    ("C: [[1000.0, -1000.0], [-1000.0, 1000.0]]", "C: [[1000.0, -900.0], [-1000.0, 1000.0]]",
     "vehicle.C", "symmetric"),
    ("M: [[35.0, 0.0], [0.0, 250.0]]", "M: [[35.0, 0.0], [0.0, -250.0]]", "vehicle.M",
     "positive definite"),
    ("K: [[16000.0, -16000.0], [-16000.0, 16000.0]]",
     "K: [[16000.0, -20000.0], [-20000.0, 16000.0]]", "vehicle.K", "semidefinite"),
    ("dof: zu,", "dof: 2,", "vehicle.contacts", "out of range 0..1"),
    ("dof: zu,", "dof: wheel,", "vehicle.contacts", "not a DOF"),
    ("K: [[16000.0, -16000.0], [-16000.0, 16000.0]]", "K: [[1.0]]", "vehicle.K", "1x1"),
    ("gravity_load: [-343.2, -2451.7]", "gravity_load: [1.0]", "vehicle.gravity_load",
     "2 entries"),
    ("k: 160000.0", "k: -1.0", "vehicle.contacts[0].k", ">= 0"),
])
def test_bad_linear_vehicle_yaml_names_the_key(tmp_path, old, new, key, words):
    assert old in LINEAR
    assert_config_error(_write(tmp_path, LINEAR.replace(old, new)), key, words)


def test_quarter_car_and_sprung_mass_from_yaml(tmp_path):
    qc = ("vehicle:\n  type: quarter_car\n  speed: 20.0\n  ms: 250.0\n  mu: 35.0\n"
          "  ks: 16000.0\n  cs: 1000.0\n  kt: 160000.0\ntime: {t_end: 1.0}\n")
    assert load_experiment(_write(tmp_path, qc)).vehicle.build().dofs == ("zu", "zs")
    sm = "vehicle:\n  type: sprung_mass\n  speed: 20.0\n  m: 500.0\n  k: 2.0e5\n"
    assert load_experiment(_write(tmp_path, sm)).vehicle.build().dofs == ("z",)
    with pytest.raises(ConfigError) as ei:
        load_experiment(_write(tmp_path, qc.replace("ms: 250.0", "ms: 0.0")))
    assert ei.value.key == "vehicle.ms"


def test_cli_exits_2_on_a_bad_vehicle(tmp_path, capsys):
    """The CLI's error path: a ConfigError from loading becomes one line and exit 2."""
    from vbfmu import cli

    p = _write(tmp_path, LINEAR.replace("dof: zu,", "dof: 7,"))
    assert cli.main(["modal", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "vehicle.contacts" in err and "out of range" in err
