"""Native bridge FMUs against the pythonfmu bridge, against closed forms, and their FMI
behaviour.

Why not 1e-12 against the pythonfmu FMU everywhere: the pythonfmu bridge discretizes all
modes with one numpy matrix exponential of the stack of mode matrices, with one scaling
2^-s set by the stiffest mode, so every mode's one-step map carries a relative rounding
error of about 2^s eps (s = 7 at n = 3, 16..19 at n = 50) that accumulates over the steps;
for the cosine basis its LAPACK eigenvectors are also only good to ~4e-12 at n = 50. Its
deflection under a constant force is 1e-12 (n = 3) and 2e-8..1e-7 (n = 50) off the closed
form. The native bridge runs the same algorithm with the exponential in long double and
the exact cosine eigenpairs. So:

1. the native bridge agrees to 1e-12 with the pythonfmu bridge's own code run with those
   two kernels evaluated accurately (``run_model_class(..., accurate=True)``);
2. its difference to the pythonfmu FMU is no larger than the pythonfmu FMU's distance to
   that accurate evaluation (+1e-12): what remains is the pythonfmu FMU's rounding;
3. at n = 3 the native and the pythonfmu FMU agree to 1e-12 in every deflection channel;
4. the native bridge alone matches the closed form under a constant force.
"""

from __future__ import annotations

import ctypes
import math

import mpmath as mp
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_helpers import Slave
from native_helpers import (
    Pair,
    bridge_schedule,
    bridge_structure_of,
    fmu_pair,
    peak_relative,
    run_model_class,
    run_schedule,
)

pytestmark = pytest.mark.fmu

BASES = [("clamped-clamped", "cosine"), ("clamped-clamped", "eigen"),
         ("simply-supported", "sine"), ("simply-supported", "eigen")]
CONFIGS = [(n, s, b) for n in (3, 50) for s, b in BASES]


@pytest.fixture(scope="session")
def bridge_folder(tmp_path_factory):
    return tmp_path_factory.mktemp("native_bridges")


def _params(rng):
    return {"L": float(rng.uniform(20, 60)), "rho": float(rng.uniform(500, 5000)),
            "EI": float(10 ** rng.uniform(8, 10)), "zeta": float(rng.uniform(0, 0.05)),
            "convective": bool(rng.integers(2))}


@pytest.mark.parametrize("n, support, basis", CONFIGS)
def test_native_bridge_agrees_with_pythonfmu_within_its_rounding(bridge_folder, n, support,
                                                                 basis):
    from vbfmu.fmu.registry import BRIDGE_MODEL

    st = bridge_structure_of(n, support, basis)
    paths = fmu_pair(st, bridge_folder)
    rng = np.random.default_rng(100 + n + len(basis))
    params = _params(rng)
    start, sched = bridge_schedule(rng, params["L"], float(rng.uniform(10, 30)))
    pair = Pair(paths, params | start, name=f"br{n}{basis}")
    try:
        py = run_schedule(pair.py, sched)
        na = run_schedule(pair.na, sched)
        names = pair.outputs
    finally:
        pair.close()
    # the pythonfmu FMU is its model class: the same numbers in process
    ref = run_model_class(BRIDGE_MODEL, st, params | start, sched)
    assert np.array_equal(ref, py)
    acc = run_model_class(BRIDGE_MODEL, st, params | start, sched, accurate=True)
    d_acc = peak_relative(acc, na, names)
    print(f"\n{support}/{basis} n={n}: native vs accurate max {d_acc.max():.1e}, native vs "
          f"pythonfmu max {peak_relative(py, na, names).max():.1e} (pythonfmu's own "
          f"{peak_relative(py, acc, names).max():.1e})")
    # der_wd (w'' along the contact) of the dense cosine basis is a difference of large
    # modal terms (-lam eta against V^T phi F of the quasi-static high modes): its
    # summation order alone moves it by ~2e-12 of its peak at n = 50
    lim = np.array([5e-12 if basis == "cosine" and n > 3 and nm.startswith("der_wd")
                    else 1e-12 for nm in names])
    bad = {names[i]: f"{d_acc[i]:.1e}" for i in np.flatnonzero(d_acc > lim)}
    assert not bad, f"native vs the accurate evaluation of the pythonfmu code: {bad}"
    diff = peak_relative(py, na, names)
    own = peak_relative(py, acc, names)   # the pythonfmu FMU's own rounding error
    tol = 1e-12 + 1.5 * own
    bad = {names[i]: (f"{diff[i]:.1e}", f"{own[i]:.1e}") for i in np.flatnonzero(diff > tol)}
    assert not bad, f"native vs pythonfmu (diff, pythonfmu's own error): {bad}"
    if n == 3:   # there the reference is good to 1e-12 in every deflection channel
        defl = [i for i, nm in enumerate(names) if not nm.startswith("q")]
        assert diff[defl].max() <= 1e-12


