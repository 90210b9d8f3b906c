"""The FMU build step: bundle, build with pythonfmu, patch the modelDescription, cache.

Bundling. pythonfmu FMUs run inside the host's Python and share one ``sys.modules``, so
two FMUs whose scripts or helper packages have the same module name would silently share
code. Each build therefore stages

* the model script as ``<stem>_<hash>.py`` (the hash covers every bundled source), and
* a package ``vbfmu_b<hash>`` holding a copy of ``vbfmu/physics`` and the helper modules
  of ``models/`` the script imports, with the imports rewritten to the package,

plus ``vbfmu_structure.json`` (the structural data the model reads). The FMU needs only
numpy (and the Python it runs in); nothing of vbfmu has to be installed.

Patching. pythonfmu writes outputs without dependencies, no units and no
InitialUnknowns; :func:`patch_model_description` adds them from the model class itself
(its ``units()`` and ``model_structure()``).

Cache. The key (sha256) covers the bundled sources, the structural choices and the
builder versions; it is stored in the FMU (``resources/vbfmu_structure.json``) and an FMU
whose key matches is reused.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from ..errors import ConfigError, FmuCallError
from . import structure as _st
from .registry import BRIDGE_MODEL, MODELS_DIR, ROAD_MODEL

#: bump when the build or patch logic changes (part of the cache key)
BUILDER_VERSION = "1"
STRUCTURE_FILE = "vbfmu_structure.json"
PHYSICS_DIR = Path(__file__).resolve().parents[1] / "physics"

_MODEL_IMPORT = re.compile(r"^\s*(?:from|import)\s+models\.(\w+)", re.M)


def _pythonfmu_version() -> str:
    from pythonfmu import __version__

    return __version__


# ---------------------------------------------------------------------------------------
# sources and hashing
# ---------------------------------------------------------------------------------------


def _model_closure(stem: str) -> list[str]:
    """The model script ``stem`` and the models/ helper modules it imports (recursively)."""
    seen, todo = [], [stem]
    while todo:
        s = todo.pop()
        if s in seen:
            continue
        path = MODELS_DIR / f"{s}.py"
        if not path.is_file():
            raise FileNotFoundError(f"model file {path} not found")
        seen.append(s)
        todo.extend(_MODEL_IMPORT.findall(path.read_text()))
    return seen


def bundle_sources(stem: str) -> dict[str, str]:
    """Relative path -> source text of everything bundled with model ``stem``."""
    src = {}
    for p in sorted(PHYSICS_DIR.glob("*.py")):
        src[f"physics/{p.name}"] = p.read_text()
    for s in _model_closure(stem):
        src[f"models/{s}.py"] = (MODELS_DIR / f"{s}.py").read_text()
    return src


def code_hash(stem: str) -> str:
    """sha256 over the bundled sources of model ``stem`` (hex)."""
    h = hashlib.sha256()
    for rel, text in sorted(bundle_sources(stem).items()):
        h.update(rel.encode() + b"\0" + text.encode() + b"\0")
    return h.hexdigest()


def cache_key(stem: str, structural: dict) -> str:
    """Cache key of an FMU: model and physics sources, structure, builder versions."""
    blob = json.dumps({"code": code_hash(stem), "structural": structural,
                       "builder": BUILDER_VERSION, "pythonfmu": _pythonfmu_version()},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def _rewrite(text: str, pkg: str, where: str) -> str:
    text = re.sub(r"\bmodels\.(vbfmu_\w+)", rf"{pkg}.\1", text)
    text = re.sub(r"\bvbfmu\.physics\b", f"{pkg}.physics", text)
    left = re.search(r"^\s*(from|import)\s+(vbfmu|models)\b", text, re.M)
    if left:
        raise RuntimeError(f"{where}: import of {left.group(2)!r} cannot be bundled "
                           "(a model may import only vbfmu.physics and models.vbfmu_*)")
    return text


def stage(stem: str, structure: dict, dest: Path) -> tuple[Path, list[Path]]:
    """Write the bundle of model ``stem`` into ``dest``.

    Returns
    -------
    script : Path
        The renamed model script.
    project_files : list of Path
        The bundled package folder and the structure file.
    """
    h = code_hash(stem)[:10]
    pkg = f"vbfmu_b{h}"
    pdir = dest / pkg
    (pdir / "physics").mkdir(parents=True)
    (pdir / "__init__.py").write_text(f'"""vbfmu physics and model helpers bundled in an '
                                      f'FMU (build {h})."""\n')
    script = None
    for rel, text in bundle_sources(stem).items():
        if rel.startswith("physics/"):
            if re.search(r"^\s*(from|import)\s+vbfmu\b", text, re.M):
                raise RuntimeError(f"vbfmu/{rel} imports vbfmu: physics must use relative "
                                   "imports")
            (pdir / rel).write_text(text)
        else:
            name = rel.split("/", 1)[1][:-3]
            new = _rewrite(text, pkg, f"models/{name}.py")
            if name == stem:
                script = dest / f"{stem}_{h}.py"
                script.write_text(new)
            else:
                (pdir / f"{name}.py").write_text(new)
    sfile = dest / STRUCTURE_FILE
    sfile.write_text(json.dumps(structure, indent=1, sort_keys=True))
    return script, [pdir, sfile]


