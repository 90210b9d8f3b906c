"""The monolithic (reference) coupled vehicle-bridge solver."""

from .settings import METHODS, MonolithicSettings
from .solver import Trajectory, integrate, segments, solve_monolithic

__all__ = ["METHODS", "MonolithicSettings", "Trajectory", "integrate", "segments",
           "solve_monolithic"]