def _exact_static(n, support, basis, L, rho, EI, x1, F, times):
    """q(t) and w(L/2, t) of the bridge at rest under a constant force F at x1 (zeta = 0):
    eta_i = Q_i / lam_i (1 - cos(omega_i t)) in the mass-normalized modes, 30 digits."""
    from vbfmu.fmu.native.generate import cosine_modes

    # the textbook clamped form cancels like cosh(beta L) ~ 1e69 at n = 50: 120 digits
    mp.mp.dps = 120 if basis == "eigen" and support == "clamped-clamped" else 30
    L, rho, EI, x1 = (mp.mpf(v) for v in (L, rho, EI, x1))
    k = range(1, n + 1)
    if basis == "cosine":
        lamh, Vh = cosine_modes(n)
        a = [2 * mp.pi * i / L for i in k]
        phi = lambda x: [1 - mp.cos(ai * x) for ai in a]  # noqa: E731
        V = mp.matrix([[mp.mpf(x) for x in row] for row in Vh]) / mp.sqrt(rho * L)
        lam = [mp.mpf(x) * EI / (rho * L**4) for x in lamh]
    elif support == "simply-supported":
        b = [mp.pi * i / L for i in k]
        phi = lambda x: [mp.sin(bi * x) for bi in b]  # noqa: E731
        V = mp.eye(n) / mp.sqrt(rho * L / 2)
        lam = [EI * bi**4 / rho for bi in b]
    else:
        lams = []
        for i in k:   # cos(l) cosh(l) = 1
            lams.append(mp.findroot(lambda x: mp.cos(x) - mp.sech(x), (i + 0.5) * mp.pi))
        beta = [li / L for li in lams]
        sig = [(mp.cosh(li) - mp.cos(li)) / (mp.sinh(li) - mp.sin(li)) for li in lams]

        def phi(x):
            return [mp.cosh(bi * x) - mp.cos(bi * x) - si * (mp.sinh(bi * x) - mp.sin(bi * x))
                    for bi, si in zip(beta, sig, strict=True)]
        V = mp.eye(n) / mp.sqrt(rho * L)
        lam = [EI * bi**4 / rho for bi in beta]
    Q = V.T * mp.matrix([-F * p for p in phi(x1)])
    pm = phi(L / 2)
    out = []
    for t in times:
        eta = mp.matrix([Q[i] / lam[i] * (1 - mp.cos(mp.sqrt(lam[i]) * t)) for i in range(n)])
        q = V * eta
        out.append([float(x) for x in q] + [float(sum(p * x for p, x in zip(pm, q, strict=True)))])
    return np.array(out)


