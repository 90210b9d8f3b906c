"""Modal analysis against closed forms, a second eigen-solver and the seed's mode shapes."""

import numpy as np
import pytest
import scipy.linalg

from models.halfcar_5dof import SEED
from vbfmu.analysis.modal import (
    PROPORTIONAL_RTOL,
    damped_modes,
    modal_analysis,
    proportional_damping,
    state_matrix,
    undamped_modes,
)
from vbfmu.vehicles import build_vehicle

M, C, K = build_vehicle("halfcar_5dof", **SEED).rigid_ground_matrices()

# The seed's undamped mode shapes (section 1.4), v1[0] printed 0.777 read as 0.767
# (docs/seed-notes.md). Sign and order are arbitrary.
SEED_MODES = np.array([
    [0.767, 0.640, -0.033, -0.002, 0.004],
    [-0.640, 0.766, -0.002, 0.032, -0.005],
    [-0.201, 0.056, -0.133, -0.164, 0.956],
    [-0.320, -0.049, -0.372, -0.198, -0.847],
    [-0.075, 0.591, 0.479, -0.481, -0.430],
])


def test_seed_is_not_proportionally_damped():
    prop, res = proportional_damping(M, C, K)
    assert not prop and res > 1e-2  # the seed's finding: C M^-1 K != K M^-1 C


def test_rayleigh_damping_is_proportional():
    prop, res = proportional_damping(M, 0.3 * M + 2e-3 * K, K)
    assert prop and res < 1e3 * np.finfo(float).eps
    assert PROPORTIONAL_RTOL == 1e-9
    assert proportional_damping(M, np.zeros_like(M), K) == (True, 0.0)


def test_single_dof_closed_form():
    m, c, k = 3.0, 1.2, 75.0
    d = damped_modes([[m]], [[c]], [[k]])
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    np.testing.assert_allclose(d.natural_frequency, [wn, wn], rtol=1e-14)
    np.testing.assert_allclose(d.damping_ratio, [zeta, zeta], rtol=1e-13)
    np.testing.assert_allclose(d.eigenvalues, [-zeta * wn + 1j * wn * np.sqrt(1 - zeta**2),
                                               -zeta * wn - 1j * wn * np.sqrt(1 - zeta**2)],
                               rtol=1e-14)
    # overdamped: two real eigenvalues, product wn^2 and sum -2 zeta wn
    lam = damped_modes([[m]], [[40.0]], [[k]]).eigenvalues
    assert np.all(lam.imag == 0)
    np.testing.assert_allclose([lam.prod().real, lam.sum().real], [k / m, -40.0 / m])


def test_damped_eigenvalues_match_a_second_linearization():
    """Roots of det(lambda^2 M + lambda C + K) = 0 from the symmetric linearization
    [[C, M], [M, 0]] z' + [[K, 0], [0, -M]] z = 0, solved by a generalized QZ."""
    n = M.shape[0]
    Z = np.zeros((n, n))
    A = np.block([[C, M], [M, Z]])
    B = np.block([[K, Z], [Z, -M]])
    lam2 = scipy.linalg.eigvals(-B, A)
    d = damped_modes(M, C, K)
    key = lambda z: np.lexsort((z.imag, np.round(np.abs(z), 6)))
    np.testing.assert_allclose(d.eigenvalues[key(d.eigenvalues)], lam2[key(lam2)], rtol=1e-10)
    # every eigenpair solves the quadratic eigenproblem
    for lam, u in zip(d.eigenvalues, d.mode_shapes.T, strict=True):
        r = (lam**2 * M + lam * C + K) @ u
        assert np.linalg.norm(r) < 1e-10 * np.linalg.norm(lam**2 * M + K, 2)
    assert np.allclose(state_matrix(M, C, K) @ d.vectors, d.vectors * d.eigenvalues)
    # conjugate pairs, ascending natural frequency, zeta = -Re/|lambda|
    assert np.all(np.diff(d.natural_frequency) >= -1e-9)
    np.testing.assert_allclose(d.eigenvalues[0::2], d.eigenvalues[1::2].conj(), rtol=1e-12)
    assert np.all(d.eigenvalues[0::2].imag > 0)
    np.testing.assert_allclose(d.damping_ratio, -d.eigenvalues.real / np.abs(d.eigenvalues))


def test_damped_modes_tend_to_undamped_modes_as_damping_vanishes():
    d = damped_modes(M, 1e-7 * C, K)
    u = undamped_modes(M, K)
    np.testing.assert_allclose(d.natural_frequency[0::2], u.omega, rtol=1e-12)
    assert d.damping_ratio.max() < 1e-5


def test_undamped_modes_orthogonality_and_normalization():
    u = undamped_modes(M, K)
    # natural frequencies: roots of det(K - w^2 M), an independent eigen-solver
    w_ref = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real))
    np.testing.assert_allclose(u.omega, w_ref, rtol=1e-12)
    assert np.all(np.diff(u.omega) > 0)
    Vm = u.modes_mass
    np.testing.assert_allclose(Vm.T @ M @ Vm, np.eye(5), atol=1e-12)
    np.testing.assert_allclose(Vm.T @ K @ Vm, np.diag(u.omega**2), rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(u.modes_unit, axis=0), 1.0, rtol=1e-14)
    offM, offK = u.max_offdiagonal()
    assert offM < 1e-13 and offK < 1e-13
    P = u.orthogonality_M
    np.testing.assert_allclose(np.diag(u.orthogonality_K) / np.diag(P), u.omega**2, rtol=1e-12)


def test_undamped_modes_match_the_seed_vectors():
    """Each printed vector equals one computed mode up to sign, to 2e-3.

    The seed prints three decimals; v2[1] = 0.766 (computed 0.7675) and v3[4] = 0.956
    (computed 0.9551) are off by more than half a unit in the last digit; v2 and v4 are
    the two nearly coincident wheel-hop modes (82.60 and 82.91 rad/s).
    """
    U = undamped_modes(M, K).modes_unit.T
    used = set()
    for s in SEED_MODES:
        err = np.minimum(np.abs(U - s).max(axis=1), np.abs(U + s).max(axis=1))
        i = int(np.argmin(err))
        assert err[i] < 2e-3, (s, U[i])
        used.add(i)
    assert used == set(range(5))


def test_modal_analysis_validates_its_input():
    with pytest.raises(ValueError, match="symmetric"):
        modal_analysis(M, C + np.triu(np.ones((5, 5)), 1), K)
    with pytest.raises(ValueError, match="positive definite"):
        modal_analysis(-M, C, K)
    with pytest.raises(ValueError, match="shape"):
        modal_analysis(M, C[:4, :4], K)
    a = modal_analysis(M, C, K)
    assert not a.proportional and a.proportional_rtol == PROPORTIONAL_RTOL
