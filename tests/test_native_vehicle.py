"""Native vehicle FMUs against the pythonfmu FMUs, and their FMI behaviour.

Agreement norm (here and in the other test_native_* files): per output channel, the
largest difference over all communication points divided by the channel's peak |value|
in the pythonfmu run (``native_helpers.peak_relative``).
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_helpers import Slave
from native_helpers import Pair, fmu_pair, smooth_signal, step_sizes, vehicle_structure_of

pytestmark = pytest.mark.fmu

#: physical parameter ranges of the random sets (inside the schema's bounds)
RANGES = {
    "rigid_2dof": {"m": (1500, 3500), "I": (200, 2000), "a": (2, 5), "k1": (2e5, 8e5),
                   "k2": (2e5, 8e5), "c1": (1e3, 8e3), "c2": (1e3, 8e3)},
    "quarter_car": {"ms": (200, 500), "mu": (25, 60), "ks": (1e4, 4e4), "cs": (500, 3000),
                    "kt": (1e5, 3e5), "ct": (0, 200)},
}
DOFS = {"rigid_2dof": ("y1", "y2"), "quarter_car": ("zu", "zs")}


@pytest.fixture(scope="session")
def vehicle_pairs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("native_vehicles")
    return {vt: fmu_pair(vehicle_structure_of(vt), folder) for vt in RANGES}


def random_start(vtype, rng):
    p = {k: float(rng.uniform(*r)) for k, r in RANGES[vtype].items()}
    p.update(speed=float(rng.uniform(5, 30)), x_ref0=float(rng.uniform(-5, 5)),
             gravity=bool(rng.integers(2)))
    for d in DOFS[vtype]:
        p[f"{d}_0"] = float(rng.uniform(-0.02, 0.02))
        p[f"{d}_dot_0"] = float(rng.uniform(-0.3, 0.3))
    return p


def drive(pair, nc, rng, nsteps=1500, impulse_at=(400, 700)):
    """Random smooth ground inputs with rates and second rates (not set at every step),
    an impulse set once and reset, another one held, variable steps; both FMUs' outputs
    after every step."""
    sig = [(smooth_signal(rng, amp=0.02), smooth_signal(rng, amp=0.05)) for _ in range(nc)]
    ts, hs = step_sizes(rng, nsteps)
    A, B = [], []
    for k, (t, h) in enumerate(zip(ts, hs, strict=True)):
        vals = {}
        for j, (fw, fwd) in enumerate(sig, start=1):
            w, dw, d2w = fw(t)
            wd, dwd, d2wd = fwd(t)
            vals.update({f"w_{j}": w, f"wd_{j}": dw + 0.3 * wd, f"der_w_{j}": dw,
                         f"der_wd_{j}": d2w + 0.3 * dwd, f"der2_w_{j}": d2w,
                         f"der2_wd_{j}": d2wd})
        if k == impulse_at[0]:
            vals["impulse_1"] = 150.0
        if k == impulse_at[0] + 1:
            vals["impulse_1"] = 0.0
        if k >= impulse_at[1]:
            vals[f"impulse_{nc}"] = -80.0     # held: applied once
        if k % 5 != 2:                         # otherwise the inputs continue along
            pair.set(vals)                     # their polynomials
        pair.step(t, h)                        # fmpy raises on an error status
        a, b = pair.get()
        A.append(a)
        B.append(b)
    return np.array(A), np.array(B)


@pytest.mark.parametrize("vtype", sorted(RANGES))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_native_vehicle_agrees_with_pythonfmu_step_by_step(vehicle_pairs, vtype, seed):
    from native_helpers import peak_relative

    rng = np.random.default_rng(seed)
    start = random_start(vtype, rng)
    pair = Pair(vehicle_pairs[vtype], start, name=f"{vtype}{seed}")
    try:
        nc = sum(1 for o in pair.outputs if o.startswith("F_"))
        a0, b0 = pair.get()                      # after initialization, before a step
        assert np.array_equal(np.isnan(a0), np.isnan(b0))
        assert peak_relative(a0[None], b0[None]).max() <= 1e-13
        A, B = drive(pair, nc, rng)
    finally:
        pair.close()
    d = peak_relative(A, B)
    worst = pair.outputs[int(np.argmax(d))]
    print(f"\n{vtype} seed {seed}: max {d.max():.1e} ({worst}), {len(A)} steps")
    assert d.max() <= 1e-12, f"{worst}: {d.max():.2e}"


def _native(vehicle_pairs, vtype="rigid_2dof", name="n", start=None, init=True):
    return Slave(vehicle_pairs[vtype][1], name, start or {}, init=init)


def _steps(s, n, t0=0.0, h=1e-3, values=None):
    out = []
    names = [v.name for v in s.md.modelVariables if v.causality == "output"]
    for k in range(n):
        if values:
            s.set(values(t0 + k * h))
        s.fmu.doStep(t0 + k * h, h)
        out.append(s.get(names))
    return np.array(out)


def _ground(t):
    return {"w_1": 0.01 * math.sin(5 * t), "wd_1": 0.05 * math.cos(5 * t),
            "w_2": 0.002 * t, "wd_2": 0.002}


def test_set_real_input_derivatives_is_setting_the_rate_inputs(vehicle_pairs):
    a = _native(vehicle_pairs, name="rates_a")
    b = _native(vehicle_pairs, name="rates_b")
    try:
        va, vb = a.vr, b.vr
        for k in range(200):
            t = k * 1e-3
            g = _ground(t)
            a.set(g | {"der_w_1": 0.05 * math.cos(5 * t), "der2_w_1": -0.25 * math.sin(5 * t),
                       "der_wd_1": -0.25 * math.sin(5 * t), "der2_wd_2": 0.7})
            b.set(g)
            b.fmu.setRealInputDerivatives(
                [vb["w_1"], vb["w_1"], vb["wd_1"], vb["wd_2"]], [1, 2, 1, 2],
                [0.05 * math.cos(5 * t), -0.25 * math.sin(5 * t), -0.25 * math.sin(5 * t), 0.7])
            a.fmu.doStep(t, 1e-3)
            b.fmu.doStep(t, 1e-3)
            names = ["F_1", "F_2", "der_F_1", "y1", "y2_dot", "der2_w_1", "der_w_1"]
            assert np.array_equal(a.get(names), b.get(names))
        assert va == vb
        # an input without rates, or an order above 2: fmi2Error naming the input
        with pytest.raises(FMICallException):
            b.fmu.setRealInputDerivatives([vb["impulse_1"]], [1], [1.0])
        with pytest.raises(FMICallException):
            b.fmu.setRealInputDerivatives([vb["w_1"]], [3], [1.0])
        assert any("impulse_1 has no derivative of order 1" in m[2] for m in b.messages)
    finally:
        a.close()
        b.close()


def raw(s, fn, *args):
    """Call the FMI function ``fn`` of slave ``s`` without fmpy's status check."""
    return s.fmu._functions[fn](s.fmu.component, *args)


