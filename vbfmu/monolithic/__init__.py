"""The monolithic (reference) coupled vehicle-bridge solver.

The solver (and scipy.integrate, ~0.6 s to import) is loaded on first use, so reading an
experiment (which validates ``monolithic:`` with :mod:`.settings`) does not pay for it.
"""

from .settings import METHODS, MonolithicSettings

__all__ = ["METHODS", "MonolithicSettings", "Trajectory", "integrate", "segments",
           "solve_monolithic"]

_SOLVER = ("Trajectory", "integrate", "segments", "solve_monolithic")


def __getattr__(name):
    if name in _SOLVER:
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
