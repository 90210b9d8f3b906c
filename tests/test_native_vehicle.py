"""Native vehicle FMUs against the pythonfmu FMUs of the same spec, and their FMI behaviour.

Agreement norm (here and in the other test_native_* files, ``native_helpers
.peak_relative``): per output channel, the largest difference over all communication
points divided by the channel's peak |value| in the pythonfmu run. The bound is the
issue's: 1e-12, for every vehicle type of the registry (and one registered here), random
parameters, variable steps, rates and second rates, inputs not set at every step,
impulses read right after they are set.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_helpers import Slave
from native_helpers import Pair, fmu_pair, peak_relative, smooth_signal, step_sizes, vehicle_spec_of

pytestmark = pytest.mark.fmu

SEED_CAR = {"type": "rigid_2dof", "m": 2500.0, "I": 320.0, "a": 4.5, "k1": 5e5, "k2": 5e5,
            "c1": 3600.0, "c2": 3600.0}
TYPES = {
    "rigid_2dof": SEED_CAR,
    "quarter_car": {"type": "quarter_car", "ms": 250.0, "mu": 35.0, "ks": 16000.0,
                    "cs": 1000.0, "kt": 160000.0, "ct": 50.0},
    "halfcar_5dof": {"type": "halfcar_5dof", "m": 75.0, "Mb": 1650.0, "Ib": 2330.0,
                     "me": 200.0, "k": 2.5e5, "c": 1.48e3, "k1": 2.5e5, "c1": 2.73e3,
                     "k2": 1.3e5, "c2": 1.02e3, "d": 1.65, "l1": 1.4, "l2": 1.3},
    "sprung_mass": {"type": "sprung_mass", "m": 1200.0, "k": 4e5, "c": 2e3},
    "linear": None,          # random matrices: see _random_linear
    "moving_force": None,    # random forces
    "trailer_test": None,    # registered by the test
}


def _random_linear(rng):
    """A 3-DOF linear vehicle with random SPD M, PSD C and K, an angle DOF."""
    def spd(scale, semi=False):
        A = rng.normal(size=(3, 3))
        S = A @ A.T + (0.0 if semi else 0.5) * np.eye(3)
        return (scale * S).round(6).tolist()

    return {"type": "linear", "dofs": ["z", "theta", "zu"], "M": spd(50.0),
            "C": spd(300.0, semi=True), "K": spd(3e4, semi=True),
            "gravity_load": [-500.0, 0.0, -100.0],
            "contacts": [{"name": "w1", "dof": "z", "offset": float(rng.uniform(-1, 1)),
                          "k": float(rng.uniform(1e5, 3e5)), "c": float(rng.uniform(0, 200))},
                         {"name": "w2", "dof": "zu", "offset": 2.0, "k": 1.5e5, "c": 50.0}]}


@pytest.fixture(scope="module")
def trailer():
    """A vehicle type registered at run time (a body on one axle with a pitch angle): its
    native FMU needs no C written for it."""
    from vbfmu.vehicles import (
        VEHICLES,
        G,
        Param,
        Tyre,
        VehicleMatrices,
        VehicleType,
        register_vehicle,
    )

    def matrices(p, s=None):
        z = 0 * p.m
        return VehicleMatrices(
            M=[[p.m, z], [z, p.J]],
            C=[[p.c, -p.c * p.e], [-p.c * p.e, p.c * p.e**2]],
            K=[[p.k, -p.k * p.e], [-p.k * p.e, p.k * p.e**2 + p.kr]],
            tyres=(Tyre("axle", "z", p.e, p.kt, 0.0, 0.0),
                   Tyre("hitch", None, 2 * p.e, 0.0, 0.0, p.m * G / 10)),
            gravity_load=[-p.m * G, z])

    vt = register_vehicle(VehicleType(
        name="trailer_test", doc="test trailer", params=(
            Param("m", "kg", "mass", gt=0), Param("J", "kg.m2", "pitch inertia", gt=0),
            Param("k", "N/m", "spring", ge=0), Param("c", "N.s/m", "damper", ge=0),
            Param("kr", "N.m/rad", "pitch spring", ge=0), Param("kt", "N/m", "tire", gt=0),
            Param("e", "m", "axle offset", gt=0, le=10.0)),
        dofs=("z", "theta_t"), matrices=matrices, angular_dofs=("theta_t",)))
    TYPES["trailer_test"] = {"type": "trailer_test", "m": 900.0, "J": 700.0, "k": 3e4,
                             "c": 900.0, "kr": 2e4, "kt": 2e5, "e": 1.2}
    yield vt
    VEHICLES.unregister("trailer_test")


def _vehicle(vtype, rng):
    if vtype == "linear":
        return _random_linear(rng)
    if vtype == "moving_force":
        return {"type": "moving_force", "forces": rng.uniform(1e3, 3e4, 2).tolist(),
                "offsets": [0.0, float(rng.uniform(1, 5))]}
    return TYPES[vtype]


def _random_start(spec, vt, rng):
    """Parameters scattered around the spec's start values (inside their bounds)."""
    st = spec.start_values
    p = {}
    for q in vt.params:
        b = q.bounds()
        v = float(st[q.name]) * float(rng.uniform(0.7, 1.3))
        if "le" in b:
            v = min(v, b["le"])
        p[q.name] = v
    p.update(speed=float(rng.uniform(5, 30)), x_ref0=float(rng.uniform(-5, 5)),
             gravity=bool(rng.integers(2)))
    for d in spec.structure["dofs"]:
        p[f"{d}_0"] = float(rng.uniform(-0.02, 0.02))
        p[f"{d}_dot_0"] = float(rng.uniform(-0.3, 0.3))
    return p


