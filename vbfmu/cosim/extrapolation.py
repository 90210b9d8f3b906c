"""Input extrapolation for the co-simulation master.

Every FMU of the contact interface takes each coupling input as a value, its rate and an
optional second rate at the communication point ``t_k`` and reconstructs, inside the step,

    u(t) = value + rate (t - t_k) + der2 (t - t_k)^2 / 2.

:class:`SignalHistory` keeps the newest two samples of a group of coupling signals (the
outputs of the FMU that produces them, with the rates that FMU provides) and turns them
into that polynomial for the next step. The polynomial is always built around the
*newest* sample ``t_n``::

    order 0:  p(t) = v_n                                    (zero-order hold)
    order 1:  p(t) = v_n + r_n (t - t_n)                    (Taylor with the FMU's rate)
    order 2:  p(t) = v_n + r_n (t - t_n) + c (t - t_n)^2/2,  c = (r_n - r_p) / (t_n - t_p)

Without rates (``use_rates=False``) order 1 is the secant through the newest two values
and order 2 the parabola through the newest three.

When the newest sample is at the step's start (``t_n = t_k``) this is extrapolation; when
it is at the step's end (``t_n = t_k + h``, the second unit of Gauss-Seidel, or an
iteration) it is interpolation.

An event (an impulse, a contact entering or leaving the span) makes the signals or their
rates jump, so a polynomial through samples on both sides of it is wrong: the master calls
:meth:`SignalHistory.reset` there, and until enough post-event samples exist the order
drops to what the samples allow (order 2 needs two samples; order 1 without rates too).
"""

from __future__ import annotations

import numpy as np

ORDERS = (0, 1, 2)


class SignalHistory:
    """The newest two samples ``(t, values, rates)`` of ``m`` coupling signals.

    Parameters
    ----------
    m : int
        Number of signals.
    order : int
        Extrapolation order, 0, 1 or 2.
    use_rates : bool
        Take the rates from the producing FMU (True) or from finite differences of past
        values (False).
    """

    __slots__ = ("m", "order", "use_rates", "tn", "vn", "rn", "tp", "vp", "rp", "tpp",
                 "vpp", "cn", "k", "_zero")

    def __init__(self, m: int, order: int = 1, use_rates: bool = True):
        if order not in ORDERS:
            raise ValueError(f"extrapolation order must be one of {ORDERS}, got {order}")
        self.m = int(m)
        self.order = int(order)
        self.use_rates = bool(use_rates)
        self._zero = np.zeros(self.m)
        self.reset()

    def reset(self) -> None:
        """Forget every sample (called at an event)."""
        self.k = 0
        self.tn = self.tp = self.tpp = float("nan")
        self.vn = self.rn = self.vp = self.rp = self.vpp = self.cn = self._zero

    def _derive(self, rates):
        """Rate (and, without FMU rates, curvature) of the newest sample."""
        if self.use_rates and rates is not None:
            self.rn = rates
            return
        # finite differences: the line through the newest two values, or the parabola
        # through the newest three (Newton divided differences, any spacing)
        if self.k >= 2:
            d1 = (self.vn - self.vp) / (self.tn - self.tp)
            if self.k >= 3:
                d0 = (self.vp - self.vpp) / (self.tp - self.tpp)
                self.cn = 2.0 * (d1 - d0) / (self.tn - self.tpp)
                self.rn = d1 + 0.5 * self.cn * (self.tn - self.tp)
            else:
                self.rn = d1
        else:
            self.rn = self._zero

    def push(self, t: float, values: np.ndarray, rates: np.ndarray | None = None) -> None:
        """Add the sample at time ``t`` [s] (arrays are kept by reference, not copied)."""
        if self.k and not t > self.tn:
            raise ValueError(f"sample time {t!r} is not after the newest one {self.tn!r}")
        self.tpp, self.vpp = self.tp, self.vp
        self.tp, self.vp, self.rp = self.tn, self.vn, self.rn
        self.k += 1
        self.tn, self.vn = t, values
        self._derive(rates)

    def replace_newest(self, t: float, values: np.ndarray,
                       rates: np.ndarray | None = None) -> None:
        """Overwrite the newest sample with another iterate at time ``t`` [s]."""
        if self.k == 0:
            raise RuntimeError("no sample to replace")
        self.tn, self.vn = t, values
        self._derive(rates)

    def effective_order(self) -> int:
        """The order the present samples allow (at most :attr:`order`); -1 if none."""
        if self.k == 0:
            return -1
        if self.use_rates:
            have1, have2 = True, self.k >= 2
        else:
            have1, have2 = self.k >= 2, self.k >= 3
        if self.order == 0 or not have1:
            return 0
        if self.order == 2 and have2:
            return 2
        return 1

    def poly(self, tk: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Coefficients ``(value, rate, der2)`` of the input polynomial about ``tk`` [s].

        Raises
        ------
        RuntimeError
            No sample yet.
        """
        p = self.effective_order()
        if p < 0:
            raise RuntimeError("no sample to extrapolate from")
        if p == 0:
            return self.vn, self._zero, self._zero
        dt = tk - self.tn
        if p == 1:
            rn = self.rn
            if not self.use_rates and self.k >= 3:  # first order: the secant, not the parabola
                rn = (self.vn - self.vp) / (self.tn - self.tp)
            if dt == 0.0:
                return self.vn, rn, self._zero
            return self.vn + rn * dt, rn, self._zero
        if self.use_rates:
            c = (self.rn - self.rp) / (self.tn - self.tp)
        else:
            c = self.cn
        if dt == 0.0:
            return self.vn, self.rn, c
        return self.vn + dt * (self.rn + 0.5 * dt * c), self.rn + dt * c, c


def evaluate(value, rate, der2, tau):
    """The reconstructed input ``value + rate tau + der2 tau^2 / 2`` at ``tau = t - t_k``."""
    return value + tau * (rate + 0.5 * tau * der2)