@pytest.mark.parametrize("n, support, basis", CONFIGS)
def test_native_bridge_against_the_closed_form_under_a_constant_force(bridge_folder, n,
                                                                      support, basis):
    st = bridge_structure_of(n, support, basis)
    L, rho, EI, x1, F = 30.0, 2000.0, 5e9, 7.3, 1e4
    s = Slave(fmu_pair(st, bridge_folder)[1], f"cf{n}{basis}",
              {"L": L, "rho": rho, "EI": EI, "x_1": x1, "x_2": -5.0, "F_1": F})
    try:
        names = [f"q{i}" for i in range(1, n + 1)] + ["w_mid"]
        got, times = [], []
        for k in range(300):
            s.fmu.doStep(k * 1e-3, 1e-3)
            if k % 30 == 29:
                got.append(s.get(names))
                times.append((k + 1) * 1e-3)
    finally:
        s.close()
    ex = _exact_static(n, support, basis, L, rho, EI, x1, F, times)
    got = np.array(got)
    py = Slave(fmu_pair(st, bridge_folder)[0], f"cfpy{n}{basis}",
               {"L": L, "rho": rho, "EI": EI, "x_1": x1, "x_2": -5.0, "F_1": F})
    try:   # the pythonfmu FMU, for the record
        rec = []
        for k in range(300):
            py.fmu.doStep(k * 1e-3, 1e-3)
            if k % 30 == 29:
                rec.append(py.get(names))
    finally:
        py.close()
    rec = np.array(rec)
    print(f"\nconstant force {support}/{basis} n={n}: w_mid error native "
          f"{np.abs(got[:, -1] - ex[:, -1]).max() / np.abs(ex[:, -1]).max():.1e}, pythonfmu "
          f"{np.abs(rec[:, -1] - ex[:, -1]).max() / np.abs(ex[:, -1]).max():.1e}")
    err_w = np.abs(got[:, -1] - ex[:, -1]).max() / np.abs(ex[:, -1]).max()
    err_q = np.abs(got[:, :-1] - ex[:, :-1]).max() / np.abs(ex[:, :-1]).max()
    assert err_w <= (1e-13 if n == 3 else 1e-10), err_w
    assert err_q <= (1e-13 if n == 3 else 1e-10), err_q


def _native(folder, n=3, support="clamped-clamped", basis="eigen", name="b", start=None,
            init=True):
    return Slave(fmu_pair(bridge_structure_of(n, support, basis), folder)[1], name,
                 start or {}, init=init)


def raw(s, fn, *args):
    return s.fmu._functions[fn](s.fmu.component, *args)


def _d(s, names, order):
    return np.array(s.fmu.getRealOutputDerivatives([s.vr[x] for x in names],
                                                   [order] * len(names)))


@pytest.mark.parametrize("convective", [False, True])
@pytest.mark.parametrize("basis", ["cosine", "eigen"])
def test_output_derivatives_are_rate_outputs_and_finite_differences(bridge_folder, convective,
                                                                    basis):
    s = _native(bridge_folder, basis=basis, name=f"od{basis}{convective}",
                start={"L": 30.0, "rho": 2000.0, "EI": 5e9, "zeta": 0.02,
                       "convective": convective, "x_1": 9.0, "x_2": 4.5, "v_1": 20.0,
                       "v_2": 20.0, "F_1": 2e4, "der_F_1": 3e4, "der2_F_1": -5e4,
                       "F_2": 1e4, "der_F_2": -1e4})
    try:
        for k in range(100):        # let the bridge move
            s.fmu.doStep(k * 1e-4, 1e-4)
        h = 1e-5
        rows = []
        for k in range(3):
            if k:
                s.fmu.doStep(0.01 + (k - 1) * h, h)
            out = s.get(["w_1", "wd_1", "der_w_1", "der_wd_1", "q1", "qd1", "w_mid"])
            d1 = _d(s, ["w_1", "wd_1", "der_w_1", "der_wd_1", "q1", "qd1", "w_mid", "w_2"], 1)
            d2 = _d(s, ["w_1", "wd_1", "der_w_1", "q1", "qd1", "w_mid"], 2)
            assert d1[0] == out[2] and d1[1] == out[3] and d1[4] == out[5]   # bit for bit
            rows.append((out, d1, d2))
        (o0, a0, b0), (o1, a1, b1), (o2, a2, b2) = rows
        fd = lambda x0, x2: (x2 - x0) / (2 * h)  # noqa: E731
        scale = np.abs(a1[:7]) + 1e-300
        # order 1 of every output against the central difference of the output
        assert np.allclose(fd(o0, o2), a1[:7], rtol=2e-5, atol=0), fd(o0, o2) / a1[:7] - 1
        # order 2: central difference of the order-1 values
        fd2 = fd(np.array([a0[0], a0[1], a0[2], a0[4], a0[5], a0[6]]),
                 np.array([a2[0], a2[1], a2[2], a2[4], a2[5], a2[6]]))
        assert np.allclose(fd2, b1, rtol=1e-4, atol=0), fd2 / b1 - 1
        assert scale.all()
        with pytest.raises(FMICallException):      # needs the fourth derivative of q
            s.fmu.getRealOutputDerivatives([s.vr["der_wd_1"]], [2])
        assert any("der_wd_1: not available" in m[2] for m in s.messages)
    finally:
        s.close()


