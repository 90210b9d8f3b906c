"""The master on the shipped FMU models driven in process, against the monolithic solver
(a second method).

The in-process slaves (vbfmu.cosim.inprocess) run exactly the code of the FMUs (an exact
LTI step for the car, exact modal steps for the bridge) without FMU packaging, so what
these tests measure is the coupling error of the master: its accuracy, its order of
convergence, its handling of events.
"""

import numpy as np
import pytest

from vbfmu.config import load_experiment
from vbfmu.cosim import MasterSettings, live_slaves, run_cosim
from vbfmu.cosim.overrides import with_overrides
from vbfmu.errors import UnstableStepError
from vbfmu.monolithic import solve_monolithic
from vbfmu.scenario import build_scenario

SEED = "experiments/seed_bridge.yaml"
IMPULSE = "experiments/seed_bridge_impulse.yaml"
KEYS = ("vehicle.y1", "vehicle.y2", "bridge.w_mid")


def scenario(path, **updates):
    exp = load_experiment(path)
    return build_scenario(with_overrides(exp, updates) if updates else exp)


def errors(result, ref, keys=KEYS):
    e = result.compare(ref)
    return np.array([e[k]["rel_peak"] for k in keys])


@pytest.fixture(scope="module")
def short_impulse():
    """Impulse at 0.1 s inside a 0.3 s run, and its tight monolithic reference."""
    sc = scenario(IMPULSE, **{"time.t_end": 0.3, "events.impulse.t": 0.1,
                              "time.output_dt": 0.005})
    return sc, solve_monolithic(sc, rtol=1e-12, atol=1e-15)


@pytest.fixture(scope="module")
def short_seed():
    sc = scenario(SEED, **{"time.t_end": 0.6, "time.output_dt": 0.005})
    return sc, solve_monolithic(sc, rtol=1e-12, atol=1e-15)


def run(sc, **kw):
    return run_cosim(sc, backend="inprocess", settings=MasterSettings(**kw))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("order, expected", [(0, 1.0), (1, 2.0)])
def test_order_of_convergence_with_impulse(short_impulse, algorithm, order, expected):
    """Global error ~ h^(p+1): order 1 for zero-order hold, 2 with the FMU rates, across an
    impulse (the input history restarts there)."""
    sc, ref = short_impulse
    steps = [1e-3, 5e-4, 2.5e-4]
    E = np.array([errors(run(sc, algorithm=algorithm, step=h, extrapolation=order), ref)
                  for h in steps])
    measured = np.log(E[0] / E[-1]) / np.log(steps[0] / steps[-1])
    assert np.all(np.abs(measured - expected) < 0.25), measured


def test_order_two_extrapolation_is_third_order(short_seed):
    sc, ref = short_seed
    steps = [2e-3, 1e-3]
    E = np.array([errors(run(sc, step=h, extrapolation=2), ref) for h in steps])
    measured = np.log2(E[0] / E[1])
    assert np.all(measured > 2.6), measured


def test_seed_accuracy_at_1ms(short_seed, short_impulse):
    """The accuracy targets of the seed cases at h = 1 ms (short runs here; the whole
    crossings are checked with the real FMUs)."""
    for sc, ref in (short_seed, short_impulse):
        e = errors(run(sc, step=1e-3, extrapolation=2), ref)
        assert e[0] < 1e-4 and e[1] < 1e-4 and e[2] < 1e-3, e


def test_iterative_converges_and_is_not_worse(short_impulse):
    sc, ref = short_impulse
    gs = run(sc, step=2e-3, extrapolation=1)
    it = run(sc, algorithm="iterative", step=2e-3, extrapolation=1, iterations=8,
             iteration_tol=1e-9)
    assert it.counters["rollbacks"] > 0
    assert it.counters["not_converged"] < 0.05 * it.counters["steps"]
    assert np.all(errors(it, ref) <= 1.05 * errors(gs, ref))


def test_without_the_impulse_reset_extrapolation_is_wrong(short_impulse, monkeypatch):
    """A second-order input polynomial through samples on both sides of the impulse (the
    rate's change across the jump taken for curvature) costs accuracy: the reset of the
    input histories is what keeps the steps after the impulse right."""
    from vbfmu.cosim.coupling import Coupling

    sc, ref = short_impulse
    good = errors(run(sc, algorithm="jacobi", step=1e-3, extrapolation=2), ref)
    original = Coupling.reset

    def keep_history(self, t):
        if t == sc.t_start:  # the initial samples, but no restart at the impulse
            original(self, t)

    monkeypatch.setattr(Coupling, "reset", keep_history)
    bad = errors(run(sc, algorithm="jacobi", step=1e-3, extrapolation=2), ref)
    # first order uses the newest sample alone, which is the one just after the impulse
    first = errors(run(sc, algorithm="jacobi", step=1e-3, extrapolation=1), ref)
    monkeypatch.setattr(Coupling, "reset", original)
    assert np.array_equal(first, errors(run(sc, algorithm="jacobi", step=1e-3,
                                             extrapolation=1), ref))
    assert np.all(bad > 5 * good), (bad, good)  # measured 6.3x, 7.0x, 7.3x


def test_unstable_step_is_detected_with_a_suggestion():
    sc = scenario(SEED, **{"time.t_end": 3.0, "bridge.rho": 1.0})
    with pytest.raises(UnstableStepError) as exc:
        run(sc, algorithm="jacobi", step=0.02, extrapolation=1)
    msg = str(exc.value)
    assert "unstable" in msg and "master.step" in msg and "nothing was written" in msg
    assert not live_slaves()
    # the same system with a small enough step runs
    assert run(sc, algorithm="jacobi", step=2e-3, extrapolation=1).success


def test_initial_outputs_are_consistent(short_seed):
    """At t0 the recorded contact force is the tire force of the initial state."""
    sc, _ = short_seed
    r = run(sc, step=1e-3)
    veh = sc.vehicle
    F0 = -veh.k_tire * sc.u0 - veh.c_tire * sc.ud0  # bridge at rest, w = 0
    assert r["contact.rear.F"][0] == pytest.approx(F0[0])
    assert r["contact.front.F"][0] == pytest.approx(F0[1])
    assert r.time[0] == sc.t_start and r.time[-1] == sc.t_end


def test_rigid_road_without_bridge():
    """Without a bridge the car runs on the rigid road the master evaluates: on a flat
    road, the free response of the car on rigid ground (closed form by eigenvectors)."""
    sc = scenario(SEED, **{"bridge": None, "time.t_end": 1.0})
    r = run(sc, step=1e-3, extrapolation=1)
    M, C, K = sc.vehicle.rigid_ground_matrices()
    nv = sc.vehicle.nv
    A = np.block([[np.zeros((nv, nv)), np.eye(nv)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, V = np.linalg.eig(A)
    z0 = np.concatenate([sc.u0, sc.ud0])
    a = np.linalg.solve(V, z0)
    z = np.real((V * a) @ np.exp(np.outer(lam, r.time)))
    assert np.max(np.abs(r["vehicle.y1"] - z[0])) < 1e-10
    assert np.max(np.abs(r["vehicle.y2_dot"] - z[3])) < 1e-8
