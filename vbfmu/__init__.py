"""vbfmu: vehicle-bridge interaction and vehicle vibration on FMI 2.0 co-simulation.

Layout
------
physics/   numpy-only physics, defined once; bundled into the FMUs, used by the
           monolithic solver and by the analyses.
config/    experiment YAML schema and loader (validated before any work).
halfcar/   seed Task 1: symbolic derivation, modal analysis, frequency response.
monolithic/ reference solver of the coupled vehicle-bridge system.
cosim/     FMI co-simulation master on fmpy.
fmu/       the pythonfmu build step.
"""

__version__ = "0.1.0"