def _output_derivatives(s, names, order):
    vrs = [s.vr[n] for n in names]
    return np.array(s.fmu.getRealOutputDerivatives(vrs, [order] * len(vrs)))


def test_output_derivatives_are_the_rate_outputs_and_finite_differences(vehicle_pairs):
    s = _native(vehicle_pairs, name="outder", start={"y1_dot_0": 0.4, "y2_0": 0.01})
    try:
        # polynomial ground inputs (value, rate, second rate) continuing by themselves
        s.set({"w_1": 0.01, "der_w_1": 0.2, "der2_w_1": -1.5, "wd_1": 0.2, "der_wd_1": -1.5,
               "w_2": -0.005, "der_w_2": 0.1, "wd_2": 0.1, "der2_wd_2": 3.0})
        h = 1e-5
        F, dF, d2F, u, ud, udd = [], [], [], [], [], []
        for k in range(3):
            if k:
                s.fmu.doStep((k - 1) * h, h)
            F.append(s.get(["F_1", "F_2"]))
            d1 = _output_derivatives(s, ["F_1", "F_2"], 1)
            assert np.array_equal(d1, s.get(["der_F_1", "der_F_2"]))   # bit for bit
            dF.append(d1)
            d2F.append(_output_derivatives(s, ["F_1", "F_2"], 2))
            assert np.array_equal(_output_derivatives(s, ["der_F_1", "der_F_2"], 1), d2F[-1])
            u.append(s.get(["y1", "y2"]))
            ud.append(_output_derivatives(s, ["y1", "y2"], 1))
            assert np.array_equal(ud[-1], s.get(["y1_dot", "y2_dot"]))
            udd.append(_output_derivatives(s, ["y1", "y2"], 2))
            assert np.array_equal(_output_derivatives(s, ["y1_dot", "y2_dot"], 1), udd[-1])
        F, dF, d2F, u = map(np.array, (F, dF, d2F, u))
        # central differences at the middle point, O(h^2)
        assert np.allclose((F[2] - F[0]) / (2 * h), dF[1], rtol=1e-6)
        assert np.allclose((dF[2] - dF[0]) / (2 * h), d2F[1], rtol=1e-6)
        assert np.allclose((u[2] - u[0]) / (2 * h), ud[1], rtol=1e-6)
        assert np.allclose((np.array(ud[2]) - ud[0]) / (2 * h), udd[1], rtol=1e-4)
        # d/dt of der_F (order 2 of der_F): differences of the second derivative
        d3 = _output_derivatives(s, ["der_F_1"], 2)
        assert np.isfinite(d3).all()
        speed = s.get(["v_1"])[0]
        assert _output_derivatives(s, ["x_1"], 1)[0] == speed
        assert _output_derivatives(s, ["x_1", "v_1"], 2).tolist() == [0.0, 0.0]
        with pytest.raises(FMICallException):
            s.fmu.getRealOutputDerivatives([s.vr["F_1"]], [3])
        with pytest.raises(FMICallException):
            s.fmu.getRealOutputDerivatives([s.vr["w_1"]], [1])
    finally:
        s.close()


