"""Road profiles r(x) [m] (upward positive) under the contacts.

A profile gives the elevation ``r(x)`` and slope ``r'(x)``; a contact moving at speed v
sees the ground velocity ``v r'(x)``. The same profile can lie on a rigid road or on the
bridge deck (where it adds to the deflection under the contact).
"""

from __future__ import annotations

import numpy as np


class RoadProfile:
    """Base class: subclasses implement :meth:`elevation` and :meth:`slope`."""

    def elevation(self, x):
        """Elevation r(x) [m] at positions ``x`` [m]."""
        raise NotImplementedError

    def slope(self, x):
        """Slope dr/dx [-] at positions ``x`` [m]."""
        raise NotImplementedError

    def motion(self, x, v):
        """Ground displacement and velocity ``(r(x), v r'(x))`` seen by contacts at ``x``."""
        return self.elevation(x), v * self.slope(x)


class FlatRoad(RoadProfile):
    """r(x) = 0."""

    def elevation(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))

    def slope(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))


class SineRoad(RoadProfile):
    """The seed's road ``r(x) = y0 sin(x / Lr)``.

    Parameters
    ----------
    y0 : float
        Amplitude [m].
    Lr : float
        Length scale [m] (wavelength 2 pi Lr); at speed v the circular frequency is v / Lr.
    """

    def __init__(self, y0: float, Lr: float):
        self.y0, self.Lr = float(y0), float(Lr)

    def elevation(self, x):
        return self.y0 * np.sin(np.asarray(x, dtype=float) / self.Lr)

    def slope(self, x):
        return self.y0 / self.Lr * np.cos(np.asarray(x, dtype=float) / self.Lr)
