"""Moving contacts: where they are (kinematics, defined here once) and the rows of
admissible functions under them, from which the ground motion under each contact
(``phi q``) and the generalized force on the bridge (``-phi^T F``) are formed.

A contact off the span (x < 0 or x > L) rides on rigid ground: w = 0 there and it puts
no force on the bridge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .basis import Basis


@dataclass(frozen=True)
class ContactKinematics:
    """Contacts moving with the vehicle at constant speed::

        x_j(t) = x_ref0 + offset_j + v t

    Parameters
    ----------
    x_ref0 : float
        Vehicle reference point at t = 0 [m].
    offsets : tuple of float
        Contact offsets ahead of the reference point [m].
    speed : float
        Vehicle speed v [m/s].
    """

    x_ref0: float
    offsets: tuple
    speed: float

    def __post_init__(self):
        object.__setattr__(self, "offsets", tuple(float(o) for o in self.offsets))
        object.__setattr__(self, "_x0", self.reference(0.0) + np.array(self.offsets, dtype=float))

    @property
    def x0(self) -> np.ndarray:
        """Positions at t = 0 [m], shape (nc,)."""
        return self._x0

    def positions(self, t) -> np.ndarray:
        """Positions [m] at time(s) ``t`` [s]: shape (nc,) for a scalar, (nt, nc) else."""
        if np.ndim(t) == 0:
            return self._x0 + self.speed * float(t)
        return self._x0 + self.speed * np.asarray(t, dtype=float)[..., None]

    def reference(self, t):
        """Position of the vehicle reference point [m] at time(s) ``t`` [s]."""
        return self.x_ref0 + self.speed * np.asarray(t, dtype=float)

    def subset(self, index) -> ContactKinematics:
        """The kinematics of the contacts ``index`` only."""
        return ContactKinematics(self.x_ref0, tuple(np.asarray(self.offsets)[index]),
                                 self.speed)

    def time_at(self, x, j: int) -> float:
        """The time [s] contact ``j`` reaches position ``x`` [m] (speed > 0)."""
        return (float(x) - self._x0[j]) / self.speed


def on_span(x, L: float) -> np.ndarray:
    """Boolean mask of contact positions ``x`` [m] lying on the span [0, L]."""
    x = np.asarray(x, dtype=float)
    return (x >= 0.0) & (x <= L)


def contact_rows(basis: Basis, x, order: int = 1):
    """Rows ``phi(x_j)``, ``phi'(x_j)`` (and ``phi''(x_j)`` for ``order`` 2) for contacts
    at ``x`` [m], zero off the span.

    Returns
    -------
    Phi, dPhi[, d2Phi] : ndarray, shape (nc, n)
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    mask = on_span(x, basis.L)
    if mask.all():
        return basis.eval_all(x)[:order + 1]
    # off the span the rows are evaluated at the nearest support (an eigenfunction of the
    # clamped beam grows like e^(beta |x|) outside: never inf * 0), then zeroed
    rows = basis.eval_all(np.clip(x, 0.0, basis.L))[:order + 1]
    m = mask[:, None]
    return tuple(np.where(m, r, 0.0) for r in rows)