def test_fmu_state_round_trip_is_bit_identical(vehicle_pairs):
    from fmpy.fmi2 import fmi2Byte

    s = _native(vehicle_pairs, name="state", start={"y1_0": 0.02, "gravity": True})
    fresh = _native(vehicle_pairs, name="state_fresh")
    try:
        _steps(s, 100, values=_ground)
        s.set({"impulse_2": 50.0})
        st = s.fmu.getFMUstate()
        first = _steps(s, 300, t0=0.1, values=_ground)
        s.fmu.setFMUstate(st)
        again = _steps(s, 300, t0=0.1, values=_ground)
        assert np.array_equal(first, again)
        # serialized into a fresh instance (other parameters, other time): identical
        blob = s.fmu.serializeFMUstate(st)
        s.fmu.freeFMUstate(st)
        size = ctypes.c_size_t()
        own = s.fmu.deSerializeFMUstate(blob)
        assert raw(s, "fmi2SerializedFMUstateSize", own, ctypes.byref(size)) == 0
        assert size.value == len(blob)
        s.fmu.freeFMUstate(own)
        st2 = fresh.fmu.deSerializeFMUstate(blob)
        fresh.fmu.setFMUstate(st2)
        fresh.fmu.freeFMUstate(st2)
        assert np.array_equal(_steps(fresh, 300, t0=0.1, values=_ground), first)
        # a corrupted state is refused
        bad = (fmi2Byte * len(blob)).from_buffer_copy(blob)
        bad[0] = 0
        with pytest.raises(FMICallException):
            fresh.fmu.deSerializeFMUstate(bytes(bad))
        with pytest.raises(FMICallException):
            fresh.fmu.deSerializeFMUstate(blob[:-8])
    finally:
        s.close()
        fresh.close()


def test_two_instances_are_independent(vehicle_pairs):
    one = _native(vehicle_pairs, name="solo", start={"m": 2000.0, "y1_0": 0.03})
    ref = _steps(one, 200, values=_ground)
    one.close()
    a = _native(vehicle_pairs, name="ia", start={"m": 2000.0, "y1_0": 0.03})
    b = _native(vehicle_pairs, name="ib", start={"m": 3000.0, "y2_dot_0": -0.5})
    try:
        names = [v.name for v in a.md.modelVariables if v.causality == "output"]
        out = []
        for k in range(200):
            t = k * 1e-3
            b.set({"w_1": 0.3, "impulse_1": float(k)})
            b.fmu.doStep(t, 1e-3)
            a.set(_ground(t))
            a.fmu.doStep(t, 1e-3)
            out.append(a.get(names))
        assert np.array_equal(np.array(out), ref)
    finally:
        a.close()
        b.close()


def test_reset_returns_to_the_instantiated_state(vehicle_pairs):
    s = _native(vehicle_pairs, name="reset", start={"k1": 3e5, "y1_0": 0.01})
    try:
        ref = _steps(s, 150, values=_ground)
        s.fmu.reset()
        # start values again: setting the same parameters reproduces the run
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set({"k1": 3e5, "y1_0": 0.01})
        s.fmu.exitInitializationMode()
        assert np.array_equal(_steps(s, 150, values=_ground), ref)
        s.fmu.reset()
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()       # now the modelDescription's start values
        assert s.get(["y1"])[0] == 0.02       # the seed's y1_0
    finally:
        s.close()


