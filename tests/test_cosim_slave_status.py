"""The FMI status gate of the fast real-value ports: fmi2OK and fmi2Warning pass (a
warning is not a failure, FMI 2.0 section 2.1.3), fmi2Discard and worse raise naming the
instance and the function. (A mutant turning ``res > 1`` into ``res >= 1`` survived the
suite: no shipped FMU returns fmi2Warning.)"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from vbfmu.cosim.slave import FmuSlave, _FmiRealPort
from vbfmu.errors import FmuCallError


def _port(status: int) -> _FmiRealPort:
    slave = FmuSlave.__new__(FmuSlave)  # only what the port uses of an instance
    slave.name, slave.path, slave._component = "vehicle", "fmus/v.fmu", None
    import collections

    slave._log = collections.deque()
    port = _FmiRealPort.__new__(_FmiRealPort)
    port.slave, port.names, port._n = slave, ["x"], ctypes.c_size_t(1)
    port._c = ctypes.c_void_p(None)
    port._vr = (ctypes.c_uint * 1)(0)
    port._cbuf = (ctypes.c_double * 1)(2.5)
    port.buffer = np.ctypeslib.as_array(port._cbuf)
    port._get = port._set = lambda *a: status
    return port


@pytest.mark.parametrize("status", [0, 1])
def test_ok_and_warning_pass(status):
    port = _port(status)
    assert port.get()[0] == 2.5
    port.send()


@pytest.mark.parametrize("status, label", [(2, "Discard"), (3, "Error"), (4, "Fatal")])
def test_discard_error_fatal_raise_naming_the_instance_and_file(status, label):
    port = _port(status)
    for call, fn in ((port.get, "fmi2GetReal"), (port.send, "fmi2SetReal")):
        with pytest.raises(FmuCallError) as ei:
            call()
        msg = str(ei.value)
        assert fn in msg and label in msg and "vehicle (fmus/v.fmu)" in msg
