"""The monolithic (reference) coupled vehicle-bridge solver."""

from .solver import METHODS, segments, solve_monolithic

__all__ = ["METHODS", "segments", "solve_monolithic"]