# ---------------------------------------------------------------------------------------
# modelDescription patch
# ---------------------------------------------------------------------------------------

# SI base-unit exponents (kg, m, s, rad) of the units the models use
_UNITS = {
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "m/s3": {"m": 1, "s": -3}, "s": {"s": 1}, "kg": {"kg": 1}, "kg/m": {"kg": 1, "m": -1},
    "kg.m2": {"kg": 1, "m": 2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3}, "N/s2": {"kg": 1, "m": 1, "s": -4},
    "N.s": {"kg": 1, "m": 1, "s": -1},
    "N/m": {"kg": 1, "s": -2}, "N.s/m": {"kg": 1, "s": -1},
    "N.m2": {"kg": 1, "m": 3, "s": -2}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
}


def patch_model_description(xml_text: bytes, units: dict, deps: dict) -> bytes:
    """Add units, output dependencies and InitialUnknowns to a pythonfmu modelDescription.

    Parameters
    ----------
    xml_text : bytes
        modelDescription.xml as written by pythonfmu.
    units : dict
        Variable name -> unit (must be one of the known SI units).
    deps : dict
        Output name -> list of input names it depends on directly.
    """
    root = ET.fromstring(xml_text)
    cs = root.find("CoSimulation")
    cs.set("needsExecutionTool", "false")
    cs.set("canHandleVariableCommunicationStepSize", "true")
    cs.set("canGetAndSetFMUstate", "true")
    cs.set("canSerializeFMUstate", "true")
    cs.set("canInterpolateInputs", "false")
    mv = root.find("ModelVariables")
    svs = list(mv)
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    used = sorted({u for u in units.values()})
    for u in used:
        if u not in _UNITS:
            raise ValueError(f"unit {u!r} has no SI definition in vbfmu.fmu.build._UNITS")
    for sv in svs:
        u = units.get(sv.get("name"))
        if u:
            real = sv.find("Real")
            if real is not None:
                real.set("unit", u)
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if used:
        ud = ET.Element("UnitDefinitions")
        for u in used:
            e = ET.SubElement(ud, "Unit", name=u)
            ET.SubElement(e, "BaseUnit", {k: str(v) for k, v in _UNITS[u].items()})
        root.insert(list(root).index(cs) + 1, ud)
    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    outs = [sv for sv in svs if sv.get("causality") == "output"]
    if outs:
        oe = ET.SubElement(ms, "Outputs")
        for sv in outs:
            name = sv.get("name")
            d = sorted(index[n] for n in deps.get(name, []))
            ET.SubElement(oe, "Unknown", index=str(index[name]),
                          dependencies=" ".join(map(str, d)))
        ie = ET.SubElement(ms, "InitialUnknowns")
        for sv in outs:  # no dependencies attribute: may depend on every known
            ET.SubElement(ie, "Unknown", index=str(index[sv.get("name")]))
    for e in root.iter():  # drop pythonfmu's whitespace so the pretty print is clean
        if e.text is not None and not e.text.strip():
            e.text = None
        if e.tail is not None and not e.tail.strip():
            e.tail = None
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _rezip(fmu: Path, replace: dict[str, bytes]) -> None:
    tmp = fmu.with_suffix(".rezip")
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if item.filename in replace:
                continue
            zout.writestr(item, zin.read(item.filename))
        for name, data in replace.items():
            zout.writestr(name, data)
    os.replace(tmp, fmu)


# ---------------------------------------------------------------------------------------
# build and cache
# ---------------------------------------------------------------------------------------


