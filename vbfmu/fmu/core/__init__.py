"""The vbfmu FMU models (vehicle, bridge, road, impulse source), independent of their packaging.

Bundled into every pythonfmu FMU, driven in process by the master
(:mod:`vbfmu.cosim.inprocess`), and the variable tables the native FMUs and the model
descriptions are generated from. Imports numpy and the bundled physics only.
"""
