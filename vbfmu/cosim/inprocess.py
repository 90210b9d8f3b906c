"""The FMU models driven in process, through the same slave interface as an FMU.

:class:`InProcessSlave` wraps one :class:`~vbfmu.fmu.core.base.FmuModel` - exactly the
code a pythonfmu FMU runs - so the master's tests (and ``run_cosim(...,
backend="inprocess")``) exercise the shipped models without packaging them: same
variables, same start values, same statuses (a bad parameter fails
``fmi2ExitInitializationMode``, a non-finite input makes ``fmi2DoStep`` discard).
"""

from __future__ import annotations

import numpy as np

from ..errors import FmuCallError
from .slave import RealPort, SlaveBase


class InProcessSlave(SlaveBase):
    """An FMU model as a co-simulation slave, without FMI packaging.

    Parameters
    ----------
    model : vbfmu.fmu.core.base.FmuModel
    name : str
        Instance name used in messages.
    """

    can_get_set_state = True

    def __init__(self, model, name: str):
        super().__init__()
        self.model = model
        self.name = name
        self.variables = {v.name: v.causality for v in model.variables}
        self._register()

    def _fail(self, function: str, status: str, detail: str) -> FmuCallError:
        err = FmuCallError(self.name, function, f"status {status}; FMU says: {detail}")
        err.status = status
        return err

    # -- life cycle --------------------------------------------------------------------
    def setup(self, t_start: float, start_values: dict, t_stop: float | None = None):
        self.require(list(start_values))
        m = self.model
        m.setup_experiment(t_start)
        for name, value in start_values.items():
            if name in m.p:
                m.set_parameter(name, value)
            elif name in m.in_index:
                m.set_input(m.in_index[name], float(value))
            else:
                raise self._fail("fmi2SetReal", "Error", f"{name} cannot be set (output)")

    def exit_initialization(self):
        try:
            self.model.exit_initialization()
        except ValueError as exc:
            raise self._fail("fmi2ExitInitializationMode", "Error", str(exc)) from None

    # -- values ------------------------------------------------------------------------
    def getReal(self, names) -> np.ndarray:
        return np.array([self.model.get(n) for n in names], dtype=float)

    def setReal(self, names, values) -> None:
        m = self.model
        for n, v in zip(names, values, strict=True):
            if n in m.in_index:
                m.set_input(m.in_index[n], float(v))
            elif n in m.p and not m.initialized:
                m.set_parameter(n, v)
            else:
                raise self._fail("fmi2SetReal", "Error", f"{n!r} cannot be set now")

    def doStep(self, t: float, h: float) -> None:
        err = self.model.do_step(t, h)
        if err is not None:
            raise self._fail("fmi2DoStep", "Discard", err)

    def real_port(self, names) -> RealPort:
        self.require(names)
        m = self.model
        names = list(names)
        if names and all(n in m.in_index for n in names):
            return _InputPort(self, names)
        if names and all(n in m.out_index for n in names):
            return _OutputPort(self, names)
        return RealPort(self, names)

    # -- state -------------------------------------------------------------------------
    def getFMUstate(self):
        return self.model.get_state()

    def setFMUstate(self, state) -> None:
        self.model.set_state(state)


class _InputPort(RealPort):
    """Writes a fixed list of inputs straight into the model's input vector."""

    def __init__(self, slave: InProcessSlave, names):
        super().__init__(slave, names)
        m = slave.model
        self._model = m
        self._idx = np.array([m.in_index[n] for n in names])

    def get(self) -> np.ndarray:
        self.buffer[:] = self._model.u[self._idx]
        return self.buffer

    def send(self) -> None:
        self._model.set_inputs(self._idx, self.buffer)


class _OutputPort(RealPort):
    """Reads a fixed list of outputs straight from the model's output vector."""

    def __init__(self, slave: InProcessSlave, names):
        super().__init__(slave, names)
        m = slave.model
        self._model = m
        self._idx = np.array([m.out_index[n] for n in names])

    def get(self) -> np.ndarray:
        np.take(self._model.output_values(), self._idx, out=self.buffer)
        return self.buffer

    def into(self, row):
        model, idx = self._model, self._idx

        def read():
            np.take(model.output_values(), idx, out=row)
        return read

    def send(self) -> None:
        raise FmuCallError(self.slave.name, "fmi2SetReal", "outputs cannot be set")
