"""Seed Task 1: the 5-DOF half car's equations of motion derived from its energies by
Lagrange's equations (sympy), :mod:`vbfmu.halfcar.derivation`.

The vehicle itself is the registered type ``halfcar_5dof`` (``models/halfcar_5dof.py``);
the tests check that its matrices equal the derived ones, symbol for symbol. The modal
analysis and frequency response that Task 1 asks for work for any vehicle and live in
:mod:`vbfmu.analysis`.
"""
