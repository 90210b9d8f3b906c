"""Seed Task 1 analyses of the 5-DOF half car: symbolic derivation (sympy, Lagrange),
modal analysis, frequency response to the sine road, plots and the report.

The numbers come from :mod:`vbfmu.physics.halfcar` (numpy only), which the tests check
against the symbolic derivation in :mod:`vbfmu.halfcar.derivation`.
"""
