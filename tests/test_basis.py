"""Bases: closed-form integrals against Gauss-Legendre quadrature, boundary conditions."""

import numpy as np
import pytest

from vbfmu.physics.basis import BASES, make_basis


def _quad(basis, m=300):
    xg, wg = np.polynomial.legendre.leggauss(m)
    x = 0.5 * basis.L * (xg + 1.0)
    w = 0.5 * basis.L * wg
    phi, _, d2 = basis.eval_all(x)
    return (phi * w[:, None]).T @ phi, (d2 * w[:, None]).T @ d2


@pytest.mark.parametrize("key", sorted(BASES))
@pytest.mark.parametrize("n", [1, 3, 12])
def test_integrals_match_quadrature(key, n):
    b = make_basis(*key, n, 37.0)
    Mq, Kq = _quad(b)
    np.testing.assert_allclose(b.mass_integrals(), Mq, rtol=1e-9, atol=1e-9 * np.abs(Mq).max())
    np.testing.assert_allclose(b.stiffness_integrals(), Kq, rtol=1e-8,
                               atol=1e-9 * np.abs(Kq).max())


@pytest.mark.parametrize("key", sorted(BASES))
def test_geometric_boundary_conditions(key):
    b = make_basis(*key, 8, 10.0)
    phi = b.phi(np.array([0.0, 10.0]))
    np.testing.assert_allclose(phi, 0.0, atol=1e-9)
    if key[0] == "clamped-clamped":
        np.testing.assert_allclose(b.dphi(np.array([0.0, 10.0])) / (np.pi * 8 / 10.0), 0.0,
                                   atol=1e-9)


def test_derivatives_by_finite_differences():
    for key in BASES:
        b = make_basis(*key, 5, 10.0)
        x, h = np.array([1.3, 4.7, 8.1]), 1e-5
        np.testing.assert_allclose(b.dphi(x), (b.phi(x + h) - b.phi(x - h)) / (2 * h),
                                   rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(b.d2phi(x), (b.dphi(x + h) - b.dphi(x - h)) / (2 * h),
                                   rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("key,n", [(k, 100) for k in sorted(BASES)]
                         + [(("clamped-clamped", "eigen"), 400)])
def test_integrals_match_quadrature_high_order(key, n):
    """High order: the closed forms (and a stable evaluation) hold up to several hundred
    terms; the quadrature uses enough points (3n, 6n for the cosine set whose arguments
    run twice as fast) to resolve the fastest products."""
    b = make_basis(*key, n, 37.0)
    Mq, Kq = _quad(b, m=(6 if key[1] == "cosine" else 3) * n)
    assert np.all(np.isfinite(Mq)) and np.all(np.isfinite(Kq))
    dm = np.sqrt(np.abs(np.diag(Mq)))
    dk = np.sqrt(np.abs(np.diag(Kq)))
    np.testing.assert_allclose(b.mass_integrals() / np.outer(dm, dm), Mq / np.outer(dm, dm),
                               rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.stiffness_integrals() / np.outer(dk, dk),
                               Kq / np.outer(dk, dk), rtol=0, atol=1e-10)
