"""The native generator: its inputs (stand-in matrices, cosine table), its checks, and a
vehicle given only as explicit inputs (variable table + sympy matrices)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from native_helpers import Pair, peak_relative, smooth_signal, step_sizes

from vbfmu.fmu.native import _standin
from vbfmu.fmu.native.generate import (
    NativeBuildError,
    Variable,
    VehicleUnit,
    build_fmu,
    cosine_modes,
    generate_model_c,
    model_description,
)


def _as_float(mats):
    return {k: np.asarray(mats[k], dtype=float) for k in ("M", "C", "K", "gravity_load")}


@pytest.mark.parametrize("seed", range(5))
def test_standin_matrices_are_the_physics_factories(seed):
    from vbfmu.physics.vehicle import rigid_2dof
    from vbfmu.physics.vehicles_extra import quarter_car

    rng = np.random.default_rng(seed)
    p = dict(zip(("m", "I", "a", "k1", "k2", "c1", "c2"),
                 rng.uniform([1e3, 1e2, 1, 1e5, 1e5, 1e3, 1e3], [4e3, 3e3, 6, 1e6, 1e6, 1e4, 1e4]),
                 strict=True))
    q = dict(zip(("ms", "mu", "ks", "cs", "kt", "ct"),
                 rng.uniform([100, 20, 1e4, 100, 1e5, 0], [600, 80, 5e4, 4e3, 4e5, 300]),
                 strict=True))
    for vtype, params, veh in (("rigid_2dof", p, rigid_2dof(**p)),
                               ("quarter_car", q, quarter_car(**q))):
        m = _standin.matrices(vtype, params)
        f = _as_float(m)
        assert tuple(m["dofs"]) == veh.dofs
        assert np.array_equal(f["M"], veh.M) and np.array_equal(f["C"], veh.C)
        assert np.array_equal(f["K"], veh.K)
        assert np.array_equal(f["gravity_load"], veh.gravity_load)
        for c, vc in zip(m["contacts"], veh.contacts, strict=True):
            assert (c["name"], c["dof"], float(c["offset"]), float(c["k"]), float(c["c"]),
                    float(c["preload"])) == (vc.name, vc.dof, vc.offset, vc.k, vc.c,
                                             vc.preload)
        # the symbolic form evaluates to the same numbers
        unit = _standin.vehicle_unit(vtype)
        subs = {sp.Symbol(k): v for k, v in params.items()}
        M = np.array([[float(e.subs(subs)) for e in row] for row in unit.M])
        assert np.allclose(M, veh.M, rtol=1e-15, atol=0)
        g = np.array([float(e.subs(subs)) for e in unit.gravity_load])
        assert np.allclose(g, veh.gravity_load, rtol=1e-15, atol=0)


@pytest.mark.parametrize("n", [1, 3, 12, 50])
def test_cosine_table_is_the_exact_generalized_eigen_decomposition(n):
    import mpmath as mp

    from vbfmu.physics.basis import make_basis
    from vbfmu.physics.bridge import generalized_eigh

    lam, V = cosine_modes(n)
    lam, V = np.array(lam), np.array(V)
    b = make_basis("clamped-clamped", "cosine", n, 1.0)
    M, K = b.mass_integrals(), b.stiffness_integrals()
    assert np.all(np.diff(lam) > 0)
    # residual (relative to the column's scale) and orthogonality in 40 digits
    with mp.workdps(40):
        Mm = mp.matrix(n, n)
        for i in range(n):
            for j in range(n):
                Mm[i, j] = 1 + (mp.mpf(1) / 2 if i == j else 0)
        Km = mp.diag([8 * mp.pi**4 * (k + 1) ** 4 for k in range(n)])
        Vm = mp.matrix(V.tolist())
        KV, MV = Km * Vm, Mm * Vm
        res = max(max(abs(KV[i, j] - lam[j] * MV[i, j]) for i in range(n))
                  / max(abs(KV[i, j]) for i in range(n)) for j in range(n))
        G = Vm.T * MV
        orth = max(abs(G[i, j] - (1 if i == j else 0)) for i in range(n) for j in range(n))
        if n <= 12:     # entry by entry against an independent 40-digit eigensolver
            Li = mp.inverse(mp.cholesky(Mm))
            E, Q = mp.eigsy(Li * Km * Li.T)
            order = sorted(range(n), key=lambda i: E[i])
            Vx = Li.T * Q
            for c, i in enumerate(order):
                col = [Vx[r, i] for r in range(n)]
                sgn = 1 if mp.fsum(col) > 0 else -1
                assert abs(float(E[i]) / lam[c] - 1) <= 2.3e-16
                big = max(abs(x) for x in col)
                assert max(abs(sgn * col[r] - V[r, c]) for r in range(n)) <= 2.3e-16 * big
    assert float(orth) <= 4 * n * 1.2e-16
    assert float(res) <= 4 * n * 1.2e-16
    lam2, V2 = generalized_eigh(K, M)    # LAPACK: close, but only to ~1e-11 at n = 50
    assert np.allclose(lam, lam2, rtol=1e-10, atol=0)


def _sprung_mass_unit():
    m, k, c = sp.symbols("m k c")
    g = 9.80665
    return VehicleUnit(dofs=("z",), contacts=("wheel",), params=("m", "k", "c"),
                       M=((m,),), C=((sp.Float(0.0),),), K=((sp.Float(0.0),),),
                       offset=(sp.Float(0.0),), k=(k,), c=(c,), preload=(sp.Float(0.0),),
                       contact_dof=(0,), gravity_load=(-m * g,))


@pytest.fixture(scope="session")
def sprung_mass(tmp_path_factory):
    """A vehicle type the stand-in does not know, built from explicit inputs only: the
    pythonfmu model's variable table and sympy matrices written here."""
    from fmu_helpers import seed_scenario

    from vbfmu.fmu.build import build_fmu as build_pythonfmu
    from vbfmu.fmu.structure import vehicle_structure

    sc = seed_scenario(vehicle={"type": "sprung_mass", "m": 1200.0, "k": 4e5, "c": 2e3,
                                "speed": 15.0, "initial": {"z": 0.01}})
    st, _ = vehicle_structure(sc)
    folder = tmp_path_factory.mktemp("sprung")
    variables = _standin.pythonfmu_variables("vbfmu_vehicle_sprung_mass", st)
    native = build_fmu(folder / "native.fmu", st["model_identifier"], variables,
                       _sprung_mass_unit(), description=st["description"], win64=False)
    py = build_pythonfmu("vbfmu_vehicle_sprung_mass", st, folder / "py.fmu")
    return py, native, variables


