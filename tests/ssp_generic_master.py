"""A small generic FMI 2.0 co-simulation master for SSP 1.0 files, independent of vbfmu.

It knows nothing of vehicles or bridges and imports nothing of vbfmu: it reads the SSD
and its SSV parameter sets (lxml, the SSP 1.0 namespaces) and drives each FMU through
fmpy's ``FMU2Slave`` with FMI's standard functions only (``fmi2SetupExperiment``,
``fmi2SetReal``/``fmi2SetBoolean`` of the bound parameters, initialization mode,
``fmi2GetReal``/``fmi2SetReal`` along the connections, ``fmi2DoStep``), as any FMI tool
would. It stands in for such a tool in the tests of ``vbfmu export-ssp``.

Scheme: Jacobi with a fixed communication step ``h`` (``t_k = t0 + k h``, computed, never
accumulated; a last shorter step to the stop time). At every communication point the
connections are evaluated in the order the FMUs' ModelStructure allows: an output is read
only after every input it depends on has been set, so direct feedthrough (the vehicle's
force on the ground motion and on the impulse) sees the present inputs; then every FMU
steps from ``t_k`` with those inputs. Where the receiving FMU declares
``canInterpolateInputs`` and the sending one ``maxOutputDerivativeOrder >= 1``, the output
derivatives (orders up to 2) are passed with ``fmi2GetRealOutputDerivatives`` /
``fmi2SetRealInputDerivatives``; otherwise inputs hold over the step (zero-order), and
rates an FMU exposes as ordinary outputs travel as ordinary connections.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


@dataclass
class _Unit:
    name: str
    fmu: object
    vr: dict
    types: dict
    deps: dict                      # output name -> input names it depends on
    interpolates: bool
    max_order: int
    params: dict = field(default_factory=dict)
    state: str = "loaded"           # loaded, instantiated, initialized


def _parameter_set(root) -> dict:
    out = {}
    for p in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        for t in ("Real", "Integer", "Boolean", "String"):
            e = p.find(f"ssv:{t}", NS)
            if e is not None:
                out[p.get("name")] = (t, e.get("value"))
                break
    return out


def read_ssp(path):
    """``(components, connections, (start, stop))`` of an SSP: components as
    ``{name: (fmu member, {parameter: (type, text)})}``, connections as
    ``[(start element, start connector, end element, end connector)]``."""
    with zipfile.ZipFile(path) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
        system = root.find("ssd:System", NS)
        comps = {}
        for c in system.iterfind("ssd:Elements/ssd:Component", NS):
            params = {}
            for b in c.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                prefix = b.get("prefix", "")
                if b.get("source"):
                    ps = etree.fromstring(z.read(b.get("source")))
                else:
                    ps = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                params.update({prefix + k: v for k, v in _parameter_set(ps).items()})
            comps[c.get("name")] = (c.get("source"), params)
        links = [(k.get("startElement"), k.get("startConnector"), k.get("endElement"),
                  k.get("endConnector"))
                 for k in system.iterfind("ssd:Connections/ssd:Connection", NS)]
        de = root.find("ssd:DefaultExperiment", NS)
        span = (float(de.get("startTime", 0.0)), float(de.get("stopTime")))
    return comps, links, span


class GenericMaster:
    """Load the FMUs of an SSP, run them by Jacobi, record chosen outputs.

    Parameters
    ----------
    ssp : path-like
    step : float
        Communication step h [s].
    record : list of (component, variable)
        Outputs sampled at every communication point (after the connections there).
    """

    def __init__(self, ssp, step: float, record):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.comps, links, (self.t0, self.t1) = read_ssp(ssp)
        self.h = float(step)
        self.record = list(record)
        self._tmp = Path(tempfile.mkdtemp(prefix="generic-master-"))
        self.units: dict[str, _Unit] = {}
        try:
            with zipfile.ZipFile(ssp) as z:
                for name, (source, params) in self.comps.items():
                    fmu_file = self._tmp / f"{name}.fmu"
                    fmu_file.write_bytes(z.read(source))
                    md = read_model_description(str(fmu_file))
                    unzip = extract(str(fmu_file), unzipdir=str(self._tmp / name))
                    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                                    modelIdentifier=md.coSimulation.modelIdentifier,
                                    instanceName=name)
                    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
                    # no dependencies attribute: the output may depend on every input
                    deps = {u.variable.name: inputs if u.dependencies is None
                            else {d.name for d in u.dependencies} for u in md.outputs}
                    self.units[name] = _Unit(
                        name, fmu, {v.name: v.valueReference for v in md.modelVariables},
                        {v.name: v.type for v in md.modelVariables}, deps,
                        bool(md.coSimulation.canInterpolateInputs),
                        int(md.coSimulation.maxOutputDerivativeOrder or 0), params)
        except Exception:
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise
        self.stages = self._order(links)
        by_unit: dict = {}
        for c, v in self.record:
            by_unit.setdefault(c, []).append(v)
        self._record = [(self.units[c].fmu, [self.units[c].vr[v] for v in vs])
                        for c, vs in by_unit.items()]
        flat = [(c, v) for c, vs in by_unit.items() for v in vs]
        self._record_order = [flat.index(cv) for cv in self.record]

    # -- the order of the connections at a communication point ---------------------------
    def _order(self, links):
        """Stages of connections: each output read only after the inputs it depends on
        were set in an earlier stage (Kahn's algorithm on the ModelStructure)."""
        connected = {(e, c) for _, _, e, c in links}
        pending, done, stages = list(links), set(), []
        while pending:
            ready = [k for k in pending
                     if all((k[0], i) in done or (k[0], i) not in connected
                            for i in self.units[k[0]].deps.get(k[1], ()))]
            if not ready:
                raise RuntimeError(f"algebraic loop among {pending}")
            stages.append(self._batches(ready))
            done |= {(e, c) for _, _, e, c in ready}
            pending = [k for k in pending if k not in ready]
        return stages

    def _batches(self, links):
        """A stage's connections as one get per source FMU and one set per destination:
        ``(gets, sets, derivative links)`` with ``gets = [(fmu, vrs)]``, ``sets = [(fmu,
        vrs, positions in the concatenated gets)]``."""
        gets: dict = {}
        for s, o, e, i in links:
            for name, var in ((s, o), (e, i)):
                if self.units[name].types[var] != "Real":
                    raise NotImplementedError(f"{name}.{var}: only Real connections")
            gets.setdefault(s, []).append(self.units[s].vr[o])
        offset, pos = 0, {}
        for s, vrs in gets.items():
            for k, vr in enumerate(vrs):
                pos[(s, vr)] = offset + k
            offset += len(vrs)
        sets: dict = {}
        ders = []
        for s, o, e, i in links:
            src, dst = self.units[s], self.units[e]
            vrs, idx = sets.setdefault(e, ([], []))
            vrs.append(dst.vr[i])
            idx.append(pos[(s, src.vr[o])])
            orders = min(2, src.max_order) if dst.interpolates else 0
            if orders:
                ders.append((src.fmu, src.vr[o], dst.fmu, dst.vr[i], orders))
        return ([(self.units[s].fmu, vrs) for s, vrs in gets.items()],
                [(self.units[e].fmu, vrs, idx) for e, (vrs, idx) in sets.items()], ders)

    def propagate(self, rates: bool = True) -> None:
        """Pass every connection's value, stage by stage; with ``rates`` also the output
        derivatives (FMI 2.0 allows fmi2GetRealOutputDerivatives only once a slave has
        left initialization mode)."""
        for gets, sets, ders in self.stages:
            values = [x for fmu, vrs in gets for x in fmu.getReal(vrs)]
            for fmu, vrs, idx in sets:
                fmu.setReal(vrs, [values[k] for k in idx])
            for src, out, dst, inp, orders in ders if rates else ():
                for k in range(1, orders + 1):
                    der = src.getRealOutputDerivatives([out], [k])
                    dst.setRealInputDerivatives([inp], [k], der)

    def _sample(self):
        out = []
        for fmu, vrs in self._record:
            out += fmu.getReal(vrs)
        return [out[k] for k in self._record_order]

    # -- the run ---------------------------------------------------------------------------
    def run(self):
        """Initialize and step to the stop time; ``(times, samples)`` as lists."""
        for u in self.units.values():
            u.fmu.instantiate()
            u.state = "instantiated"
            u.fmu.setupExperiment(startTime=self.t0, stopTime=self.t1)
            for name, (t, text) in u.params.items():
                if t == "Boolean":
                    u.fmu.setBoolean([u.vr[name]], [text in ("true", "1")])
                else:
                    u.fmu.setReal([u.vr[name]], [float(text)])
            u.fmu.enterInitializationMode()
            u.state = "initialized"
        for _ in range(2):
            self.propagate(rates=False)
        for u in self.units.values():
            u.fmu.exitInitializationMode()
        self.propagate()
        n = int(math.floor((self.t1 - self.t0) / self.h + 1e-9))
        grid = [self.t0 + k * self.h for k in range(n + 1)]
        if self.t1 - grid[-1] > 1e-9 * self.h:
            grid.append(self.t1)
        times, samples = [grid[0]], [self._sample()]
        for t, t_next in zip(grid[:-1], grid[1:], strict=True):
            for u in self.units.values():
                u.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
            self.propagate()
            times.append(t_next)
            samples.append(self._sample())
        return times, samples

    def close(self):
        for u in self.units.values():
            try:
                if u.state == "initialized":
                    u.fmu.terminate()
                if u.state != "loaded":
                    u.fmu.freeInstance()
            except Exception:  # noqa: BLE001 - freeing must not hide the run's error
                pass
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
