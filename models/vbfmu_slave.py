"""Common base of the vbfmu pythonfmu model classes.

What every vbfmu FMU shares:

* variables are registered with a unit, a description and, for outputs, the inputs they
  depend on directly (:meth:`VbfmuSlave.model_structure`); the build step writes these
  into the modelDescription (pythonfmu has no units and no dependencies);
* the whole FMU state, NumPy arrays included, is saved by fmi2GetFMUstate and serialized
  to JSON by fmi2SerializeFMUstate (pythonfmu's default keeps only registered variables);
* structural data (DOF names, number of modes, ...) come from ``vbfmu_structure.json`` in
  the FMU resources, written by the build step, so one model file serves every structure;
* errors: a bad parameter raises in exitInitializationMode after logging which parameter
  and why (pythonfmu 0.7.0 reports every Python exception as fmi2Fatal); a non-finite
  input makes doStep log the input and return ``False`` (fmi2Discard) with the state left
  untouched, so the host survives and may retry.

This module is bundled into every FMU under a package name unique to the build; it may
import only numpy, the standard library and pythonfmu.
"""

from __future__ import annotations

import atexit
import base64
import ctypes
import json
import math
import os
import sys
import threading
from pathlib import Path

import numpy as np
from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Real
from pythonfmu.enums import Fmi2Initial, Fmi2Status, Fmi2Variability

STRUCTURE_FILE = "vbfmu_structure.json"


def _hold_module_dict(cls) -> None:
    """Compensate pythonfmu 0.7.0's reference leak on the model module's namespace.

    Its native ``findClass`` (run once per fmi2Instantiate) decrements the reference count
    of the model module's ``__dict__`` without having incremented it; after a few
    instances the namespace is freed and the host crashes. One increment per instance
    balances it exactly (a direct instantiation, as in unit tests, only leaks a reference).
    """
    mod = sys.modules.get(cls.__module__)
    if mod is not None:
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(mod.__dict__))


_EXIT_GUARDS: dict = {}


def _guard_process_exit(resources) -> None:
    """Keep pythonfmu 0.7.0's binary from corrupting the heap when the process exits.

    Its library keeps a static ``shared_ptr<PyState>`` and also resets it from an ELF
    destructor (``finalizePythonInterpreter``); at exit the C++ static destructor runs
    first, then the ELF destructor releases the freed object again ("corrupted
    double-linked list", found with valgrind). Calling ``finalizePythonInterpreter()``
    from an ``atexit`` hook empties the pointer while everything is intact, so both later
    releases are no-ops. Only in a Python host: when the FMU itself started Python (a
    native host), Python's exit is that very finalization and must not re-enter it.
    """
    if resources is None or not sys.platform.startswith("linux"):
        return
    if threading.main_thread().native_id != os.getpid():
        return  # Python was started by the FMU's own thread
    for so in (Path(resources).parent / "binaries" / "linux64").glob("*.so"):
        key = str(so.resolve())
        if key in _EXIT_GUARDS:
            continue
        try:
            lib = ctypes.CDLL(key)
            fn = lib.finalizePythonInterpreter
        except (OSError, AttributeError):
            continue
        fn.restype, fn.argtypes = None, []
        _EXIT_GUARDS[key] = (lib, fn)   # keeps the library loaded until the hook ran
        atexit.register(fn)


