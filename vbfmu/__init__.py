"""vbfmu: vehicle-bridge interaction and vehicle vibration on FMI 2.0 co-simulation.

The Python entry points (see :mod:`vbfmu.api`)::

    import vbfmu
    res = vbfmu.simulate("experiments/seed_bridge.yaml")        # co-simulation of FMUs
    ref = vbfmu.simulate("experiments/seed_bridge.yaml", solver="monolithic")
    res.to_csv("results.csv"); res.plot()

Layout
------
physics/     numpy-only physics, defined once; bundled into the FMUs, used by the
             monolithic solver and by the analyses.
vehicles.py  the vehicle registry (one definition per type; the types are in models/).
config/      experiment YAML schema (generated from the registries) and loader.
scenario.py  an experiment as physics objects, time span and events.
monolithic/  reference solver of the coupled system.
cosim/       FMI co-simulation master on fmpy.
fmu/         the FMU models and their two backends: native C (generated) and pythonfmu.
ssp/         the coupled system as an SSP file: export, read, run (docs/ssp.md).
analysis/    modal analysis, FRF, comfort, sweeps, comparisons; halfcar/ the seed's
             Lagrange derivation; plots/ the figures; commands/ the CLI.
"""

from __future__ import annotations

__version__ = "0.2.0"


def _console_script() -> bool:
    import os
    import sys

    return bool(sys.argv) and os.path.basename(sys.argv[0]) in ("vbfmu", "vbfmu.exe")


if _console_script():
    # Ctrl-C and SIGTERM are orderly from the first line of vbfmu the console script runs
    # (before the imports of vbfmu.cli, not only from main()); see vbfmu.interrupts
    from . import _markers, interrupts

    interrupts.defer_until_main()
    _markers.reached("import")

__all__ = ["VEHICLES", "Experiment", "SimulationResult", "__version__", "build_fmus",
           "build_vehicle", "compare", "export_ssp", "load_experiment", "register_vehicle",
           "run_ssp", "simulate"]

_LAZY = {
    "simulate": "vbfmu.api", "load_experiment": "vbfmu.api", "build_fmus": "vbfmu.api",
    "compare": "vbfmu.api", "SimulationResult": "vbfmu.results",
    "Experiment": "vbfmu.config.experiment", "VEHICLES": "vbfmu.vehicles",
    "register_vehicle": "vbfmu.vehicles", "build_vehicle": "vbfmu.vehicles",
    "export_ssp": "vbfmu.ssp", "run_ssp": "vbfmu.ssp",
}


def __getattr__(name: str):
    """The public API, imported on first use (``import vbfmu`` stays light)."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vbfmu' has no attribute {name!r}")