@pytest.mark.fmu
def test_a_vehicle_from_explicit_inputs_agrees_with_its_pythonfmu_fmu(sprung_mass):
    py, native, _ = sprung_mass
    rng = np.random.default_rng(5)
    pair = Pair((py, native), {"m": 900.0, "k": 3e5, "c": 1500.0, "gravity": True},
                name="sprung")
    try:
        f = smooth_signal(rng, amp=0.02)
        ts, hs = step_sizes(rng, 1500)
        A, B = [], []
        for i, (t, h) in enumerate(zip(ts, hs, strict=True)):
            w, dw, d2w = f(t)
            vals = {"w_1": w, "wd_1": dw, "der_w_1": dw, "der_wd_1": d2w, "der2_w_1": d2w}
            if i == 300:
                vals["impulse_1"] = 40.0
            pair.set(vals)
            pair.step(float(t), float(h))
            a, b = pair.get()
            A.append(a)
            B.append(b)
    finally:
        pair.close()
    assert peak_relative(np.array(A), np.array(B)).max() <= 1e-12


@pytest.mark.fmu
def test_generator_refuses_inconsistent_inputs(sprung_mass):
    _, _, variables = sprung_mass
    unit = _sprung_mass_unit()
    ok = generate_model_c("m", "{g}", variables, unit)
    assert "vehicle_matrices" in ok and "p_1" in ok     # k, c become p_1, p_2 in C
    without_z = [Variable(**(v.__dict__ | {"vr": i}))
                 for i, v in enumerate(x for x in variables if x.name != "z")]
    with pytest.raises(NativeBuildError, match="lacks the outputs"):
        generate_model_c("m", "{g}", without_z, unit)
    renum = [Variable(**(v.__dict__ | {"vr": v.vr + 1})) for v in variables]
    with pytest.raises(NativeBuildError, match="value references"):
        generate_model_c("m", "{g}", renum, unit)
    extra = variables + [Variable("bogus", len(variables), "input")]
    with pytest.raises(NativeBuildError, match="bogus"):
        generate_model_c("m", "{g}", extra, unit)
    x = sp.Symbol("x")
    kw = {f: getattr(unit, f) for f in ("dofs", "contacts", "params", "C", "K", "offset", "k",
                                        "c", "preload", "contact_dof", "gravity_load")}
    with pytest.raises(NativeBuildError, match="not parameters"):
        generate_model_c("m", "{g}", variables, VehicleUnit(M=((x,),), **kw))
    xml = model_description("m", "{g}", variables, unit)
    assert b'maxOutputDerivativeOrder="2"' in xml and b'canInterpolateInputs="true"' in xml
    assert b"<File name=\"model.c\"/>" in xml