def test_bridge_state_round_trip_two_instances_and_reset(bridge_folder):
    start = {"L": 25.0, "EI": 2e9, "zeta": 0.01, "x_1": 1.0, "x_2": -3.5, "v_1": 15.0,
             "v_2": 15.0, "F_1": 3e4, "F_2": 2e4}
    sched = [(k * 1e-3, 1e-3, {"der_F_1": 1e3 * math.cos(k * 1e-3)}) for k in range(400)]
    a = _native(bridge_folder, n=50, support="simply-supported", basis="sine", name="sa",
                start=start)
    b = _native(bridge_folder, n=50, support="simply-supported", basis="sine", name="sb",
                start=start | {"EI": 9e9})
    try:
        run_schedule(a, sched[:100])
        st = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(st)
        one = run_schedule(a, sched[100:])
        a.fmu.setFMUstate(st)
        a.fmu.freeFMUstate(st)
        assert np.array_equal(run_schedule(a, sched[100:]), one)
        # the other instance, other parameters, takes the serialized state over
        st2 = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(st2)
        b.fmu.freeFMUstate(st2)
        assert np.array_equal(run_schedule(b, sched[100:]), one)
        # reset: a fresh start with the same parameters repeats the run
        a.fmu.reset()
        a.fmu.setupExperiment(startTime=0.0)
        a.fmu.enterInitializationMode()
        a.set(start)
        a.fmu.exitInitializationMode()
        first = run_schedule(a, sched[:100])
        a.fmu.reset()
        a.fmu.setupExperiment(startTime=0.0)
        a.fmu.enterInitializationMode()
        a.set(start)
        a.fmu.exitInitializationMode()
        assert np.array_equal(run_schedule(a, sched[:100]), first)
    finally:
        a.close()
        b.close()


def test_bridge_outputs_do_not_follow_inputs_after_initialization(bridge_folder):
    s = _native(bridge_folder, name="noft", start={"x_1": 3.0, "F_1": 1e4})
    try:
        before = s.get(["w_1", "der_wd_1"])
        s.set({"x_1": 9.0, "F_1": 5e4})        # no direct feedthrough: unchanged
        assert np.array_equal(s.get(["w_1", "der_wd_1"]), before)
        s.fmu.doStep(0.0, 1e-3)
        assert s.get(["w_1"])[0] != before[0]
    finally:
        s.close()


@pytest.mark.parametrize("name, value, words", [
    ("zeta", 1.0, "parameter zeta = 1 must be in [0, 1) (modal damping ratio)"),
    ("EI", 0.0, "parameter EI = 0 must be > 0 (bending stiffness [N m2])"),
    ("L", -30.0, "parameter L = -30 must be > 0 (span [m])"),
    ("rho", math.nan, "parameter rho = nan is not finite"),
])
def test_bad_bridge_parameter_is_fmi2error_naming_it(bridge_folder, name, value, words):
    from fmpy.fmi2 import fmi2Error

    for which, status in ((1, fmi2Error), (0, None)):
        path = fmu_pair(bridge_structure_of(3, "clamped-clamped", "eigen"), bridge_folder)[which]
        s = Slave(path, f"bad{which}{name}", {name: value}, init=False)
        try:
            res = raw(s, "fmi2ExitInitializationMode")
            assert res == status if status is not None else res >= fmi2Error
            assert any(m[2] == words for m in s.messages), s.messages
        finally:
            s.fmu.freeInstance()


