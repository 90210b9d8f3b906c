"""Half-car matrices: symbolic Lagrange derivation == hand assembly == the seed's numbers."""

import numpy as np
import pytest

from models.halfcar_5dof import SEED
from vbfmu.halfcar.derivation import DOFS, derive
from vbfmu.physics.vehicle import G
from vbfmu.vehicles import VEHICLES, build_vehicle


def halfcar(p):
    return build_vehicle("halfcar_5dof", **p)


def halfcar_matrices(p):
    """M, C, K of the seed's eq. (30): the registered vehicle on rigid ground."""
    return halfcar(p).rigid_ground_matrices()


def road_input_matrices(p):
    """f = Ky [y1, y2] + Cy [y1', y2']: the tires of the two contacts."""
    v = halfcar(p)
    S = v.contact_selector()
    return S.T * v.k_tire, S.T * v.c_tire

# The seed's printed numeric matrices (section 1.3), labels fixed as docs/seed-notes.md says: the
# first block printed as "C" is the damping matrix [N s/m], "K" is in kN/m.
SEED_C = np.array([
    [4210, 0, -2730, -3549, 0],
    [0, 4210, -2730, 3822, 0],
    [-2730, -2730, 6480, 1410, -1020],
    [-3549, 3822, 1410, 12741, -1683],
    [0, 0, -1020, -1683, 1020],
], dtype=float)
SEED_K = 1000.0 * np.array([
    [500, 0, -250, -325, 0],
    [0, 500, -250, 350, 0],
    [-250, -250, 630, 189.5, -130],
    [-325, 350, 189.5, 1266.4, -214.5],
    [0, 0, -130, -214.5, 130],
])
SEED_M = np.diag([75.0, 75.0, 1650.0, 2330.0, 200.0])


def _random_params(rng):
    u = lambda lo, hi: float(rng.uniform(lo, hi))
    return dict(m=u(20, 120), Mb=u(500, 3000), Ib=u(300, 4000), me=u(50, 400),
                k=u(1e5, 4e5), c=u(0, 3e3), k1=u(1e4, 4e5), c1=u(0, 5e3),
                k2=u(1e4, 3e5), c2=u(0, 2e3), d=u(-2, 2), l1=u(0.5, 2), l2=u(0.5, 2))


def test_seed_matrices_match_the_printed_numbers():
    M, C, K = halfcar_matrices(SEED)
    assert np.array_equal(M, SEED_M)
    # printed to whole N s/m (C[3,3] = 12741.45) and to 0.1 kN/m (K[3,3] = 1266.425e3)
    np.testing.assert_allclose(C, SEED_C, rtol=0, atol=0.5)
    np.testing.assert_allclose(K, SEED_K, rtol=0, atol=50.0)


@pytest.mark.parametrize("draw", range(4))
def test_symbolic_derivation_equals_hand_assembly(draw):
    p = SEED if draw == 0 else _random_params(np.random.default_rng(draw))
    num = derive().numeric(p)
    M, C, K = halfcar_matrices(p)
    Ky, Cy = road_input_matrices(p)
    for name, hand in (("M", M), ("C", C), ("K", K), ("Ky", Ky), ("Cy", Cy)):
        np.testing.assert_allclose(num[name], hand, rtol=1e-13, atol=1e-9, err_msg=name)


def test_registered_definition_equals_the_lagrange_derivation_symbolically():
    """The one definition of the half car (models/halfcar_5dof.py, evaluated on symbols)
    is the derivation from the energies, entry by entry, for every parameter value."""
    import sympy as sp

    d = derive()
    syms, mats = VEHICLES["halfcar_5dof"].symbolic()
    to_d = {syms[name]: s for name, s in d.params.items()}
    S = sp.zeros(5, 2)
    for j, t in enumerate(mats.tyres):
        S[t.dof, j] = 1
    K = mats.K + S * sp.diag(*[t.k for t in mats.tyres]) * S.T
    C = mats.C + S * sp.diag(*[t.c for t in mats.tyres]) * S.T
    Ky = S * sp.diag(*[t.k for t in mats.tyres])
    for name, A, B in (("M", mats.M, d.M), ("C", C, d.C), ("K", K, d.K), ("Ky", Ky, d.Ky)):
        assert sp.simplify(A.subs(to_d) - B) == sp.zeros(*B.shape), name


def test_symbolic_matrices_are_symmetric_and_forcing_enters_at_the_wheels():
    import sympy as sp

    d = derive()
    for A in (d.M, d.C, d.K):
        assert sp.simplify(A - A.T) == sp.zeros(5, 5)
    # only the wheel rows carry road forcing; f = [c y1' + k y1, c y2' + k y2, 0, 0, 0]
    t, (y1, y2), P = d.t, d.y, d.params
    expect = sp.Matrix([P["c"] * y1.diff(t) + P["k"] * y1, P["c"] * y2.diff(t) + P["k"] * y2,
                        0, 0, 0])
    assert sp.simplify(d.f - expect) == sp.zeros(5, 1)


