"""Bridge alone: natural frequencies and static deflections against exact Euler-Bernoulli
results, for every support and basis."""

import numpy as np
import pytest

from vbfmu.physics.basis import beam_eigenvalues, beam_natural_frequencies
from vbfmu.physics.bridge import Bridge, BridgeParams

# textbook values of beta_k L for the clamped-clamped beam (cos x cosh x = 1)
CLAMPED = [4.730040744862704, 7.853204624095838, 10.995607838001671, 14.137165491257464,
           17.278759657399480]


def test_clamped_eigenvalues_textbook():
    np.testing.assert_allclose(beam_eigenvalues("clamped-clamped", 5), CLAMPED, rtol=1e-14)
    lam = beam_eigenvalues("clamped-clamped", 300)
    # asymptotics (k + 1/2) pi and the characteristic equation itself
    np.testing.assert_allclose(lam[-50:], (np.arange(251, 301) + 0.5) * np.pi, rtol=1e-15)
    # the characteristic equation in its well-conditioned form cos(l) = sech(l)
    # (to the rounding of cos at an argument of size lambda)
    sech = 2.0 * np.exp(-lam) / (1.0 + np.exp(-2.0 * lam))
    assert np.all(np.abs(np.cos(lam) - sech) <= 4 * np.finfo(float).eps * lam)


def test_simply_supported_eigenvalues():
    np.testing.assert_allclose(beam_eigenvalues("simply-supported", 4),
                               np.pi * np.arange(1, 5), rtol=1e-15)


@pytest.mark.parametrize("support,basis", [("clamped-clamped", "eigen"),
                                           ("simply-supported", "sine"),
                                           ("simply-supported", "eigen")])
@pytest.mark.parametrize("n", [1, 6, 200])
def test_complete_basis_frequencies_exact(support, basis, n):
    p = BridgeParams(L=400.0, rho=800.0, EI=7e8, n=n, support=support, basis=basis)
    om = Bridge(p).natural_frequencies()
    lam = np.array(CLAMPED) if support == "clamped-clamped" else np.pi * np.arange(1, 6)
    exact = lam**2 * np.sqrt(7e8 / (800.0 * 400.0**4))
    m = min(n, 5)
    np.testing.assert_allclose(om[:m], exact[:m], rtol=1e-11)
    np.testing.assert_allclose(om, beam_natural_frequencies(support, n, 400.0, 800.0, 7e8),
                               rtol=1e-10)


def test_cosine_basis_symmetric_modes_upper_bounds():
    """The seed's cosine basis is symmetric: Rayleigh-Ritz gives upper bounds of the
    *symmetric* clamped modes (lambda_1, lambda_3, lambda_5) converging from above, and never
    the antisymmetric ones."""
    exact = np.array(CLAMPED)[[0, 2, 4]] ** 2
    prev = None
    for n in (3, 10, 40):
        p = BridgeParams(L=1.0, rho=1.0, EI=1.0, n=n, basis="cosine")
        om = Bridge(p).natural_frequencies()[:3]
        assert np.all(om >= exact * (1 - 1e-12))
        if prev is not None:
            assert np.all(om <= prev * (1 + 1e-12))
        prev = om
    np.testing.assert_allclose(prev, exact, rtol=2e-4)


def _static_deflection(bridge, a, P=1.0):
    """w(a) under a point load P downward at x = a: w = -phi(a) K^-1 phi(a)^T P."""
    phi = bridge.basis.phi(a)
    return -phi @ np.linalg.solve(bridge.K, phi) * P


@pytest.mark.parametrize("support,basis", [("clamped-clamped", "eigen"),
                                           ("simply-supported", "sine")])
def test_static_point_load_converges_complete_basis(support, basis):
    """Deflection under an off-centre point load converges to the closed form with a complete
    basis: CC  w(a) = P a^3 b^3 / (3 EI L^3);  SS  w(a) = P a^2 b^2 / (3 EI L)."""
    L, EI, a = 10.0, 2.0e6, 3.1
    b = L - a
    exact = -(a**3 * b**3 / (3 * EI * L**3) if support == "clamped-clamped"
              else a**2 * b**2 / (3 * EI * L))
    errs = []
    for n in (5, 20, 80):
        br = Bridge(BridgeParams(L=L, rho=1.0, EI=EI, n=n, support=support, basis=basis))
        errs.append(abs(_static_deflection(br, a) - exact) / abs(exact))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-5