def test_bridge_non_finite_input_is_discarded(bridge_folder):
    from fmpy.fmi2 import fmi2Discard

    s = _native(bridge_folder, name="bnan", start={"x_1": 2.0, "v_1": 10.0, "F_1": 1e4})
    try:
        s.fmu.doStep(0.0, 1e-3)
        names = ["w_1", "q1", "qd2", "w_mid"]
        before = s.get(names)
        s.set({"der_F_2": math.inf})
        assert raw(s, "fmi2DoStep", ctypes.c_double(1e-3), ctypes.c_double(1e-3), 1) \
            == fmi2Discard
        assert np.array_equal(s.get(names), before)
        assert any("non-finite input der_F_2 = inf; state unchanged" in m[2]
                   for m in s.messages)
        s.set({"der_F_2": 0.0})
        s.fmu.doStep(1e-3, 1e-3)
    finally:
        s.close()


def test_set_real_input_derivatives_of_positions_and_forces(bridge_folder):
    """x_j's rate is the input v_j; F_j's rates are der_F_j and der2_F_j."""
    start = {"x_1": 2.0, "x_2": -2.5, "F_1": 1e4, "F_2": 2e4}
    a = _native(bridge_folder, name="ida", start=start)
    b = _native(bridge_folder, name="idb", start=start)
    try:
        a.set({"v_1": 12.0, "v_2": 12.0, "der_F_1": 3e3, "der2_F_1": -1e3, "der_F_2": 50.0})
        b.fmu.setRealInputDerivatives([b.vr[x] for x in ("x_1", "x_2", "F_1", "F_1", "F_2")],
                                      [1, 1, 1, 2, 1], [12.0, 12.0, 3e3, -1e3, 50.0])
        names = ["w_1", "wd_2", "der_wd_1", "q2", "qd3", "v_1", "der2_F_1"]
        for k in range(100):
            a.fmu.doStep(k * 1e-3, 1e-3)
            b.fmu.doStep(k * 1e-3, 1e-3)
            assert np.array_equal(a.get(names), b.get(names))
        with pytest.raises(FMICallException):
            b.fmu.setRealInputDerivatives([b.vr["x_1"]], [2], [1.0])
        assert any("x_1 has no derivative of order 2" in m[2] for m in b.messages)
    finally:
        a.close()
        b.close()


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # the pythonfmu FMU's overflow
def test_native_bridge_shares_two_defects_of_the_pythonfmu_bridge(bridge_folder):
    """Reported, not fixed (the physics must stay the pythonfmu FMU's): (1) clamped-clamped
    eigen basis, a contact more than ~709 / beta_n before the span: exp overflows in the
    modal-force rows before the off-span mask multiplies them by 0, the state becomes
    NaN and doStep still returns OK; (2) two contacts entering (or leaving) the span at
    the same instant inside a step: a zero-length substep, ZeroDivisionError, fmi2Discard.
    The native bridge does the same (in (1) only the overflowing modes are NaN, the
    pythonfmu FMU's dense modal map spreads NaN to all); fix both sides together."""
    from fmpy.fmi2 import fmi2Discard, fmi2OK

    cases = [((50, "clamped-clamped", "eigen"), {"x_1": 10.0, "x_2": -150.0, "v_1": 10.0,
                                                 "v_2": 10.0, "F_1": 1e4, "F_2": 1e4}),
             ((3, "simply-supported", "sine"), {"x_1": -0.005, "x_2": -0.005, "v_1": 10.0,
                                               "v_2": 10.0, "F_1": 1e4})]
    results = []
    for (n, support, basis), start in cases:
        pair = Pair(fmu_pair(bridge_structure_of(n, support, basis), bridge_folder),
                    start | {"L": 30.0, "rho": 2000.0, "EI": 5e9}, name=f"defect{n}")
        try:
            s1, s2 = raw(pair.py, "fmi2DoStep", 0.0, 1e-3, 1), raw(pair.na, "fmi2DoStep", 0.0,
                                                                   1e-3, 1)
            a, b = pair.get()
            iw = [pair.outputs.index("w_1"), pair.outputs.index("w_mid")]
            results.append((s1, s2, np.isnan(a[iw]).all(), np.isnan(b[iw]).all(),
                            pair.na.messages[-1][2] if pair.na.messages else ""))
        finally:
            pair.close()
    (s1, s2, nan_py, nan_na, _), (t1, t2, _, _, words) = results
    assert s1 == s2 == fmi2OK and nan_py and nan_na
    assert t1 == t2 == fmi2Discard and words.endswith("failed: float division by zero")