def test_energies_are_the_quadratic_forms_of_the_matrices():
    """Independent of Lagrange: T = 1/2 q'^T M q', and V, R to second order at y = 0."""
    import sympy as sp

    d = derive()
    eps = sp.Symbol("eps")
    t = d.t
    a = sp.symbols("a0:5")
    b = sp.symbols("b0:5")
    qsub = {}
    for qi, ai, bi in zip(d.q, a, b, strict=True):
        qsub[qi.diff(t)] = eps * bi
        qsub[qi] = eps * ai
    ysub = {yi.diff(t): 0 for yi in d.y} | {yi: 0 for yi in d.y}
    A, B = sp.Matrix(a), sp.Matrix(b)
    T = d.T.subs(qsub).subs(ysub)
    assert sp.expand(T - eps**2 * (B.T * d.M * B)[0] / 2) == 0
    for E, S, X in ((d.V, d.K, A), (d.R, d.C, B)):
        E = E.subs(qsub).subs(ysub)
        assert E.subs(eps, 0) == 0 and sp.expand(E.diff(eps).subs(eps, 0)) == 0
        assert sp.expand(E.diff(eps, 2).subs(eps, 0) - (X.T * S * X)[0]) == 0


def test_matrices_are_symmetric_and_definite():
    for p in (SEED, _random_params(np.random.default_rng(7))):
        M, C, K = halfcar_matrices(p)
        for A in (M, C, K):
            assert np.array_equal(A, A.T)
        np.linalg.cholesky(M)
        np.linalg.cholesky(K)  # tires make it positive definite
        # without tires the car floats: heave and pitch are free rigid-body motions
        Ki = halfcar(p).K
        assert np.linalg.matrix_rank(Ki) == 3


def test_vehicle_contract_and_rigid_ground_matrices():
    v = halfcar(SEED)
    assert v.name == "halfcar_5dof"
    assert v.dofs == DOFS == ("x1", "x2", "xb", "theta_b", "xe")
    (front, rear) = v.contacts
    assert (front.name, front.offset, front.dof, front.k, front.c) == ("front", 1.3, 0, 2.5e5,
                                                                       1.48e3)
    assert (rear.name, rear.offset, rear.dof, rear.k, rear.c) == ("rear", -1.4, 1, 2.5e5, 1.48e3)
    np.testing.assert_array_equal(v.gravity_load, -G * np.array([75, 75, 1650, 0, 200.0]))
    # rigid ground adds the tires to the wheel diagonals: K[0, 0] = k + k1, C[0, 0] = c + c1
    Mt, Ct, Kt = v.rigid_ground_matrices()
    np.testing.assert_array_equal(Kt - v.K, np.diag([2.5e5, 2.5e5, 0, 0, 0]))
    np.testing.assert_array_equal(Ct - v.C, np.diag([1.48e3, 1.48e3, 0, 0, 0]))
    np.testing.assert_array_equal(Mt, v.M)


def test_static_weights_follow_from_statics():
    """Tire loads from the stiffness model equal the lever rule of rigid-body statics."""
    p = SEED
    W = halfcar(p).static_weights()
    # body + engine carried by the suspensions: N_f + N_r = (Mb + me) g and moments about
    # the body centre N_f l2 - N_r l1 = me g d; each tire adds its wheel's weight.
    A = np.array([[1.0, 1.0], [p["l2"], -p["l1"]]])
    Nf, Nr = np.linalg.solve(A, [(p["Mb"] + p["me"]) * G, p["me"] * G * p["d"]])
    np.testing.assert_allclose(W, [Nf + p["m"] * G, Nr + p["m"] * G], rtol=1e-12)


@pytest.mark.parametrize("name,value,words", [
    ("m", 0.0, "> 0"), ("Mb", -1.0, "> 0"), ("Ib", 0.0, "> 0"), ("me", -5.0, "> 0"),
    ("l1", 0.0, "> 0"), ("k", -1.0, ">= 0"), ("c2", -0.1, ">= 0"), ("d", float("nan"), "finite"),
    ("k1", "stiff", "number"),
])
def test_params_are_validated(name, value, words):
    with pytest.raises(ValueError, match=words):
        halfcar({**SEED, name: value})


def test_derive_prints_plain_text_and_latex():
    d = derive()
    text, tex = d.text(), d.latex()
    for word in ("T =", "V =", "R =", "M =", "C =", "K =", "f ="):
        assert word in text and word in tex
    assert "k + k_1" in text and "\\dot{x}_{1}" in tex and "\\begin{matrix}" in tex
