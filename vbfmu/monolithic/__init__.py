"""The monolithic (reference) coupled vehicle-bridge solver."""

from .solver import METHODS, Trajectory, integrate, segments, solve_monolithic

__all__ = ["METHODS", "Trajectory", "integrate", "segments", "solve_monolithic"]
