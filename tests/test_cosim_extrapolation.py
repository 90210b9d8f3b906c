"""Input extrapolation: exactness on polynomials, order of accuracy, event resets."""

import numpy as np
import pytest

from vbfmu.cosim.extrapolation import SignalHistory, evaluate


def _poly_signal(c):
    """value and rate of sum c_i t^i."""
    def f(t):
        return sum(ci * t**i for i, ci in enumerate(c))

    def df(t):
        return sum(i * ci * t ** (i - 1) for i, ci in enumerate(c) if i)

    return f, df


@pytest.mark.parametrize("order", [0, 1, 2])
def test_reproduces_polynomials_of_its_degree(order):
    coeffs = [0.3, -1.2, 0.7][: order + 1]
    f, df = _poly_signal(coeffs)
    h = SignalHistory(1, order)
    for t in (0.0, 0.1):
        h.push(t, np.array([f(t)]), np.array([df(t)]))
    v, r, c = h.poly(0.1)
    for tau in (0.05, 0.1, 0.3):
        assert evaluate(v, r, c, tau)[0] == pytest.approx(f(0.1 + tau), rel=1e-12, abs=1e-13)


@pytest.mark.parametrize("order", [0, 1, 2])
@pytest.mark.parametrize("use_rates", [True, False])
def test_local_error_order(order, use_rates):
    """Extrapolating sin over one step of length h errs by O(h^(p+1))."""
    errs = []
    for h in (1e-2, 5e-3, 2.5e-3):
        hist = SignalHistory(1, order, use_rates)
        ts = [1.0 - 2 * h, 1.0 - h, 1.0]
        for t in ts:
            hist.push(t, np.array([np.sin(t)]), np.array([np.cos(t)]))
        v, r, c = hist.poly(1.0)
        errs.append(abs(evaluate(v, r, c, h)[0] - np.sin(1.0 + h)))
    slopes = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(slopes - (order + 1)) < 0.15), slopes


def test_interpolation_from_the_step_end():
    """Newest sample at the step's end: the polynomial matches value and rate there and
    the rate at the start (order 2)."""
    f, df = _poly_signal([1.0, 2.0, -3.0])
    h = SignalHistory(1, 2)
    h.push(0.0, np.array([f(0.0)]), np.array([df(0.0)]))
    h.push(0.5, np.array([f(0.5)]), np.array([df(0.5)]))
    v, r, c = h.poly(0.0)  # polynomial about the step start t = 0
    assert v[0] == pytest.approx(f(0.0))
    assert r[0] == pytest.approx(df(0.0))
    assert evaluate(v, r, c, 0.5)[0] == pytest.approx(f(0.5))


def test_reset_lowers_the_order_until_new_samples_arrive():
    h = SignalHistory(2, 2)
    h.push(0.0, np.ones(2), np.ones(2))
    h.push(0.1, np.ones(2), np.ones(2))
    assert h.effective_order() == 2
    h.reset()
    assert h.effective_order() == -1
    with pytest.raises(RuntimeError):
        h.poly(0.1)
    h.push(0.1, np.ones(2), np.ones(2))
    assert h.effective_order() == 1
    h.push(0.2, np.ones(2), np.ones(2))
    assert h.effective_order() == 2


def test_finite_differences_need_more_samples():
    h = SignalHistory(1, 2, use_rates=False)
    h.push(0.0, np.zeros(1))
    assert h.effective_order() == 0
    h.push(0.1, np.ones(1))
    assert h.effective_order() == 1
    h.push(0.2, np.ones(1) * 2)
    assert h.effective_order() == 2


def test_replace_newest_keeps_the_previous_sample():
    h = SignalHistory(1, 1)
    h.push(0.0, np.zeros(1), np.zeros(1))
    h.push(0.1, np.ones(1), np.ones(1))
    h.replace_newest(0.1, 2 * np.ones(1), 3 * np.ones(1))
    assert h.tp == 0.0 and h.vn[0] == 2.0 and h.rn[0] == 3.0


def test_samples_must_advance():
    h = SignalHistory(1, 1)
    h.push(0.1, np.zeros(1), np.zeros(1))
    with pytest.raises(ValueError):
        h.push(0.1, np.zeros(1), np.zeros(1))
    with pytest.raises(ValueError):
        SignalHistory(1, 3)
