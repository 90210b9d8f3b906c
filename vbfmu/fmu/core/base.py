"""What every vbfmu FMU is, independent of how it is packaged.

An :class:`FmuModel` is the behaviour of one FMU: its variable table (:class:`Variable`:
name, causality, type, start, unit, description, direct dependencies, bounds), its
parameter/input/output storage, the FMI life cycle (experiment set-up, initialization,
doStep) and its full state. The same classes run

* inside the pythonfmu FMUs (:mod:`vbfmu.fmu.pythonfmu_slave` registers the table with
  pythonfmu and forwards every call),
* in process, as co-simulation slaves of the master (:mod:`vbfmu.cosim.inprocess`: the
  master's tests run on the shipped model code, no FMU packaging needed),
* as the variable table the native (C) FMUs and the modelDescription are generated from.

Errors: a bad parameter raises ``ValueError`` naming it in :meth:`exit_initialization`; a
non-finite input makes :meth:`do_step` return a message (fmi2Discard) with the state
untouched.

This module is bundled into every pythonfmu FMU: it imports numpy, the standard library
and the bundled physics only (relative imports).
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ...physics.params import Param, check_params


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Parameters
    ----------
    name : str
    causality : str
        ``"parameter"`` (fixed, set before initialization), ``"input"`` or ``"output"``
        (continuous).
    type : str
        ``"Real"`` or ``"Boolean"``.
    start : float or bool
        Start value (parameters, inputs).
    unit : str
        FMI unit string (``"m"``, ``"N.s"``, ...; ``""`` for none).
    description : str
    depends_on : tuple of str
        Outputs: the inputs they depend on directly (``ModelStructure``).
    param : Param, optional
        Parameters: name, unit and bounds checked at initialization.
    derivative_of : tuple (str, int), optional
        Inputs that are the ``order``-th rate of another input (``der_w_1`` is
        ``("w_1", 1)``): what ``fmi2SetRealInputDerivatives`` writes in a native FMU.
    """

    name: str
    causality: str
    type: str = "Real"
    start: float | bool | None = None
    unit: str = ""
    description: str = ""
    depends_on: tuple[str, ...] = ()
    param: Param | None = None
    derivative_of: tuple[str, int] | None = None

    def spec(self) -> dict:
        """JSON-able form."""
        d = {"name": self.name, "causality": self.causality, "type": self.type,
             "start": self.start, "unit": self.unit, "description": self.description,
             "depends_on": list(self.depends_on)}
        if self.param is not None:
            d["bounds"] = self.param.bounds()
        if self.derivative_of is not None:
            d["derivative_of"] = list(self.derivative_of)
        return d


def parameter(p: Param, start=None) -> Variable:
    """The parameter variable of ``p`` (start: ``start``, else the default, else 0)."""
    s = start if start is not None else (p.default if p.default is not None else 0.0)
    return Variable(p.name, "parameter", start=float(s), unit=p.unit,
                    description=p.description, param=p)


