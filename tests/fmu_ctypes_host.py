"""A minimal FMI 2.0 co-simulation host in pure standard-library Python (ctypes).

Used by the FMU tests to run an FMU in a fresh virtual environment that has only numpy:
no fmpy, no vbfmu. Usage::

    python fmu_ctypes_host.py FMU STEPS H 'JSON {name: value}' 'JSON [outputs]'
                              ['JSON {name: [per-step values]}']

Prints a JSON list of the requested outputs after each step.
"""

from __future__ import annotations

import ctypes
import json
import sys
import tempfile
import zipfile
from ctypes import CFUNCTYPE, POINTER, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path
from xml.etree import ElementTree as ET

LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
ALLOC = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FREE = CFUNCTYPE(None, c_void_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]


def _log(env, instance, status, category, message):
    print(f"[{status}] {message.decode()}", file=sys.stderr)


def main(argv):
    fmu, steps, h = argv[0], int(argv[1]), float(argv[2])
    start = json.loads(argv[3])
    outs = json.loads(argv[4])
    series = json.loads(argv[5]) if len(argv) > 5 else {}
    d = Path(tempfile.mkdtemp(prefix="ctypes_host_"))
    zipfile.ZipFile(fmu).extractall(d)
    root = ET.parse(d / "modelDescription.xml").getroot()
    mid = root.find("CoSimulation").get("modelIdentifier")
    var = {}
    for sv in root.find("ModelVariables"):
        kind = next(iter(sv)).tag
        var[sv.get("name")] = (int(sv.get("valueReference")), kind)
    lib = ctypes.CDLL(str(d / "binaries" / "linux64" / f"{mid}.so"))
    libc = ctypes.CDLL(None)
    libc.calloc.restype = c_void_p
    libc.calloc.argtypes = [c_size_t, c_size_t]
    libc.free.argtypes = [c_void_p]
    cb = Callbacks(LOGGER(_log), ALLOC(libc.calloc), FREE(libc.free), None, None)
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, POINTER(Callbacks),
                                    c_int, c_int]
    c = lib.fmi2Instantiate(b"host", 1, root.get("guid").encode(),
                            (d / "resources").as_uri().encode(), ctypes.byref(cb), 0, 1)
    if not c:
        raise SystemExit("fmi2Instantiate failed")
    c = c_void_p(c)

    def check(status, what):
        if status > 1:
            raise SystemExit(f"{what} returned status {status}")

    def set_values(values):
        for name, value in values.items():
            vr, kind = var[name]
            if kind == "Boolean":
                check(lib.fmi2SetBoolean(c, (c_uint * 1)(vr), c_size_t(1),
                                         (c_int * 1)(int(value))), f"fmi2SetBoolean {name}")
            else:
                check(lib.fmi2SetReal(c, (c_uint * 1)(vr), c_size_t(1),
                                      (c_double * 1)(float(value))), f"fmi2SetReal {name}")

    check(lib.fmi2SetupExperiment(c, 0, c_double(0.0), c_double(0.0), 0, c_double(0.0)),
          "fmi2SetupExperiment")
    check(lib.fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode")
    set_values(start)
    check(lib.fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode")
    vrs = (c_uint * len(outs))(*[var[n][0] for n in outs])
    buf = (c_double * len(outs))()
    rows = []
    for k in range(steps):
        set_values({n: v[k] for n, v in series.items()})
        check(lib.fmi2DoStep(c, c_double(k * h), c_double(h), 1), "fmi2DoStep")
        check(lib.fmi2GetReal(c, vrs, c_size_t(len(outs)), buf), "fmi2GetReal")
        rows.append(list(buf))
    lib.fmi2Terminate(c)
    lib.fmi2FreeInstance(c)
    print(json.dumps({"rows": rows, "numpy_only": "vbfmu" not in sys.modules}))


if __name__ == "__main__":
    main(sys.argv[1:])