def drive(pair, nc, rng, nsteps=800, impulse_at=(200, 400)):
    """Random smooth ground inputs with rates and second rates (not set at every step),
    an impulse set once and reset, another one held, variable steps; both FMUs' outputs
    right after the inputs are set and after every step."""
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
        a, b = pair.get()                      # an impulse shows at once
        A.append(a)
        B.append(b)
        pair.step(t, h)                        # fmpy raises on an error status
        a, b = pair.get()
        A.append(a)
        B.append(b)
    return np.array(A), np.array(B)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("native_vehicles")


@pytest.mark.parametrize("vtype", list(TYPES))
def test_native_vehicle_agrees_with_pythonfmu_step_by_step(folder, trailer, vtype):
    from vbfmu.vehicles import VEHICLES

    rng = np.random.default_rng(sum(map(ord, vtype)))
    spec = vehicle_spec_of(_vehicle(vtype, rng) | {"speed": 15.0})
    start = _random_start(spec, VEHICLES[vtype], rng)
    pair = Pair(fmu_pair(spec, folder), start, name=vtype)
    try:
        nc = len(spec.structure["contacts"])
        a0, b0 = pair.get()                      # after initialization, before a step
        assert np.array_equal(np.isnan(a0), np.isnan(b0))
        assert peak_relative(a0[None], b0[None]).max() <= 1e-13
        A, B = drive(pair, nc, rng)
    finally:
        pair.close()
    d = peak_relative(A, B, pair.outputs)
    worst = pair.outputs[int(np.argmax(d))]
    print(f"\n{vtype}: max {d.max():.1e} ({worst}), {len(A)} samples")
    assert d.max() <= 1e-12, f"{worst}: {d.max():.2e}"


@pytest.fixture(scope="module")
def seed_car(folder):
    return fmu_pair(vehicle_spec_of(SEED_CAR | {"speed": 18.0, "initial": {"y1": 0.02}}),
                    folder)


def _native(seed_car, name="n", start=None, init=True):
    return Slave(seed_car[1], name, start or {}, init=init)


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