def fmu_key(path) -> str | None:
    """Cache key stored in an FMU file, or None if it is missing or unreadable."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read(f"resources/{STRUCTURE_FILE}")).get("key")
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def _model_class(module):
    from pythonfmu import Fmi2Slave

    best, depth = None, 0
    for obj in vars(module).values():
        if isinstance(obj, type) and issubclass(obj, Fmi2Slave):
            n = len(obj.__mro__)
            if n > depth:
                best, depth = obj, n
    return best


def build_fmu(stem: str, structure: dict, dest) -> Path:
    """Build model ``stem`` with ``structure`` into the FMU file ``dest`` (atomically).

    Raises
    ------
    FmuCallError
        pythonfmu failed or fmpy's validation reports a problem.
    """
    from pythonfmu import FmuBuilder

    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    saved_path = list(sys.path)
    saved_mods = set(sys.modules)
    with tempfile.TemporaryDirectory(prefix="vbfmu_stage_") as td:
        td = Path(td)
        try:
            script, project = stage(stem, structure, td / "src")
        except (OSError, RuntimeError) as exc:
            raise FmuCallError(dest.name, "bundle", str(exc)) from exc
        out = td / "out"
        out.mkdir()
        try:
            fmu = FmuBuilder.build_FMU(
                script, dest=out / dest.name, project_files=project,
                needsExecutionTool=False, canGetAndSetFMUstate=True,
                canSerializeFMUstate=True, canHandleVariableCommunicationStepSize=True)
            module = sys.modules[script.stem]
            cls = _model_class(module)
            inst = cls(instance_name="vbfmu_build", structure=structure)
            units, deps = inst.units(), inst.model_structure()
        except Exception as exc:  # pythonfmu raises bare exceptions
            raise FmuCallError(dest.name, "pythonfmu build", f"{type(exc).__name__}: {exc}") \
                from exc
        finally:
            # the staged copies must not shadow the FMU's own bundle later in this process
            sys.path[:] = saved_path
            staged = (script.stem, f"vbfmu_b{script.stem.rsplit('_', 1)[1]}")
            for m in set(sys.modules) - saved_mods:
                if m.split(".")[0] in staged:
                    del sys.modules[m]
        with zipfile.ZipFile(fmu) as z:
            xml = z.read("modelDescription.xml")
        _rezip(Path(fmu), {"modelDescription.xml": patch_model_description(xml, units, deps)})
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(fmu))
        if problems:
            raise FmuCallError(dest.name, "fmpy validate", "; ".join(problems))
        tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
        shutil.copyfile(fmu, tmp)
        os.replace(tmp, dest)
    return dest


def vehicle_fmu_name(scenario) -> str:
    """File name of the scenario's vehicle FMU (structural choices in the name)."""
    return f"vehicle_{scenario.exp.vehicle.type}.fmu"


def bridge_fmu_name(scenario) -> str:
    """File name of the scenario's bridge FMU (support, basis, modes, contacts)."""
    p = scenario.bridge.params
    return f"bridge_{p.support}_{p.basis}_n{p.n}_nc{scenario.vehicle.nc}.fmu"


def road_fmu_name(scenario) -> str:
    """File name of the scenario's rigid-road FMU (profile kind and contacts)."""
    kind = scenario.road.spec()["profile"] if scenario.road is not None else "flat"
    return f"road_{kind}_nc{scenario.vehicle.nc}.fmu"


def _ensure(stem, structure, structural, path: Path, force: bool) -> Path:
    key = cache_key(stem, structural)
    if not force and path.is_file() and fmu_key(path) == key:
        return path
    structure = dict(structure, key=key)
    return build_fmu(stem, structure, path)


def ensure_vehicle_fmu(scenario, out_dir="fmus", force: bool = False) -> Path:
    """Build the scenario's vehicle FMU into ``out_dir`` unless an up-to-date one exists."""
    stem = _st.vehicle_model(scenario)
    structure, structural = _st.vehicle_structure(scenario)
    return _ensure(stem, structure, structural, Path(out_dir) / vehicle_fmu_name(scenario),
                   force)


def ensure_bridge_fmu(scenario, out_dir="fmus", force: bool = False) -> Path | None:
    """Build the scenario's bridge FMU (None without a bridge) unless up to date."""
    if scenario.bridge is None:
        return None
    structure, structural = _st.bridge_structure(scenario)
    return _ensure(BRIDGE_MODEL, structure, structural,
                   Path(out_dir) / bridge_fmu_name(scenario), force)


def ensure_road_fmu(scenario, out_dir="fmus", force: bool = False) -> Path:
    """Build the scenario's rigid-road FMU (its profile, or flat) unless up to date.

    The master evaluates a rigid road itself (``vbfmu.cosim.ground.RoadGround``); this FMU
    is the same ground for other hosts (``fmucontainer``, ...) and for
    ``run_cosim(scenario, fmus={"vehicle": ..., "road": path})``.
    """
    structure, structural = _st.road_structure(scenario)
    return _ensure(ROAD_MODEL, structure, structural,
                   Path(out_dir) / road_fmu_name(scenario), force)


def ensure_fmus(scenario, out_dir="fmus", force: bool = False) -> dict:
    """The FMUs a scenario needs, building only what is missing or out of date.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
    out_dir : path-like
        Folder of the FMU files (created if needed).
    force : bool
        Rebuild even if an up-to-date FMU exists.

    Returns
    -------
    dict
        ``{"vehicle": Path, "bridge": Path or None}``.

    Raises
    ------
    ConfigError
        The vehicle type has no FMU model.
    FmuCallError
        The build failed.
    """
    if not isinstance(out_dir, (str, os.PathLike)):
        raise ConfigError(f"out_dir must be a path, got {out_dir!r}")
    return {"vehicle": ensure_vehicle_fmu(scenario, out_dir, force),
            "bridge": ensure_bridge_fmu(scenario, out_dir, force)}
