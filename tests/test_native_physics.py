"""The Python-side defects the native backend's author found, fixed in the one physics
(and in the C kernels, tested against it in test_native_bridge.py): the stacked matrix
exponential, the bridge's per-mode map, the cosine basis' eigenpairs, a clamped
eigenfunction far off the span, two contacts crossing a support at once, and fmpy's
process-wide logger proxy. Truth: closed forms and mpmath, not the code under test."""

from __future__ import annotations

import gc

import mpmath as mp
import numpy as np
import pytest
from mp_oracles import cosine_secular_modes_mp

from vbfmu.physics.basis import cosine_secular_modes, make_basis
from vbfmu.physics.bridge import Bridge, BridgeParams, generalized_eigh
from vbfmu.physics.bridge_step import BridgeStepper
from vbfmu.physics.integrators import expm


def test_a_stack_is_exponentiated_as_each_matrix_alone():
    """One scaling per matrix: a soft matrix in a stack with a stiff one is as accurate
    as alone (bit for bit the same algorithm)."""
    rng = np.random.default_rng(1)
    A = rng.normal(size=(4, 4))
    stack = np.stack([1e-3 * A, A, 300.0 * A, np.zeros((4, 4))])
    E = expm(stack)
    for i in range(len(stack)):
        assert np.array_equal(E[i], expm(stack[i]))


def _exact_mode_map(w2: float, c: float, hs: float):
    """[Phi | W] of one mode in 50 digits (the augmented exponential and the rates of the
    quadratic through the samples)."""
    with mp.workdps(50):
        w2, c, h = mp.mpf(w2), mp.mpf(c), mp.mpf(hs)
        A = mp.matrix([[0, 1, 0, 0, 0], [-w2, -c, 1, 0, 0], [0, 0, 0, 1, 0],
                       [0, 0, 0, 0, 1], [0, 0, 0, 0, 0]]) * h
        E = mp.expm(A)
        R = mp.matrix([[1, 0, 0], [-3 / h, 4 / h, -1 / h],
                       [4 / h**2, -8 / h**2, 4 / h**2]])
        T = np.zeros((2, 5))
        for s in range(2):
            T[s, 0], T[s, 1] = float(E[s, 0]), float(E[s, 1])
            for k in range(3):
                T[s, 2 + k] = float(mp.fsum(R[r, k] * E[s, 2 + r] for r in range(3)))
    return T


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_the_modal_map_is_accurate_for_soft_and_stiff_modes(zeta):
    """In the energy norm ([omega eta, eta']) every mode's map is good to ~eps omega hs,
    from omega hs = 1e-3 to 200 (it was 1e-8 at 40 and 4e-5 at 200)."""
    hs = 1e-3
    wh = np.array([1e-3, 0.1, 1.0, 10.0, 43.0, 200.0])
    w = wh / hs
    st = BridgeStepper.__new__(BridgeStepper)      # only the modes and the cache
    st.n = len(w)
    st.modes = type("M", (), {"omega2": w * w, "two_zeta_omega": 2 * zeta * w})()
    st._maps, st.CACHE = {}, 4
    T = st.modal_map(hs)
    for i, wi in enumerate(w):
        ex = _exact_mode_map(wi * wi, 2 * zeta * wi, hs)
        D = np.diag([wi, 1.0])
        for blk in (slice(0, 2), slice(2, 5)):
            got = D @ T[i][:, blk] @ (np.linalg.inv(D) if blk.start == 0 else np.eye(3))
            ref = D @ ex[:, blk] @ (np.linalg.inv(D) if blk.start == 0 else np.eye(3))
            err = np.abs(got - ref).max() / np.abs(ref).max()
            assert err <= 4e-16 * max(1.0, wh[i]) + 1e-15, (wh[i], blk, err)


def _oracle(n):
    """The secular equation solved by bisection in 50 digits."""
    with mp.workdps(50):
        mus, cols = cosine_secular_modes_mp(n)
        return (np.array([float(2 * mu) for mu in mus]),
                np.array([[float(x) for x in c] for c in cols]).T)


