"""Frýba's moving force as a study: DAF of the mid-span deflection (and of the deflection
under the load) against alpha, within 0.5 % of the closed-form series while the force is
on the span, and with the free vibration after the exit for alpha >= 0.8 (where the
largest deflection comes after the force has left).

Independent truth: the series of ``test_sweep.fryba_series`` (forced phase), continued
here term by term as the free vibration of each mode from its state at the exit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_sweep import EI, RHO, V_CR, L, P, fryba_series

from vbfmu.config.loader import validate_experiment
from vbfmu.study.engine import run_study
from vbfmu.study.spec import build_spec

FORCED = (0.1, 0.25, 0.5, 1.0)
FREE = (0.8, 1.25, 1.5)
FREE_PERIODS = 1.0  # free vibration after the exit, in periods 1/f1


def fryba_with_free_vibration(alpha, periods, terms=101, nt=20001, nt_free=40001):
    """max |w(L/2, t)| / (P L^3 / 48 EI) over the forced phase 0 <= tau <= 1 and the free
    vibration after it, tau = v t / L up to 1 + 2 alpha ``periods`` (t_free = periods / f1,
    v = 2 alpha f1 L). Each term of Frýba's series,
    T_j(tau) = [sin(j pi tau) - (alpha/j) sin(j^2 pi tau / alpha)] / (j^2 (j^2 - alpha^2)),
    continues after tau = 1 as T_j(1) cos(W (tau - 1)) + T_j'(1) / W sin(W (tau - 1)) with
    W = j^2 pi / alpha, the mode's frequency in tau (alpha must not be a whole number)."""
    tau = np.linspace(0.0, 1.0, nt)
    s = np.linspace(0.0, 2.0 * alpha * periods, nt_free)
    forced = np.zeros(nt)
    free = np.zeros(nt_free)
    for j in range(1, terms + 1, 2):  # even modes vanish at mid-span
        shape = math.sin(j * math.pi / 2)
        den = j**2 * (j**2 - alpha**2)
        W = j * j * math.pi / alpha
        forced += shape * (np.sin(j * math.pi * tau) - alpha / j * np.sin(W * tau)) / den
        T1 = (math.sin(j * math.pi) - alpha / j * math.sin(W)) / den
        dT1 = j * math.pi * (math.cos(j * math.pi) - math.cos(W)) / den
        free += shape * (T1 * np.cos(W * s) + dT1 / W * np.sin(W * s))
    w0 = 2.0 * P * L**3 / (math.pi**4 * EI)
    peak = w0 * max(np.max(np.abs(forced)), np.max(np.abs(free)))
    return float(peak) / (P * L**3 / (48.0 * EI))


def _study(alphas, window, free_vibration, tmp_path):
    d = {"vehicle": {"type": "moving_force", "forces": [P], "offsets": [0.0], "speed": 10.0},
         "bridge": {"L": L, "rho": RHO, "EI": EI, "n_modes": 5, "support": "simply-supported",
                    "basis": "sine"},
         "study": {"axes": {"vehicle.speed": {"points": [a * V_CR for a in alphas]}},
                   "responses": ["w_mid", "w_contact"], "window": window,
                   "free_vibration": free_vibration, "rtol": 1e-8}}
    spec = build_spec(validate_experiment(d, "fryba_study.yaml"))
    res = run_study(spec, tmp_path / window, serial=True, progress=False)
    assert res.success
    return res.rows


def test_forced_phase_daf_against_alpha_matches_fryba(tmp_path):
    rows = _study(FORCED, "on_span", 0.0, tmp_path)
    assert [r["alpha"] for r in rows] == pytest.approx(FORCED, rel=1e-12)
    for a, r in zip(FORCED, rows, strict=True):
        assert r["DAF_w_mid"] == pytest.approx(fryba_series(a, "mid"), rel=5e-3), a
        assert r["DAF_w_contact"] == pytest.approx(fryba_series(a, "load"), rel=5e-3), a


def test_free_vibration_after_the_exit_matches_fryba(tmp_path):
    rows = _study(FREE, "exit", FREE_PERIODS, tmp_path)
    for a, r in zip(FREE, rows, strict=True):
        exact = fryba_with_free_vibration(a, FREE_PERIODS)
        assert exact > fryba_series(a, "mid")  # the free phase holds the maximum
        # (by 0.15 % at alpha = 0.8, 5.7 % at 1.25, 14 % at 1.5)
        assert r["DAF_w_mid"] == pytest.approx(exact, rel=5e-3), a
        # after the exit the load is off the span: the deflection under it is the forced one
        assert r["DAF_w_contact"] == pytest.approx(fryba_series(a, "load"), rel=5e-3), a

