"""The numpy-only integrators the FMUs use, against scipy (an independent implementation)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.integrate import solve_ivp

from vbfmu.physics.integrators import (
    expm,
    lti_state_matrices,
    poly_input_propagator,
    quadratic_rates,
)


@pytest.mark.parametrize("scale", [1e-6, 0.1, 1.0, 30.0])
def test_expm_matches_scipy(scale):
    rng = np.random.default_rng(1)
    A = rng.normal(size=(7, 7)) * scale
    R = sl.expm(A)
    assert np.abs(expm(A) - R).max() <= 1e-12 * np.abs(R).max()


def test_expm_of_a_stiff_stable_matrix_matches_scipy():
    """Norm ~1e4 but decaying (a stiff oscillator step): many squarings."""
    rng = np.random.default_rng(3)
    X = rng.normal(size=(6, 6))
    A = -(X @ X.T) * 1e3 + (X - X.T) * 1e3
    R = sl.expm(A * 1e-3)
    assert np.abs(expm(A * 1e-3) - R).max() <= 1e-12 * max(np.abs(R).max(), 1e-300) + 1e-15


def test_expm_of_a_stack_and_of_known_cases():
    rng = np.random.default_rng(2)
    S = rng.normal(size=(5, 4, 4)) * 3
    E = expm(S)
    for a, e in zip(S, E, strict=True):
        r = sl.expm(a)
        assert np.abs(e - r).max() <= 1e-12 * np.abs(r).max()
    w, t = 2.0, 0.7  # rotation generator: exp([[0, w], [-w, 0]] t)
    R = expm(np.array([[0.0, w], [-w, 0.0]]) * t)
    c, s = np.cos(w * t), np.sin(w * t)
    assert np.allclose(R, [[c, s], [-s, c]], rtol=0, atol=1e-15)
    with pytest.raises(ValueError):
        expm(np.array([[np.nan]]))


def test_poly_input_step_is_exact_for_quadratic_inputs():
    """Damped 2-DOF oscillator driven by p(t) = p0 + p1 t + p2 t^2/2: one exact step vs
    a tight solve_ivp."""
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    C = np.array([[0.4, -0.1], [-0.1, 0.2]])
    K = np.array([[50.0, -10.0], [-10.0, 30.0]])
    A, Minv = lti_state_matrices(M, C, K)
    B = np.vstack([np.zeros((2, 2)), Minv])
    p0, p1, p2 = np.array([1.0, -2.0]), np.array([0.5, 3.0]), np.array([-4.0, 1.0])
    z0, h = np.array([0.1, -0.2, 0.3, 0.05]), 0.37
    Phi, G = poly_input_propagator(A, B, h, order=2)
    z1 = Phi @ z0 + G[0] @ p0 + G[1] @ p1 + G[2] @ p2
    sol = solve_ivp(lambda t, z: A @ z + B @ (p0 + p1 * t + p2 * t * t / 2), (0, h), z0,
                    method="DOP853", rtol=1e-13, atol=1e-15)
    assert np.allclose(z1, sol.y[:, -1], rtol=1e-11, atol=1e-13)


def test_quadratic_rates_reproduce_a_quadratic():
    h = 0.3
    f = lambda t: 2.0 - 1.5 * t + 0.7 * t * t
    p0, p1, p2 = quadratic_rates(f(0.0), f(h / 2), f(h), h)
    for t in (0.0, 0.1, 0.25, h):
        assert p0 + p1 * t + p2 * t * t / 2 == pytest.approx(f(t), rel=1e-13)