def test_an_impulse_acts_when_it_is_set(seed_car):
    """The velocities jump at once by M^-1 e_j I (read before any step), once."""
    s = _native(seed_car, name="imp")
    try:
        before = s.get(["y1_dot", "y2_dot", "y1", "F_1"])
        s.set({"impulse_1": 100.0})
        after = s.get(["y1_dot", "y2_dot", "y1", "F_1"])
        m, I, a = 2500.0, 320.0, 4.5
        pp, qq = m / 4 + I / a**2, m / 4 - I / a**2
        jump = np.linalg.solve([[pp, qq], [qq, pp]], [100.0, 0.0])
        assert np.allclose(after[:2] - before[:2], jump, rtol=1e-14, atol=0)
        assert after[2] == before[2]                       # positions do not jump
        assert after[3] != before[3]                       # the damper force does
        s.set({"impulse_1": 100.0})                        # the same value: nothing
        assert np.array_equal(s.get(["y1_dot", "y2_dot"]), after[:2])
        s.set({"impulse_1": 0.0})                          # reset: nothing
        assert np.array_equal(s.get(["y1_dot", "y2_dot"]), after[:2])
    finally:
        s.close()


def test_set_real_input_derivatives_is_setting_the_rate_inputs(seed_car):
    a = _native(seed_car, name="rates_a")
    b = _native(seed_car, name="rates_b")
    try:
        vb = b.vr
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
        # a rate input's own rate is the next rate of its input (der_w_1 -> der2_w_1);
        # rates the step's quadratic input polynomial has no place for (an impulse's, an
        # order above 2, der2_w's) are accepted and change nothing: a generic host passes
        # every order it has for every input (canInterpolateInputs)
        t = 0.2
        a.set({"der2_w_1": 0.3})
        b.fmu.setRealInputDerivatives([vb["der_w_1"], vb["impulse_1"], vb["w_1"],
                                       vb["der2_w_1"]], [1, 1, 3, 1], [0.3, 1.0, 1.0, 9.0])
        for k in range(3):
            a.fmu.doStep(t + k * 1e-3, 1e-3)
            b.fmu.doStep(t + k * 1e-3, 1e-3)
            assert np.array_equal(a.get(names), b.get(names))
        # order 0 is not a derivative: fmi2Error naming the input
        with pytest.raises(FMICallException):
            b.fmu.setRealInputDerivatives([vb["w_1"]], [0], [1.0])
        assert any("order 0 of w_1" in m[2] for m in b.messages)
    finally:
        a.close()
        b.close()


def raw(s, fn, *args):
    """Call the FMI function ``fn`` of slave ``s`` without fmpy's status check."""
    return s.fmu._functions[fn](s.fmu.component, *args)


def _output_derivatives(s, names, order):
    vrs = [s.vr[n] for n in names]
    return np.array(s.fmu.getRealOutputDerivatives(vrs, [order] * len(vrs)))


def test_output_derivatives_are_the_rate_outputs_and_finite_differences(seed_car):
    s = _native(seed_car, name="outder", start={"y1_dot_0": 0.4, "y2_0": 0.01})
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
        # central differences at the middle point, O(h^2), relative to each vector's size
        def close(fd, exact, rel):
            return np.abs(fd - exact).max() <= rel * np.abs(exact).max()

        assert close((F[2] - F[0]) / (2 * h), dF[1], 1e-6)
        assert close((dF[2] - dF[0]) / (2 * h), d2F[1], 1e-5)
        assert close((u[2] - u[0]) / (2 * h), ud[1], 1e-6)
        assert close((np.array(ud[2]) - ud[0]) / (2 * h), udd[1], 1e-4)
        speed = s.get(["v_1"])[0]
        assert _output_derivatives(s, ["x_1"], 1)[0] == speed
        assert _output_derivatives(s, ["x_1", "v_1"], 2).tolist() == [0.0, 0.0]
        with pytest.raises(FMICallException):
            s.fmu.getRealOutputDerivatives([s.vr["F_1"]], [3])
        with pytest.raises(FMICallException):
            s.fmu.getRealOutputDerivatives([s.vr["w_1"]], [1])
    finally:
        s.close()


