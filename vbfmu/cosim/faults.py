"""Fault injection: a manipulator that makes a slave fail on purpose.

``run_cosim(..., wrap=lambda role, slave: FailingSlave(slave, 0.4) if role == "vehicle"
else slave)`` makes the vehicle's ``fmi2DoStep`` return Discard (or Error) from t = 0.4 s
on, so the master's fault handling can be tested on the shipped models without building a
broken FMU.
"""

from __future__ import annotations

from ..errors import FmuCallError


class FailingSlave:
    """Delegates everything to ``inner``; ``doStep`` fails once a step ends after ``fail_at``.

    Parameters
    ----------
    inner : SlaveBase
    fail_at : float
        Time [s] from which every step that ends later fails.
    status : str
        ``"Discard"`` or ``"Error"``: the status the failure reports.
    """

    def __init__(self, inner, fail_at: float, status: str = "Discard"):
        self.inner = inner
        self.fail_at = float(fail_at)
        self.status = status

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def doStep(self, t: float, h: float) -> None:
        if t + h > self.fail_at:
            err = FmuCallError(self.inner.name, "fmi2DoStep",
                               f"status {self.status}; FMU says: injected fault at "
                               f"t = {t:.6g} s")
            err.status = self.status
            raise err
        self.inner.doStep(t, h)
