"""Analyses of simulation results (ride comfort, ...); may use scipy, unlike physics/."""