class VbfmuSlave(Fmi2Slave):
    """Base class of the vbfmu FMUs (subclass contract below).

    Subclasses

    1. call ``super().__init__(**kwargs)``, then register their variables with
       :meth:`_param`, :meth:`_input` and :meth:`_output`;
    2. implement :meth:`_setup` (build the physics from the parameters; raise
       ``ValueError`` naming the parameter), :meth:`_init_state` (state from the start
       parameters), :meth:`_step` (advance the state by ``h`` from the validated inputs)
       and :meth:`_compute_outputs` (fill ``self._out`` at time ``self._t``);
    3. list their internal state attributes (NumPy arrays or JSON-able values) in
       ``state_attrs``; parameters and inputs are saved automatically.

    Parameters
    ----------
    structure : dict, optional
        Structural data; default: read ``vbfmu_structure.json`` from ``resources``.
    """

    #: names of internal attributes saved with the FMU state (besides _p, _in, _t)
    state_attrs: tuple = ()
    #: False: no output depends directly on an input; outputs are then computed at the end
    #: of a step (and of initialization) and setting an input does not change them
    feedthrough: bool = True

    def __init__(self, structure: dict | None = None, **kwargs):
        super().__init__(**kwargs)
        _hold_module_dict(type(self))
        _guard_process_exit(kwargs.get("resources"))
        if structure is None:
            res = kwargs.get("resources")
            if res is None:
                raise FileNotFoundError("no resources folder and no structure given")
            structure = json.loads((Path(res) / STRUCTURE_FILE).read_text())
        self.structure = structure
        de = structure.get("default_experiment") or {}
        self.default_experiment = DefaultExperiment(
            start_time=de.get("start_time", 0.0), stop_time=de.get("stop_time"),
            step_size=de.get("step_size"))
        self.modelName = structure.get("model_identifier", self.modelName)
        self.description = structure.get("description", self.description)
        self.author = "vbfmu"
        self.version = structure.get("key", "")[:12] or None
        self._p: dict = {}          # parameter values by name
        self._in_names: list = []   # input names, in the order of self._in
        self._in = np.zeros(0)      # input values
        self._out: dict = {}        # output values by name (valid when not self._dirty)
        self._dirty = True
        self._units: dict = {}      # variable name -> unit
        self._deps: dict = {}       # output name -> list of input names it depends on
        self._t = 0.0
        self._initialized = False
        self._setup_for = None      # parameter values the derived physics was built for

    # -- registration -------------------------------------------------------------------
    def _param(self, name: str, start, description: str, unit: str | None = None,
               boolean: bool = False):
        """Register a fixed parameter ``name`` with its start value."""
        self._p[name] = bool(start) if boolean else float(start)

        def get(n=name):
            return self._p[n]

        def set_(v, n=name):
            self._p[n] = bool(v) if boolean else float(v)
            self._dirty = True

        cls = Boolean if boolean else Real
        self.register_variable(cls(name, causality=Fmi2Causality.parameter,
                                   variability=Fmi2Variability.fixed,
                                   initial=Fmi2Initial.exact, description=description,
                                   getter=get, setter=set_))
        if unit:
            self._units[name] = unit

    def _input(self, name: str, description: str, unit: str | None = None,
               start: float = 0.0):
        """Register a continuous Real input ``name`` (stored in ``self._in``)."""
        i = len(self._in_names)
        self._in_names.append(name)
        self._in = np.append(self._in, float(start))

        def get(i=i):
            return self._in[i]

        def set_(v, i=i):
            self._in[i] = v
            if self.feedthrough or not self._initialized:
                self._dirty = True

        self.register_variable(Real(name, causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous,
                                    description=description, getter=get, setter=set_))
        if unit:
            self._units[name] = unit
        return i

    def _output(self, name: str, description: str, unit: str | None = None,
                depends_on=()):
        """Register a continuous Real output; ``depends_on``: inputs it depends on directly."""

        def get(n=name):
            if self._dirty:
                self._refresh()
            return self._out[n]

        self.register_variable(Real(name, causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous,
                                    initial=Fmi2Initial.calculated, description=description,
                                    getter=get))
        if unit:
            self._units[name] = unit
        self._deps[name] = list(depends_on)

    def model_structure(self) -> dict:
        """Output name -> names of the inputs it depends on directly (for the build step)."""
        return {k: list(v) for k, v in self._deps.items()}

    def units(self) -> dict:
        """Variable name -> unit string (for the build step)."""
        return dict(self._units)

    # -- subclass hooks -------------------------------------------------------------------
    def _setup(self) -> None:
        raise NotImplementedError

    def _step(self, h: float) -> None:
        raise NotImplementedError

    def _compute_outputs(self) -> None:
        raise NotImplementedError

    def _init_state(self) -> None:
        """Set the internal state from the start-value parameters."""
        raise NotImplementedError

    def _refresh(self):
        if not self._initialized:  # outputs read in initialization mode
            try:
                self._ensure_setup()
                self._init_state()
            except ValueError:
                self._out = {n: math.nan for n in self._deps}
                self._dirty = False
                return
        self._compute_outputs()
        self._dirty = False

    # -- FMI life cycle -------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None):
        self._t = float(start_time)
        self._dirty = True

    def _fail(self, msg: str, exc=ValueError):
        """Log ``msg`` as an error and raise (the FMI call then fails).

        pythonfmu 0.7.0 releases its references to the class, the instance and the log
        queue both when it catches the exception and again when the instance is freed;
        one extra reference to each keeps the host's interpreter intact.
        """
        self.log(msg, Fmi2Status.error)
        for obj in (type(self), self, self.log_queue):
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        raise exc(msg)

    def exit_initialization_mode(self):
        for name, v in self._p.items():
            if not isinstance(v, bool) and not math.isfinite(v):
                self._fail(f"parameter {name} = {v!r} is not finite")
        try:
            self._ensure_setup()
        except ValueError as exc:
            self._fail(f"invalid parameter ({exc})" if "parameter" not in str(exc) else str(exc))
        self._init_state()
        self._initialized = True
        self._dirty = True
        if not self.feedthrough:
            self._refresh()

    def _ensure_setup(self):
        """Run :meth:`_setup` unless it already ran for the current parameter values."""
        if self._setup_for != self._p:
            self._setup()
            self._setup_for = dict(self._p)

    def bad_inputs(self) -> list:
        """Names of inputs holding NaN or infinite values."""
        bad = ~np.isfinite(self._in)
        return [self._in_names[i] for i in np.flatnonzero(bad)]

    def do_step(self, current_time: float, step_size: float) -> bool:
        bad = [] if np.isfinite(self._in).all() else self.bad_inputs()
        if bad:
            vals = ", ".join(f"{n} = {float(self._in[self._in_names.index(n)])!r}"
                             for n in bad)
            self.log(f"doStep at t = {current_time:.17g} s refused: non-finite input "
                     f"{vals}; state unchanged", Fmi2Status.error)
            return False
        if not (step_size > 0 and math.isfinite(step_size)):
            self.log(f"doStep refused: step size {step_size!r} must be > 0",
                     Fmi2Status.error)
            return False
        try:
            self._step(float(step_size))
        except Exception as exc:  # an exception would become fmi2Fatal in pythonfmu
            self.log(f"doStep at t = {current_time:.17g} s failed: {exc}", Fmi2Status.error)
            return False
        self._t = float(current_time) + float(step_size)
        self._dirty = True
        if not self.feedthrough:
            self._refresh()
        return True

    # -- fmi2GetReal / fmi2SetReal --------------------------------------------------------
    def _real_accessors(self):
        """``(getters, setters)``: value reference -> accessor of every Real variable
        (rebuilt when variables were registered since; pythonfmu looks each one up and
        type-checks it on every call)."""
        acc = self.__dict__.get("_real_acc")
        if acc is None or acc[0] != len(self.vars):
            reals = [(vr, v) for vr, v in self.vars.items() if isinstance(v, Real)]
            acc = (len(self.vars), {vr: v.getter for vr, v in reals},
                   {vr: v.setter for vr, v in reals if v.setter is not None})
            self._real_acc = acc
        return acc[1], acc[2]

    def get_real(self, vrs):
        getters = self._real_accessors()[0]
        try:
            return [float(getters[vr]()) for vr in vrs]
        except KeyError:
            return super().get_real(vrs)   # raises pythonfmu's TypeError for the bad one

    def set_real(self, vrs, values):
        setters = self._real_accessors()[1]
        try:
            fns = [setters[vr] for vr in vrs]
        except KeyError:
            return super().set_real(vrs, values)
        for fn, value in zip(fns, values, strict=False):
            fn(value)
        return None

    # -- FMU state ------------------------------------------------------------------------
    def _get_fmu_state(self) -> dict:
        state = {"_t": self._t, "_p": dict(self._p), "_in": self._in.copy(),
                 "_initialized": self._initialized, "_out": dict(self._out),
                 "_dirty": self._dirty}
        for name in self.state_attrs:
            v = getattr(self, name)
            state[name] = v.copy() if isinstance(v, np.ndarray) else v
        return state

    def _set_fmu_state(self, state: dict):
        self._p = dict(state["_p"])
        self._in = np.array(state["_in"], dtype=float)
        self._t = float(state["_t"])
        self._initialized = bool(state["_initialized"])
        if self._initialized:
            self._ensure_setup()
        for name in self.state_attrs:
            v = state[name]
            setattr(self, name, v.copy() if isinstance(v, np.ndarray) else v)
        self._out = dict(state["_out"])
        self._dirty = bool(state["_dirty"])

    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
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
    def _fmu_state_from_bytes(data: bytes) -> dict:
        def dec(v):
            if isinstance(v, dict) and "__ndarray__" in v:
                a = np.frombuffer(base64.b64decode(v["__ndarray__"]), dtype=np.dtype(v["dtype"]))
                return a.reshape(v["shape"]).copy()
            if isinstance(v, dict) and "__dict__" in v:
                return {k: dec(x) for k, x in v["__dict__"].items()}
            return v

        return {k: dec(v) for k, v in json.loads(bytes(data).decode("utf-8")).items()}