def test_fmu_state_round_trip_is_bit_identical(seed_car):
    from fmpy.fmi2 import fmi2Byte

    s = _native(seed_car, name="state", start={"y1_0": 0.02, "gravity": True})
    fresh = _native(seed_car, name="state_fresh")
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


def test_two_instances_are_independent_and_reset_restarts(seed_car):
    one = _native(seed_car, name="solo", start={"m": 2000.0, "y1_0": 0.03})
    ref = _steps(one, 200, values=_ground)
    one.close()
    a = _native(seed_car, name="ia", start={"m": 2000.0, "y1_0": 0.03})
    b = _native(seed_car, name="ib", start={"m": 3000.0, "y2_dot_0": -0.5})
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
        a.fmu.reset()   # the same parameters again reproduce the run
        a.fmu.setupExperiment(startTime=0.0)
        a.fmu.enterInitializationMode()
        a.set({"m": 2000.0, "y1_0": 0.03})
        a.fmu.exitInitializationMode()
        assert np.array_equal(_steps(a, 200, values=_ground), ref)
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("name, value", [("m", -2500.0), ("k2", -1.0), ("speed", -3.0),
                                         ("I", math.nan), ("x_ref0", math.inf),
                                         ("k1", 0.0)])
def test_bad_parameter_fails_with_the_words_of_the_python_model(seed_car, name, value):
    """fmi2Error (the pythonfmu FMU: pythonfmu 0.7.0's fmi2Fatal) with the same message:
    the bounds of the registry's Param, finiteness, and the physics check (rigid_2dof with
    k1 = k2 = 0 floats freely on its tires)."""
    from fmpy.fmi2 import fmi2Error

    start = {name: value} | ({"k2": 0.0} if name == "k1" else {})
    words = []
    for which in (0, 1):
        s = Slave(seed_car[which], f"bad{which}_{name}", start, init=False)
        try:
            res = raw(s, "fmi2ExitInitializationMode")
            assert res == fmi2Error if which else res >= fmi2Error
            words.append([m[2] for m in s.messages if m[0] >= fmi2Error])
        finally:
            s.fmu.freeInstance()
    assert words[1] and words[1][-1] in words[0], words
    expect = {"m": "parameter m = -2500.0 must be > 0 (mass [kg])",
              "I": "parameter I = nan is not finite",
              "k1": "invalid parameter (vehicle rigid_2dof: K plus the tire springs is "
                    "singular"}[name] if name in ("m", "I", "k1") else f"parameter {name}"
    assert words[1][-1].startswith(expect)


def test_a_fixed_parameter_after_initialization_and_an_output_cannot_be_set(seed_car):
    from fmpy.fmi2 import fmi2Error

    s = _native(seed_car, name="fixed")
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


def test_non_finite_input_is_discarded_with_the_state_unchanged(seed_car):
    from fmpy.fmi2 import fmi2Discard

    py = Slave(seed_car[0], "nan_py", {})
    try:   # the pythonfmu FMU's words
        py.set({"wd_2": math.nan, "der2_w_1": -math.inf})
        assert raw(py, "fmi2DoStep", 0.05, 1e-3, 1) == fmi2Discard
        py_words = py.messages[-1][2]
    finally:
        py.close()
    ref = _native(seed_car, name="nan_ref")
    s = _native(seed_car, name="nan")
    try:
        names = ["x_1", "x_2", "y1", "y2", "y1_dot", "y2_dot"]   # state (F follows inputs)
        _steps(ref, 50, values=_ground)
        _steps(s, 50, values=_ground)
        before = s.get(names)
        s.set({"wd_2": math.nan, "der2_w_1": -math.inf})
        assert raw(s, "fmi2DoStep", 0.05, 1e-3, 1) == fmi2Discard
        assert s.messages[-1][2] == py_words
        assert py_words == ("doStep at t = 0.050000000000000003 s refused: non-finite input "
                            "wd_2 = nan, der2_w_1 = -inf; state unchanged")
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
