"""Experiment files: schema (pydantic) and loader with one-line, actionable errors."""

from .experiment import Experiment
from .loader import load_experiment

__all__ = ["Experiment", "load_experiment"]
