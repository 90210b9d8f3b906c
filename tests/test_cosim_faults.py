"""Faults: each gives a clear message, partial results flagged, no leaked instances."""

import os
import signal

import numpy as np
import pytest

from vbfmu.config import load_experiment
from vbfmu.cosim import FmuSlave, MasterSettings, live_slaves, run_cosim
from vbfmu.cosim.faults import FailingSlave
from vbfmu.cosim.grid import ground_leave_times
from vbfmu.cosim.overrides import with_overrides
from vbfmu.errors import FmuCallError
from vbfmu.physics.road import FlatRoad
from vbfmu.scenario import build_scenario

SEED = "experiments/seed_bridge.yaml"


def scenario(**updates):
    return build_scenario(with_overrides(load_experiment(SEED),
                                         {"time.t_end": 1.0, **updates}))


@pytest.fixture(autouse=True)
def no_leaks():
    assert not live_slaves()
    yield
    assert not live_slaves(), "FMU instances leaked"


def test_missing_fmu_file(tmp_path):
    with pytest.raises(FmuCallError, match="file not found"):
        FmuSlave(tmp_path / "nope.fmu")
    sc = scenario()
    with pytest.raises(FmuCallError, match="file not found"):
        run_cosim(sc, fmus={"vehicle": tmp_path / "car.fmu", "bridge": tmp_path / "b.fmu"})


def test_corrupt_fmu_file(tmp_path):
    bad = tmp_path / "bad.fmu"
    bad.write_bytes(b"PK\x03\x04 this is not a zip archive")
    with pytest.raises(FmuCallError, match="not a valid FMU") as exc:
        FmuSlave(bad)
    assert "bad" in str(exc.value) and "load" in str(exc.value)
    empty = tmp_path / "empty.fmu"
    empty.write_bytes(b"")
    with pytest.raises(FmuCallError, match="not a valid FMU"):
        FmuSlave(empty)
    assert not any(p.name.startswith("vbfmu-") for p in tmp_path.iterdir())


@pytest.mark.parametrize("role", ["vehicle", "ground"])
@pytest.mark.parametrize("status", ["Discard", "Error"])
def test_dostep_failure_gives_a_partial_result(role, status):
    sc = scenario()

    def inject(r, slave):
        return FailingSlave(slave, 0.4, status) if r == role else slave

    res = run_cosim(sc, backend="inprocess", wrap=inject)
    assert res.status == "partial" and not res.success
    assert "fmi2DoStep" in res.message and status in res.message
    assert "t = 0.4" in res.message or "t = 0.39" in res.message
    assert 0.3 < res.time[-1] <= 0.4
    assert np.all(np.isfinite(res["vehicle.y1"]))
    assert res.info["partial"] is True


class _Flat(FlatRoad):
    extent = (-10.0, 20.0)


def test_contact_leaving_the_ground():
    sc = scenario(bridge=None)
    sc.model.road = _Flat()
    leaves = ground_leave_times(sc)
    assert leaves[0][1] == 1 and leaves[0][0] == pytest.approx((20.0 - 4.5) / 18.0)
    res = run_cosim(sc, backend="inprocess", settings=MasterSettings(step=1e-3))
    assert res.status == "partial"
    assert "'front' leaves the ground at x = 20 m" in res.message
    assert "no bridge or road beyond it" in res.message
    assert res.time[-1] <= leaves[0][0] + 1e-12


def test_road_joined_to_a_bridge_is_one_ground():
    sc = scenario()
    sc.model.road = _Flat()
    assert ground_leave_times(sc) == []  # [-10, 20] and the span [0, 400] overlap


class Interrupting:
    """Delegates to the slave; sends ``sig`` to this process once t passes 0.3 s."""

    def __init__(self, inner, sig):
        self.inner, self.sig, self.sent = inner, sig, False

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def doStep(self, t, h):
        self.inner.doStep(t, h)
        if t > 0.3 and not self.sent:
            self.sent = True
            os.kill(os.getpid(), self.sig)


@pytest.fixture
def default_handlers():
    """The run starts with Python's default SIGINT handler and SIGTERM's default (as in a
    terminal), whatever the test runner had; restored after."""
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for s, h in old.items():
        signal.signal(s, h)


@pytest.mark.parametrize("sig, how", [(signal.SIGINT, "by the user"),
                                      (signal.SIGTERM, "by SIGTERM")])
def test_a_signal_stops_cleanly_with_a_partial_result(default_handlers, sig, how):
    sc = scenario()
    before = signal.getsignal(sig)
    res = run_cosim(sc, backend="inprocess",
                    wrap=lambda r, s: Interrupting(s, sig) if r == "vehicle" else s)
    assert res.status == "partial"
    assert f"interrupted {how}" in res.message
    assert 0.3 <= res.time[-1] < 0.35
    assert signal.getsignal(sig) is before  # the handler the run found


def test_an_ignored_sigint_stays_ignored(default_handlers):
    """A background job ignores SIGINT: the run must not start catching it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    res = run_cosim(scenario(), backend="inprocess",
                    wrap=lambda r, s: Interrupting(s, signal.SIGINT) if r == "vehicle" else s)
    assert res.success and res.time[-1] == 1.0
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN


def test_bad_master_settings():
    from vbfmu.errors import ConfigError

    sc = scenario()
    with pytest.raises(ConfigError, match="master.step"):
        run_cosim(sc, backend="inprocess", settings=MasterSettings(step=2.0))
    # the settings check themselves, before any run
    with pytest.raises(ValueError, match="unknown master algorithm 'newton'; allowed: "
                                         "gauss-seidel, iterative, jacobi"):
        MasterSettings(algorithm="newton")
    with pytest.raises(ValueError, match="greater than 0"):
        MasterSettings(step=-1e-3)