@pytest.mark.parametrize("name, value, words", [
    ("m", -2500.0, "parameter m = -2500 must be > 0 (mass [kg])"),
    ("k2", -1.0, "parameter k2 = -1 must be >= 0 (front spring stiffness [N/m])"),
    ("speed", -3.0, "parameter speed = -3 must be >= 0 m/s"),
    ("I", math.nan, "parameter I = nan is not finite"),
    ("x_ref0", math.inf, "parameter x_ref0 = inf is not finite"),
])
def test_bad_parameter_fails_exit_initialization_with_fmi2error(vehicle_pairs, name, value,
                                                                words):
    from fmpy.fmi2 import fmi2Error

    s = _native(vehicle_pairs, name=f"bad_{name}", start={name: value}, init=False)
    try:
        assert np.isnan(s.get(["F_1"])[0]) == (name in ("m", "k2", "speed", "I"))
        res = raw(s, "fmi2ExitInitializationMode")
        assert res == fmi2Error
        assert (fmi2Error, "logStatusError", words) in s.messages
    finally:
        s.fmu.freeInstance()
    py = Slave(vehicle_pairs["rigid_2dof"][0], f"bad_py_{name}", {name: value}, init=False)
    try:   # the pythonfmu FMU says the same (pythonfmu 0.7.0 returns fmi2Fatal)
        assert raw(py, "fmi2ExitInitializationMode") > fmi2Error - 1
        assert any(m[2] == words for m in py.messages)
    finally:
        py.fmu.freeInstance()


def test_singular_tires_and_a_fixed_parameter_after_initialization(vehicle_pairs):
    from fmpy.fmi2 import fmi2Error

    s = _native(vehicle_pairs, name="sing", start={"k1": 0.0, "k2": 0.0}, init=False)
    try:
        assert raw(s, "fmi2ExitInitializationMode") == fmi2Error
        assert any(m[2] == "invalid parameter (Singular matrix)" for m in s.messages)
    finally:
        s.fmu.freeInstance()
    s = _native(vehicle_pairs, name="fixed")
    try:
        vr = (ctypes.c_uint * 1)(s.vr["m"])
        val = (ctypes.c_double * 1)(1.0)
        assert raw(s, "fmi2SetReal", vr, 1, val) == fmi2Error
        assert any("parameter m has variability fixed" in m[2] for m in s.messages)
        vr[0] = s.vr["F_1"]
        assert raw(s, "fmi2SetReal", vr, 1, val) == fmi2Error
        assert s.get(["m"])[0] == 2500.0
    finally:
        s.close()


def test_non_finite_input_is_discarded_with_the_state_unchanged(vehicle_pairs):
    from fmpy.fmi2 import fmi2Discard

    py = Slave(vehicle_pairs["rigid_2dof"][0], "nan_py", {})
    try:   # the pythonfmu FMU's words (it logs them with status error)
        py.set({"wd_2": math.nan, "der2_w_1": -math.inf})
        assert raw(py, "fmi2DoStep", 0.05, 1e-3, 1) == fmi2Discard
        py_words = py.messages[-1][2]
    finally:
        py.close()

    ref = _native(vehicle_pairs, name="nan_ref")
    s = _native(vehicle_pairs, name="nan")
    try:
        names = ["x_1", "x_2", "y1", "y2", "y1_dot", "y2_dot"]   # state (F follows inputs)
        _steps(ref, 50, values=_ground)
        _steps(s, 50, values=_ground)
        before = s.get(names)
        s.set({"wd_2": math.nan, "der2_w_1": -math.inf})
        assert raw(s, "fmi2DoStep", 0.05, 1e-3, 1) == fmi2Discard
        assert (fmi2Discard, "logStatusDiscard",
                "doStep at t = 0.050000000000000003 s refused: non-finite input "
                "wd_2 = nan, der2_w_1 = -inf; state unchanged") in s.messages
        assert s.messages[-1][2] == py_words
        assert np.array_equal(s.get(names), before)
        s.set({"wd_2": 0.0, "der2_w_1": 0.0})
        assert raw(s, "fmi2DoStep", 0.05, 0.0, 1) == fmi2Discard
        ref.set({"wd_2": 0.0, "der2_w_1": 0.0})
        assert np.array_equal(_steps(s, 20, t0=0.05, values=_ground),
                              _steps(ref, 20, t0=0.05, values=_ground))
        assert any("step size 0.0 must be > 0" in m[2] for m in s.messages), s.messages
    finally:
        s.close()
        ref.close()
