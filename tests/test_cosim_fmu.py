"""The master driving the real car and bridge FMUs through fmpy (marked ``fmu``)."""

import numpy as np
import pytest

from vbfmu.config import load_experiment
from vbfmu.cosim import FmuSlave, MasterSettings, live_slaves, run_cosim
from vbfmu.cosim.overrides import with_overrides
from vbfmu.monolithic import solve_monolithic
from vbfmu.scenario import build_scenario

pytestmark = pytest.mark.fmu

SEED = "experiments/seed_bridge.yaml"
IMPULSE = "experiments/seed_bridge_impulse.yaml"
KEYS = ("vehicle.y1", "vehicle.y2", "bridge.w_mid")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from vbfmu.fmu import ensure_fmus

    sc = build_scenario(load_experiment(SEED))
    return ensure_fmus(sc, out_dir=tmp_path_factory.mktemp("fmus"))


@pytest.fixture(autouse=True)
def no_leaks():
    yield
    assert not live_slaves(), "FMU instances leaked"


def rel_errors(res, ref):
    e = res.compare(ref)
    return np.array([e[k]["rel_peak"] for k in KEYS])


@pytest.mark.parametrize("path", [SEED, IMPULSE])
def test_whole_crossing_meets_the_accuracy_targets(fmus, path):
    """Seed cases at their YAML settings (h = 1 ms): y1, y2 within 1e-4 of their peaks and
    mid-span within 1e-3 of its peak over the whole run, against the monolithic solver at
    rtol 1e-10 (its own error about 2e-10 of the peaks)."""
    exp = load_experiment(path)
    sc = build_scenario(exp)
    ref = solve_monolithic(sc, rtol=1e-10, atol=1e-13)
    res = run_cosim(sc, exp.master, fmus=fmus, progress=False)
    assert res.success, res.message
    assert res.time[-1] == sc.t_end
    e = rel_errors(res, ref)
    assert e[0] < 1e-4 and e[1] < 1e-4 and e[2] < 1e-3, e
    # what the YAML settings (Gauss-Seidel, second-order extrapolation with the FMUs'
    # rates) reach, docs/cosimulation.md: 4.9e-9, 3.7e-9, 1.8e-6 (seed) and 7.6e-8,
    # 6.4e-8, 8.1e-8 (impulse); a change that loses the rates or the event handling
    # lands far above these
    assert e[0] < 2e-7 and e[1] < 2e-7 and e[2] < 1e-5, e


def test_order_of_convergence_with_fmus(fmus):
    """Measured orders ~1 (zero-order hold) and ~2 (with the FMU rates) on a short run
    that contains the impulse."""
    exp = with_overrides(load_experiment(IMPULSE), {
        "time.t_end": 0.3, "events.impulse.t": 0.1, "time.output_dt": 0.005})
    sc = build_scenario(exp)
    ref = solve_monolithic(sc, rtol=1e-12, atol=1e-15)
    steps = [1e-3, 5e-4, 2.5e-4]
    for order, expected in ((0, 1.0), (1, 2.0)):
        E = np.array([rel_errors(run_cosim(sc, fmus=fmus, settings=MasterSettings(
            step=h, extrapolation=order)), ref) for h in steps])
        measured = np.log(E[0] / E[-1]) / np.log(steps[0] / steps[-1])
        assert np.all(np.abs(measured - expected) < 0.25), (order, measured)


def test_iterative_rolls_back_through_fmu_state(fmus):
    sc = build_scenario(with_overrides(load_experiment(IMPULSE), {
        "time.t_end": 0.3, "events.impulse.t": 0.1}))
    ref = solve_monolithic(sc, rtol=1e-12, atol=1e-15)
    gs = run_cosim(sc, fmus=fmus, settings=MasterSettings(step=2e-3, extrapolation=1))
    it = run_cosim(sc, fmus=fmus, settings=MasterSettings(
        algorithm="iterative", step=2e-3, extrapolation=1, iterations=6, iteration_tol=1e-9))
    assert it.success and it.counters["rollbacks"] > 0
    assert np.all(rel_errors(it, ref) <= 1.05 * rel_errors(gs, ref))


def test_fmu_discard_gives_a_partial_result(fmus):
    """A NaN input makes the real bridge FMU's doStep return fmi2Discard: the run stops
    with a partial result that says so, and both instances are freed."""
    sc = build_scenario(with_overrides(load_experiment(SEED), {"time.t_end": 0.5}))

    class PoisonAt:
        def __init__(self, inner, t_bad):
            self.inner, self.t_bad = inner, t_bad

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def doStep(self, t, h):
            if t >= self.t_bad:
                self.inner.setReal(["F_1"], [float("nan")])
            self.inner.doStep(t, h)

    res = run_cosim(sc, fmus=fmus, wrap=lambda r, s: PoisonAt(s, 0.25) if r == "ground" else s)
    assert res.status == "partial"
    assert "fmi2DoStep" in res.message and "Discard" in res.message
    assert "bridge" in res.message
    assert res.time[-1] <= 0.25 + 1e-12


def test_slave_wrapper_by_name(fmus):
    with FmuSlave(fmus["vehicle"], "car") as car:
        assert car.can_get_set_state
        from vbfmu.fmu import vehicle_start_values

        sc = build_scenario(load_experiment(SEED))
        car.setup(0.0, vehicle_start_values(sc), 1.0)
        car.exit_initialization()
        y = car.getReal(["y1", "y2", "x_2"])
        assert y[0] == pytest.approx(0.02) and y[1] == pytest.approx(0.05)
        assert y[2] == pytest.approx(4.5)
        s = car.getFMUstate()
        car.doStep(0.0, 1e-3)
        a = car.getReal(["y1"])
        car.setFMUstate(s)
        car.freeFMUstate(s)
        car.doStep(0.0, 1e-3)
        assert car.getReal(["y1"])[0] == a[0]
        assert live_slaves() == [car]
    assert not live_slaves()