class FmuModel:
    """Base class of the vbfmu FMU models (subclass contract):

    1. :meth:`declare` yields the :class:`Variable` table from the structure (the order
       is the order of the value references);
    2. :meth:`_setup` builds the physics from the parameter values ``self.p`` (raise
       ``ValueError`` naming the parameter); :meth:`_init_state` sets the state from the
       start parameters; :meth:`_step` advances the state by ``h`` from the inputs
       ``self.u`` (and moves inputs that are not set again along their polynomial);
       :meth:`_compute` returns the output values in declaration order;
    3. ``state_attrs`` lists the internal state attributes (NumPy arrays or JSON-able
       values) saved with the FMU state besides parameters, inputs and time;
    4. ``feedthrough = False`` when no output depends directly on an input: outputs are
       then computed at the end of each step and of initialization only.

    Parameters
    ----------
    structure : dict
        Structural data of this FMU (the build writes it into the FMU's resources).
    """

    kind = ""
    state_attrs: tuple = ()
    feedthrough = True

    def __init__(self, structure: dict):
        self.structure = structure
        self.variables: list[Variable] = list(self.declare(structure))
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names):
            raise ValueError(f"{type(self).__name__}: variable names repeat")
        self.params = [v for v in self.variables if v.causality == "parameter"]
        self.inputs = [v for v in self.variables if v.causality == "input"]
        self.outputs_ = [v for v in self.variables if v.causality == "output"]
        self.p = {v.name: (bool(v.start) if v.type == "Boolean" else float(v.start or 0.0))
                  for v in self.params}
        self.in_index = {v.name: i for i, v in enumerate(self.inputs)}
        self.out_index = {v.name: i for i, v in enumerate(self.outputs_)}
        self.u = np.array([float(v.start or 0.0) for v in self.inputs])
        self._y = np.full(len(self.outputs_), math.nan)
        self.dirty = True
        self.t = 0.0
        self.initialized = False
        self._setup_for = None

    # -- subclass hooks ------------------------------------------------------------------
    def declare(self, structure: dict) -> Iterable[Variable]:
        raise NotImplementedError

    def _setup(self) -> None:
        raise NotImplementedError

    def _init_state(self) -> None:
        raise NotImplementedError

    def _step(self, h: float) -> None:
        raise NotImplementedError

    def _compute(self) -> np.ndarray:
        raise NotImplementedError

    # -- the table -----------------------------------------------------------------------
    def table(self) -> list[dict]:
        """The variable table, JSON-able (value reference = position)."""
        return [dict(v.spec(), vr=i) for i, v in enumerate(self.variables)]

    def units(self) -> dict[str, str]:
        return {v.name: v.unit for v in self.variables if v.unit}

    def model_structure(self) -> dict[str, list[str]]:
        """Output name -> the inputs it depends on directly."""
        return {v.name: list(v.depends_on) for v in self.outputs_}

    # -- values --------------------------------------------------------------------------
    def set_parameter(self, name: str, value) -> None:
        v = self.p[name]
        self.p[name] = bool(value) if isinstance(v, bool) else float(value)
        self.dirty = True

    def set_input(self, i: int, value: float) -> None:
        self.set_inputs(np.array([i]), np.array([float(value)]))

    def set_inputs(self, idx: np.ndarray, values: np.ndarray) -> None:
        """Set the inputs at positions ``idx`` (what fmi2SetReal does for inputs)."""
        self.u[idx] = values
        if self.feedthrough or not self.initialized:
            self.dirty = True

    def output_values(self) -> np.ndarray:
        """The outputs in declaration order (recomputed when stale)."""
        if self.dirty:
            self._refresh()
        return self._y

    def get(self, name: str):
        """Any variable's present value by name."""
        if name in self.p:
            return self.p[name]
        if name in self.in_index:
            return float(self.u[self.in_index[name]])
        return float(self.output_values()[self.out_index[name]])

    def _refresh(self):
        if not self.initialized:  # outputs read in initialization mode
            try:
                self._ensure_setup()
                self._init_state()
            except Exception:  # noqa: BLE001 - bad parameters show as NaN outputs here
                self._y = np.full(len(self.outputs_), math.nan)
                self.dirty = False
                return
        self._y = np.asarray(self._compute(), dtype=float)
        self.dirty = False

    # -- life cycle ----------------------------------------------------------------------
    def setup_experiment(self, start_time: float) -> None:
        self.t = float(start_time)
        self.dirty = True

    def check_parameters(self) -> None:
        """ValueError naming the first parameter that is not finite or out of bounds."""
        for name, v in self.p.items():
            if not isinstance(v, bool) and not math.isfinite(v):
                raise ValueError(f"parameter {name} = {v!r} is not finite")
        check_params([v.param for v in self.params if v.param is not None], self.p)

    def _ensure_setup(self):
        """Run :meth:`_setup` unless it already ran for the current parameter values."""
        if self._setup_for != self.p:
            self.check_parameters()
            self._setup()
            self._setup_for = dict(self.p)

    def exit_initialization(self) -> None:
        """Check the parameters, build the physics, set the initial state.

        Raises
        ------
        ValueError
            A bad parameter (the message names it and its bound).
        """
        self._ensure_setup()
        self._init_state()
        self.initialized = True
        self.dirty = True
        if not self.feedthrough:
            self._refresh()

    def do_step(self, current_time: float, step_size: float) -> str | None:
        """Advance by ``step_size``; an error message (fmi2Discard, state unchanged) or
        None."""
        if not np.isfinite(self.u).all():
            bad = ", ".join(f"{self.inputs[i].name} = {float(self.u[i])!r}"
                            for i in np.flatnonzero(~np.isfinite(self.u)))
            return (f"doStep at t = {current_time:.17g} s refused: non-finite input {bad}; "
                    "state unchanged")
        if not (step_size > 0 and math.isfinite(step_size)):
            return f"doStep refused: step size {step_size!r} must be > 0"
        try:
            self._step(float(step_size))  # assigns the new state only at its end
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            return f"doStep at t = {current_time:.17g} s failed: {exc}"
        self.t = float(current_time) + float(step_size)
        self.dirty = True
        if not self.feedthrough:
            self._refresh()
        return None

    # -- state ---------------------------------------------------------------------------
    def get_state(self) -> dict:
        state = {"t": self.t, "p": dict(self.p), "u": self.u.copy(),
                 "initialized": self.initialized, "y": self._y.copy(), "dirty": self.dirty}
        for name in self.state_attrs:
            v = getattr(self, name)
            state[name] = v.copy() if isinstance(v, np.ndarray) else v
        return state

    def set_state(self, state: dict) -> None:
        self.p = dict(state["p"])
        self.u = np.array(state["u"], dtype=float)
        self.t = float(state["t"])
        self.initialized = bool(state["initialized"])
        if self.initialized:
            self._ensure_setup()
        for name in self.state_attrs:
            v = state[name]
            setattr(self, name, v.copy() if isinstance(v, np.ndarray) else v)
        self._y = np.array(state["y"], dtype=float)
        self.dirty = bool(state["dirty"])

    @staticmethod
    def state_to_bytes(state: dict) -> bytes:
        def enc(v):
            if isinstance(v, np.ndarray):
                return {"__ndarray__": base64.b64encode(np.ascontiguousarray(v).tobytes())
                        .decode("ascii"), "dtype": v.dtype.str, "shape": list(v.shape)}
            if isinstance(v, dict):
                return {"__dict__": {k: enc(x) for k, x in v.items()}}
            if isinstance(v, (np.floating, np.integer, np.bool_)):
                return v.item()
            return v

        return json.dumps({k: enc(v) for k, v in state.items()}).encode("utf-8")

    @staticmethod
    def state_from_bytes(data: bytes) -> dict:
        def dec(v):
            if isinstance(v, dict) and "__ndarray__" in v:
                a = np.frombuffer(base64.b64decode(v["__ndarray__"]), dtype=np.dtype(v["dtype"]))
                return a.reshape(v["shape"]).copy()
            if isinstance(v, dict) and "__dict__" in v:
                return {k: dec(x) for k, x in v["__dict__"].items()}
            return v

        return {k: dec(v) for k, v in json.loads(bytes(data).decode("utf-8")).items()}
