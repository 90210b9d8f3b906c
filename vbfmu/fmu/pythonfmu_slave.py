"""The pythonfmu packaging of the vbfmu FMU models (:mod:`vbfmu.fmu.core`).

One ``Fmi2Slave`` subclass serves every model: it reads ``vbfmu_structure.json`` from the
FMU's resources, builds the model the structure names (vehicle, bridge, road, impulse), registers
the model's variable table with pythonfmu in table order (so the value references are
the table positions, as in the generated modelDescription) and forwards every FMI call.
The whole FMU state, NumPy arrays included, is saved by fmi2GetFMUstate and serialized to
JSON (pythonfmu's default keeps only registered variables).

Errors: a bad parameter logs which parameter and why, then fails
exitInitializationMode (pythonfmu reports every Python exception as fmi2Fatal); a
non-finite input makes doStep log the input and return fmi2Discard with the state
untouched.

Bundled into every pythonfmu FMU under a package name unique to the build; imports numpy,
the standard library, pythonfmu and the bundled modules only.
"""

from __future__ import annotations

import atexit
import ctypes
import json
import os
import sys
import threading
from pathlib import Path

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Real
from pythonfmu import __version__ as PYTHONFMU_VERSION
from pythonfmu.enums import Fmi2Initial, Fmi2Status, Fmi2Variability

from .core.bridge import BridgeModel
from .core.impulse import ImpulseModel
from .core.road import RoadModel
from .core.vehicle import VehicleModel

STRUCTURE_FILE = "vbfmu_structure.json"

#: the pythonfmu release whose binary needs the workarounds below (found with valgrind;
#: pyproject pins it)
PATCHED_RELEASE = "0.7.0"
_PATCH = PYTHONFMU_VERSION == PATCHED_RELEASE


def make_model(structure: dict, make_vehicle=None):
    """The :class:`~vbfmu.fmu.core.base.FmuModel` a structure file describes
    (``make_vehicle``: the vehicle FMU's code generated from its type's definition)."""
    kind = structure.get("kind")
    if kind == "vehicle":
        return VehicleModel(structure, make_vehicle)
    if kind == "bridge":
        return BridgeModel(structure)
    if kind == "road":
        return RoadModel(structure)
    if kind == "impulse":
        return ImpulseModel(structure)
    raise ValueError(f"{STRUCTURE_FILE}: unknown model kind {kind!r}")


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
    """A vbfmu FMU model as a pythonfmu slave (see the module docstring).

    Parameters
    ----------
    structure : dict, optional
        Structural data; default: read ``vbfmu_structure.json`` from ``resources``.

    A vehicle FMU's class sets ``make_vehicle`` (parameter values -> LinearVehicle), the
    function generated from its type's definition.
    """

    make_vehicle = None

    def __init__(self, structure: dict | None = None, **kwargs):
        super().__init__(**kwargs)
        if _PATCH:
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
        self.core = core = make_model(structure, getattr(self, "make_vehicle", None))
        self._getters: dict = {}
        self._setters: dict = {}
        for var in core.variables:
            self._register(var)

    def _register(self, var):
        core = self.core
        name = var.name
        if var.causality == "parameter":
            def get(n=name):
                return core.p[n]

            def set_(v, n=name):
                core.set_parameter(n, v)

            kw = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                      initial=Fmi2Initial.exact, getter=get, setter=set_)
        elif var.causality == "input":
            i = core.in_index[name]

            def get(i=i):
                return float(core.u[i])

            def set_(v, i=i):
                core.set_input(i, v)

            kw = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                      getter=get, setter=set_)
        else:
            k = core.out_index[name]

            def get(k=k):
                return float(core.output_values()[k])

            set_ = None
            kw = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                      initial=Fmi2Initial.calculated, getter=get)
        cls = Boolean if var.type == "Boolean" else Real
        self.register_variable(cls(name, description=var.description, **kw))
        vr = len(self.vars) - 1
        if cls is Real:
            self._getters[vr] = get
            if set_ is not None:
                self._setters[vr] = set_

    # -- FMI life cycle -------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None):
        self.core.setup_experiment(start_time)

    def exit_initialization_mode(self):
        try:
            self.core.exit_initialization()
        except ValueError as exc:
            msg = str(exc)
            self._fail(msg if "parameter" in msg else f"invalid parameter ({msg})")
        except Exception as exc:  # noqa: BLE001 - any other error must not reach pythonfmu
            self._fail(f"initialization failed: {type(exc).__name__}: {exc}")

    def _fail(self, msg: str):
        """Log ``msg`` as an error and raise (the FMI call then fails).

        pythonfmu 0.7.0 releases its references to the class, the instance and the log
        queue both when it catches the exception and again when the instance is freed;
        one extra reference to each keeps the host's interpreter intact.
        """
        self.log(msg, Fmi2Status.error)
        if _PATCH:
            for obj in (type(self), self, self.log_queue):
                ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        raise ValueError(msg)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            err = self.core.do_step(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - an exception would become fmi2Fatal
            err = f"doStep at t = {current_time:.17g} s failed: {type(exc).__name__}: {exc}"
        if err is not None:
            self.log(err, Fmi2Status.error)
            return False
        return True

    # -- fmi2GetReal / fmi2SetReal without pythonfmu's per-variable lookups ----------------
    def get_real(self, vrs):
        g = self._getters
        try:
            return [g[vr]() for vr in vrs]
        except KeyError:
            return super().get_real(vrs)   # raises pythonfmu's TypeError for the bad one
        except Exception as exc:  # noqa: BLE001 - an exception would become fmi2Fatal
            self.log(f"fmi2GetReal failed: {type(exc).__name__}: {exc}", Fmi2Status.error)
            return [float("nan")] * len(vrs)

    def set_real(self, vrs, values):
        s = self._setters
        try:
            fns = [s[vr] for vr in vrs]
        except KeyError:
            return super().set_real(vrs, values)
        for fn, value in zip(fns, values, strict=False):
            fn(value)
        return None

    # -- FMU state ------------------------------------------------------------------------
    def _get_fmu_state(self) -> dict:
        return self.core.get_state()

    def _set_fmu_state(self, state: dict):
        self.core.set_state(state)

    # pythonfmu calls these two on the class, not on the instance
    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        from .core.base import FmuModel

        return FmuModel.state_to_bytes(state)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> dict:
        from .core.base import FmuModel

        return FmuModel.state_from_bytes(data)
