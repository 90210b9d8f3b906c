"""Shared helpers of the FMU tests: build the seed FMUs once per session, drive them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SEED = REPO / "experiments" / "seed_bridge.yaml"
#: the seed experiment's communication step [s] (master.step), the FMUs' DefaultExperiment
SEED_STEP = 1e-3


def seed_scenario(path=SEED, **updates):
    """The seed scenario (optionally with top-level experiment sections replaced)."""
    import yaml

    from vbfmu.config.loader import validate_experiment
    from vbfmu.scenario import build_scenario

    data = yaml.safe_load(Path(path).read_text())
    for k, v in updates.items():
        data[k] = v
    return build_scenario(validate_experiment(data, str(path)))


#: every FMU log message of the session: (instance name, status, category, message)
MESSAGES: list = []
_CALLBACKS = []


def _record(instance, status, category, text):
    MESSAGES.append((instance, status, category, text))


def _callbacks():
    """fmi2 callbacks whose logger appends to :data:`MESSAGES`, through the process-wide
    logger of :func:`vbfmu.cosim.slave.fmi2_callbacks` (fmpy's native logger proxy is one
    global pointer: every FMU of the process must go through that one callback)."""
    if _CALLBACKS:
        return _CALLBACKS[0]
    from vbfmu.cosim.slave import fmi2_callbacks

    cb = fmi2_callbacks(_record)
    _CALLBACKS.append(cb)
    return cb


class Slave:
    """A small fmpy FMU2Slave wrapper: names instead of value references; the FMU's log
    messages are collected in ``self.messages``."""

    def __init__(self, path, name="inst", start_values=None, t0=0.0, init=True):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.name = name
        self._first = len(MESSAGES)
        self.fmu.instantiate(callbacks=_callbacks(), loggingOn=True)
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.set(start_values or {})
        if init:
            self.fmu.exitInitializationMode()

    @property
    def messages(self) -> list:
        """``(status, category, message)`` logged by this instance."""
        return [m[1:] for m in MESSAGES[self._first:] if m[0] == self.name]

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
            import shutil

            shutil.rmtree(self.dir, ignore_errors=True)
