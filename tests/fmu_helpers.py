"""Shared helpers of the FMU tests: build the seed FMUs once per session, drive them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SEED = REPO / "experiments" / "seed_bridge.yaml"


def seed_scenario(path=SEED, **updates):
    """The seed scenario (optionally with top-level experiment sections replaced)."""
    import yaml

    from vbfmu.config.loader import validate_experiment
    from vbfmu.scenario import build_scenario

    data = yaml.safe_load(Path(path).read_text())
    for k, v in updates.items():
        data[k] = v
    return build_scenario(validate_experiment(data, str(path)))


class Slave:
    """A small fmpy FMU2Slave wrapper: names instead of value references."""

    def __init__(self, path, name="inst", start_values=None, t0=0.0, logger=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(loggingOn=logger is not None,
                             **({"callbacks": None} if logger is None else {}))
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.set(start_values or {})

    def set(self, values: dict):
        reals = {k: v for k, v in values.items() if self.var[k].type == "Real"}
        bools = {k: v for k, v in values.items() if self.var[k].type == "Boolean"}
        if reals:
            self.fmu.setReal([self.vr[k] for k in reals], [float(v) for v in reals.values()])
        if bools:
            self.fmu.setBoolean([self.vr[k] for k in bools], [bool(v) for v in bools.values()])

    def get(self, names):
        return np.array(self.fmu.getReal([self.vr[k] for k in names]))

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
