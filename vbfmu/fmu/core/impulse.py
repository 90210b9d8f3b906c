"""The FMU of a time-triggered impulse source: the impulse event of an experiment as a
signal any FMI master can connect (to the vehicle's ``impulse_j`` inputs).

Structure (fixed by the build): number of contacts ``nc`` and their names
``contacts``. Parameters: ``t_imp`` [s] and ``I0_j`` [N s] per contact j = 1..nc.

Output ``impulse_j`` [N s] is 0 before ``t_imp`` and ``I0_j`` from ``t_imp`` on (a step
that holds): the vehicle applies an impulse once, when its ``impulse_j`` input is set to a
new non-zero value, so a master that passes this output to the vehicle at every
communication point applies ``I0_j`` exactly once, at the first communication point at
or after ``t_imp``. That is ``t_imp`` itself only if the master has a communication point
there: the exported system says which step puts one there (docs/ssp.md).

The FMU's time is the master's: the output at communication point ``t`` (after the step
that ends at ``t``, or after initialization at the start time) is ``I0_j`` when
``t >= t_imp - TIME_TOLERANCE * max(1 s, |t_imp|)``, so a master that accumulates its time
(``t += h``) and lands a few rounding errors short of ``t_imp`` still fires there.

No output depends on an input (there are none); outputs are computed at the end of each
step and of initialization.
"""

from __future__ import annotations

import numpy as np

from ...physics.params import Param
from .base import FmuModel, Variable, parameter

#: relative tolerance of "t has reached t_imp" (covers a master's accumulated rounding)
TIME_TOLERANCE = 1e-9

T_IMP = Param("t_imp", "s", "time of the impulse; impulse_j switches from 0 to I0_j at the "
              "first communication point at or after it")


def amplitude(j: int, contact: str) -> Param:
    """The parameter ``I0_j`` of contact ``j`` (1-based) named ``contact``."""
    return Param(f"I0_{j}", "N.s", f"impulse on contact {j} ({contact}), upward positive "
                 "on the vehicle")


class ImpulseModel(FmuModel):
    """A time-triggered impulse source as an FMU (see the module docstring).

    Parameters
    ----------
    structure : dict
        ``nc`` (number of contacts), ``contacts`` (their names, optional), ``start``
        (start values by variable name).
    """

    kind = "impulse"
    feedthrough = False

    def __init__(self, structure: dict):
        self.nc = int(structure["nc"])
        self.contacts = list(structure.get("contacts") or
                             [str(j) for j in range(1, self.nc + 1)])
        if len(self.contacts) != self.nc:
            raise ValueError(f"impulse source: {len(self.contacts)} contact names for "
                             f"nc = {self.nc}")
        super().__init__(structure)
        self._amp = np.zeros(self.nc)

    def declare(self, structure):
        st = structure.get("start", {})
        yield parameter(T_IMP, st.get("t_imp", 0.0))
        for j, c in enumerate(self.contacts, start=1):
            yield parameter(amplitude(j, c), st.get(f"I0_{j}", 0.0))
        for j, c in enumerate(self.contacts, start=1):
            yield Variable(f"impulse_{j}", "output", unit="N.s",
                           description=f"impulse for contact {j} ({c}): 0 before t_imp, "
                                       f"I0_{j} from t_imp on [N s]")

    def _setup(self):
        self._amp = np.array([self.p[f"I0_{j}"] for j in range(1, self.nc + 1)])

    def _init_state(self):
        pass

    def _step(self, h: float):
        pass

    def fired(self, t: float) -> bool:
        """Whether the impulse is on at time ``t`` [s]."""
        t_imp = self.p["t_imp"]
        return t >= t_imp - TIME_TOLERANCE * max(1.0, abs(t_imp))

    def _compute(self):
        return self._amp.copy() if self.fired(self.t) else np.zeros(self.nc)