@pytest.mark.parametrize("n", [1, 3, 12, 50])
def test_cosine_modes_are_exact_to_rounding(n):
    lam, V = cosine_secular_modes(n)
    lo, Vo = _oracle(n)
    assert np.all(np.diff(lam) > 0)
    assert np.abs(lam / lo - 1).max() <= 2e-15
    assert (np.abs(V - Vo) / np.abs(Vo).max(axis=0)).max() <= 4e-15
    M = np.ones((n, n)) + 0.5 * np.eye(n)
    assert np.abs(V.T @ M @ V - np.eye(n)).max() <= 4 * n * 1.2e-16
    # LAPACK on the graded Cholesky form: close, but only to ~1e-11 at n = 50
    b = make_basis("clamped-clamped", "cosine", n, 1.0)
    lam2, _ = generalized_eigh(b.stiffness_integrals(), b.mass_integrals())
    assert np.allclose(lam, lam2, rtol=1e-9, atol=0)


def test_the_bridge_uses_the_exact_cosine_modes_scaled():
    p = BridgeParams(L=37.0, rho=1300.0, EI=2e9, n=7, support="clamped-clamped",
                     basis="cosine", zeta=0.02)
    m = Bridge(p).modes
    lam, V = cosine_secular_modes(7)
    assert np.array_equal(m.omega2, lam * (p.EI / (p.rho * p.L**4)))
    b = Bridge(p)
    assert np.abs(m.V.T @ b.M @ m.V - np.eye(7)).max() <= 1e-14
    K = m.V.T @ b.K @ m.V
    assert np.allclose(np.diag(K), m.omega2, rtol=1e-14, atol=0)


def test_a_contact_far_before_a_clamped_eigen_span_gives_finite_steps_and_outputs():
    import warnings

    b = Bridge(BridgeParams(L=30.0, rho=2000.0, EI=5e9, n=50, support="clamped-clamped",
                            basis="eigen"))
    st = BridgeStepper(b, 2)
    u = np.array([10.0, -150.0, 10.0, 10.0, 1e4, 1e4, 0.0, 0.0, 0.0, 0.0])
    near = u.copy()
    near[1] = -1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")              # no overflow anywhere
        eta = st.step(np.zeros((50, 2)), u, 1e-3)
        out = st.outputs(eta, u)
    assert np.isfinite(eta).all() and all(np.isfinite(v).all() for v in out.values())
    assert np.array_equal(eta, st.step(np.zeros((50, 2)), near, 1e-3))


def test_two_contacts_crossing_a_support_together_make_one_cut():
    b = Bridge(BridgeParams(L=30.0, rho=2000.0, EI=5e9, n=3, support="simply-supported",
                            basis="sine"))
    st = BridgeStepper(b, 2)
    subs = st.substeps([-0.005, -0.005], [10.0, 10.0], 1e-3)
    assert all(hs > 0 for _, hs in subs)
    assert sum(hs for _, hs in subs) == pytest.approx(1e-3, rel=1e-15)
    assert len({round(a, 15) for a, _ in subs}) == len(subs) == 2
    u = np.array([-0.005, -0.005, 10.0, 10.0, 1e4, 2.5e4, 0.0, 0.0, 0.0, 0.0])
    one = np.array([-0.005, -50.0, 10.0, 10.0, 3.5e4, 0.0, 0.0, 0.0, 0.0, 0.0])
    eta = st.step(np.zeros((3, 2)), u, 1e-3)
    assert np.allclose(eta, st.step(np.zeros((3, 2)), one, 1e-3), rtol=1e-13, atol=0)


@pytest.mark.fmu
def test_fmu_slaves_leave_fmpy_logger_proxy_on_a_live_callback(seed_vehicle_fmu):
    """fmpy formats FMU messages in one process-wide native proxy that calls ONE Python
    callback. An FmuSlave once installed its own there and freed it on close: the next
    message of any other FMU called freed memory. Now every FMU's messages go through one
    callback that lives as long as the process, to the instance that logged them."""
    from fmpy.fmi2 import fmi2Error

    from vbfmu.cosim.slave import FmuSlave
    from vbfmu.errors import FmuCallError

    sc, path = seed_vehicle_fmu
    keep = FmuSlave(path, "keep")
    try:
        for k in range(3):                          # created and freed: callbacks gone
            with FmuSlave(path, f"gone{k}") as s:
                s.setup(0.0, {})
            del s
            gc.collect()
        keep.setup(0.0, {"m": -1.0})
        with pytest.raises(FmuCallError):
            keep.exit_initialization()              # logs through the proxy: no crash
        msgs = [m for st, m in keep._log if st >= fmi2Error]
        assert any("parameter m = -1.0 must be > 0" in m for m in msgs), keep._log
    finally:
        keep.close()
