"""Communication points: drift-free grid, exact events, outputs on the points."""

import numpy as np
import pytest

from vbfmu.cosim.grid import IMPULSE, RESET, STOP, communication_points


def test_grid_is_computed_not_accumulated():
    h = 1e-3
    tc, kinds, rec = communication_points(0.0, 21.97, h)
    k = np.arange(tc.size - 1)
    assert np.array_equal(tc[:-1], 0.0 + k * h)  # bitwise t0 + k h, no drift
    assert tc[-1] == 21.97
    assert not kinds.any()


def test_events_are_exact_communication_points():
    t_imp = 10.986111111111111
    tc, kinds, _ = communication_points(0.0, 12.0, 1e-3, [(t_imp, RESET | IMPULSE),
                                                           (0.25, RESET)])
    i = int(np.flatnonzero(tc == t_imp)[0])
    assert kinds[i] == RESET | IMPULSE
    assert tc[i - 1] < t_imp < tc[i + 1]
    assert kinds[int(np.flatnonzero(tc == 0.25)[0])] == RESET
    assert np.all(np.diff(tc) > 0)
    assert np.count_nonzero(kinds) == 2


def test_event_next_to_a_grid_point_replaces_it():
    h = 1e-3
    e = 0.5 + 1e-10
    tc, kinds, _ = communication_points(0.0, 1.0, h, [(e, RESET)])
    assert e in tc and 0.5 not in tc
    assert np.min(np.diff(tc)) > 0.9 * h


def test_outputs_mapped_and_off_grid_outputs_added():
    t_out = np.arange(0, 101) * 0.01
    tc, kinds, rec = communication_points(0.0, 1.0, 1e-3, outputs=t_out)
    assert len(tc) == 1001
    assert sorted(j for v in rec.values() for j in v) == list(range(101))
    for i, outs in rec.items():
        assert all(abs(tc[i] - t_out[j]) < 1e-9 for j in outs)
    tc2, _, rec2 = communication_points(0.0, 1.0, 3e-3, outputs=t_out)
    assert all(any(abs(tc2[i] - t) < 1e-12 for i in rec2) for t in t_out)


def test_stop_point():
    tc, kinds, _ = communication_points(0.0, 1.0, 0.1, stops=[0.55])
    assert kinds[int(np.flatnonzero(tc == 0.55)[0])] == STOP


def test_bad_step():
    with pytest.raises(ValueError):
        communication_points(0.0, 1.0, 0.0)
