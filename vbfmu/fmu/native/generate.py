"""Generate, compile and package a native (C, no Python inside) FMI 2.0 co-simulation FMU.

A native FMU is the C runtime in ``c/`` (the generic FMI 2.0 layer, the vehicle, bridge and
road kernels, the linear algebra) plus one generated ``model.c`` holding the variable table
and the unit data. Everything this module needs is explicit:

* ``variables``: the variable table (:class:`Variable`, value references as the pythonfmu
  FMU numbers them, start values, units, descriptions, direct dependencies, bounds);
* ``unit``: what the kernel needs, :class:`VehicleUnit` (sympy expressions of the
  matrices in the physical parameter symbols: printed as C, no vehicle is hand-written),
  :class:`BridgeUnit` or :class:`RoadUnit`.

``build_fmu(dest, model_identifier, variables, unit, ...)`` writes ``modelDescription.xml``
(the same variables and ModelStructure as the pythonfmu FMU, plus
``canInterpolateInputs``, ``maxOutputDerivativeOrder="2"`` and ``<SourceFiles>``), compiles
``binaries/linux64/<id>.so`` (and ``binaries/win64/<id>.dll`` when a MinGW cross compiler
is installed), ships ``sources/`` and ``documentation/index.html`` and zips atomically.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

C_DIR = Path(__file__).resolve().parent / "c"
#: runtime sources compiled into every native FMU (model.c is generated)
RUNTIME_SOURCES = ("vbfmu_fmi2.c", "vbfmu_linalg.c", "vbfmu_vehicle.c", "vbfmu_bridge.c",
                   "vbfmu_road.c")
RUNTIME_FILES = RUNTIME_SOURCES + ("vbfmu_model.h", "vbfmu_runtime.h", "fmi2Functions.h",
                                   "fmi2FunctionTypes.h", "fmi2TypesPlatform.h",
                                   "LICENSE-FMI-headers.txt")
#: bump when the generated code or the build changes (part of the GUID and cache key)
GENERATOR_VERSION = "1"
MINGW = "x86_64-w64-mingw32-gcc"
#: DLLs a Windows binary may import (the system and the C runtime)
WIN_SYSTEM_DLLS = re.compile(r"^(kernel32|msvcrt|ucrtbase|api-ms-win-[\w-]+)\.dll$", re.I)

LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi2Warning status."),
    ("logStatusDiscard", "Log messages with fmi2Discard status."),
    ("logStatusError", "Log messages with fmi2Error status."),
    ("logStatusFatal", "Log messages with fmi2Fatal status."),
    ("logAll", "Log all messages."),
)


class NativeBuildError(RuntimeError):
    """The native FMU could not be generated, compiled or validated."""


# ---------------------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Bound:
    """A bound of a parameter checked at fmi2ExitInitializationMode.

    ``kind`` is ``"gt"``, ``"ge"``, ``"lt"`` or ``"le"``; ``text`` is what the message
    says after the value, e.g. ``"must be > 0 (mass [kg])"`` (logged as
    ``parameter m = -2500 must be > 0 (mass [kg])``).
    """

    kind: str
    value: float
    text: str


@dataclass(frozen=True)
class Variable:
    """One scalar variable of the FMU (one row of the variable table).

    ``causality``: ``"parameter"`` (variability fixed, initial exact), ``"input"`` or
    ``"output"`` (continuous; outputs initial calculated). ``type``: ``"Real"`` or
    ``"Boolean"``. ``depends_on``: for outputs, the inputs they depend on directly (the
    ModelStructure). ``bounds``: for parameters.
    """

    name: str
    vr: int
    causality: str
    type: str = "Real"
    start: float | bool | None = None
    unit: str | None = None
    description: str = ""
    depends_on: tuple[str, ...] = ()
    bounds: tuple[Bound, ...] = ()

    @property
    def variability(self) -> str:
        return "fixed" if self.causality == "parameter" else "continuous"


@dataclass(frozen=True)
class VehicleUnit:
    """A linear vehicle: internal ``M``, ``C``, ``K`` (tires excluded), its contacts and
    its gravity load as sympy expressions of the physical parameter symbols ``params``
    (in the order the FMU stores them; every other symbol is an error).

    ``contact_dof[j]``: DOF index of contact j's tire (``None``: no tire).
    """

    dofs: tuple[str, ...]
    contacts: tuple[str, ...]
    params: tuple[str, ...]
    M: tuple
    C: tuple
    K: tuple
    offset: tuple
    k: tuple
    c: tuple
    preload: tuple
    contact_dof: tuple
    gravity_load: tuple
    kind: str = field(default="vehicle", init=False)

    @property
    def nv(self) -> int:
        return len(self.dofs)

    @property
    def nc(self) -> int:
        return len(self.contacts)


@dataclass(frozen=True)
class BridgeUnit:
    """The assumed-modes bridge: ``n`` terms of ``support``/``basis``, ``nc`` contacts."""

    n: int
    nc: int
    support: str
    basis: str
    kind: str = field(default="bridge", init=False)


@dataclass(frozen=True)
class RoadUnit:
    """The rigid road: ``nc`` contacts on the profile ``spec`` (``RoadProfile.spec()``)."""

    nc: int
    spec: dict
    kind: str = field(default="road", init=False)


# ---------------------------------------------------------------------------------------
# slots: where each variable lives in the kernel's arrays (role order of vbfmu_model.h)
# ---------------------------------------------------------------------------------------


def _group(names: list[str], prefix: str, n: int) -> list[str]:
    return names + [f"{prefix}_{j}" for j in range(1, n + 1)]


def role_layout(unit) -> dict[str, list[str]]:
    """Variable names per causality in the kernel's slot order (see ``c/vbfmu_model.h``)."""
    if unit.kind == "vehicle":
        nc, dofs = unit.nc, list(unit.dofs)
        par = list(unit.params) + ["speed", "x_ref0", "gravity"]
        par += [f"{d}_0" for d in dofs] + [f"{d}_dot_0" for d in dofs]
        inp: list[str] = []
        for pre in ("w", "wd", "der_w", "der_wd", "der2_w", "der2_wd", "impulse"):
            inp = _group(inp, pre, nc)
        out: list[str] = []
        for pre in ("x", "v", "F", "der_F"):
            out = _group(out, pre, nc)
        out += dofs + [f"{d}_dot" for d in dofs]
        return {"parameter": par, "input": inp, "output": out}
    inp = []
    for pre in ("x", "v", "F", "der_F", "der2_F"):
        inp = _group(inp, pre, unit.nc)
    out = []
    for pre in ("w", "wd", "der_w", "der_wd"):
        out = _group(out, pre, unit.nc)
    if unit.kind == "bridge":
        out += ["w_mid"] + [f"q{i}" for i in range(1, unit.n + 1)]
        out += [f"qd{i}" for i in range(1, unit.n + 1)]
        return {"parameter": ["L", "rho", "EI", "zeta", "convective"], "input": inp,
                "output": out}
    if unit.kind == "road":
        return {"parameter": [], "input": inp, "output": out}
    raise NativeBuildError(f"unknown unit kind {unit.kind!r}")


def _input_derivative_names(name: str) -> tuple[str | None, str | None]:
    """The inputs fmi2SetRealInputDerivatives writes for orders 1 and 2 of ``name``."""
    m = re.fullmatch(r"(w|wd|F)_(\d+)", name)
    if m:
        return f"der_{name}", f"der2_{name}"
    m = re.fullmatch(r"x_(\d+)", name)
    if m:
        return f"v_{m.group(1)}", None
    return None, None


def check_variables(variables: list[Variable], unit) -> dict[str, int]:
    """Validate the table against the unit; return name -> slot.

    Raises
    ------
    NativeBuildError
        Value references not 0..N-1, a variable the kernel does not know, a missing
        one, a Boolean where a Real is needed (or the reverse), unknown dependencies.
    """
    layout = role_layout(unit)
    vrs = sorted(v.vr for v in variables)
    if vrs != list(range(len(variables))):
        raise NativeBuildError("value references must be 0..N-1 without gaps")
    names = {v.name for v in variables}
    if len(names) != len(variables):
        raise NativeBuildError("variable names must be unique")
    slots = {}
    for v in variables:
        if v.causality not in layout:
            raise NativeBuildError(f"variable {v.name}: unknown causality {v.causality!r}")
        order = layout[v.causality]
        if v.name not in order:
            raise NativeBuildError(f"variable {v.name} ({v.causality}) is not one the "
                                   f"{unit.kind} kernel knows: {order}")
        boolean = v.name in ("gravity", "convective")
        if (v.type == "Boolean") != boolean:
            raise NativeBuildError(f"variable {v.name} must be "
                                   f"{'Boolean' if boolean else 'Real'}")
        slots[v.name] = order.index(v.name)
        for d in v.depends_on:
            if d not in layout["input"]:
                raise NativeBuildError(f"output {v.name} depends on {d}, not an input")
    for causality, order in layout.items():
        missing = [n for n in order if n not in names]
        if missing:
            raise NativeBuildError(f"{unit.kind} FMU lacks the {causality}s {missing}")
    return slots


# ---------------------------------------------------------------------------------------
# the cosine basis table: exact generalized eigenpairs of the normalized integrals
# ---------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def cosine_modes(n: int) -> tuple[tuple[float, ...], tuple[tuple[float, ...], ...]]:
    """Normalized modes of the seed's clamped-clamped cosine basis (L = rho = EI = 1).

    ``M = ones + I/2`` (a rank-one update of a diagonal), ``K = diag(d_k)``,
    ``d_k = 8 pi^4 k^4``: ``K v = lam M v`` has ``v ~ (K - lam/2)^-1 e`` with ``mu = lam/2``
    the roots of the secular equation ``1/(2 mu) = sum_k 1/(d_k - mu)``, one in each of
    (0, d_1), (d_1, d_2), ... They are solved to 40 digits (mpmath, Newton from LAPACK's
    estimates, bisection as a safeguard), so the table is exact to rounding; LAPACK on the
    graded matrix is only good to ~1e-11 relative for the lowest modes at n = 50.

    Returns
    -------
    lam : tuple of float, ascending
    V : tuple of rows (n x n), ``V^T M V = I``, ``e^T v > 0`` for every column
    """
    import mpmath as mp
    import numpy as np

    n = int(n)
    with mp.workdps(40):
        d = [8 * mp.pi**4 * mp.mpf(k) ** 4 for k in range(1, n + 1)]
        Mf = np.ones((n, n)) + 0.5 * np.eye(n)
        Kf = np.diag([float(x) for x in d])
        Lc = np.linalg.cholesky(Mf)
        Li = np.linalg.inv(Lc)
        guess = np.sort(np.linalg.eigvalsh(Li @ Kf @ Li.T)) / 2.0

        def h(mu):
            return 1 / (2 * mu) - mp.fsum(1 / (dk - mu) for dk in d)

        def dh(mu):
            return -1 / (2 * mu**2) - mp.fsum(1 / (dk - mu) ** 2 for dk in d)

        lam, cols = [], []
        for i in range(n):
            lo = mp.mpf(0) if i == 0 else d[i - 1]
            hi = d[i]
            mu = mp.mpf(float(guess[i]))
            if not lo < mu < hi:
                mu = (lo + hi) / 2
            for _ in range(200):
                step = h(mu) / dh(mu)
                new = mu - step
                if not lo < new < hi:           # Newton left the bracket: bisect
                    if h((lo + hi) / 2) > 0:
                        lo = (lo + hi) / 2
                    else:
                        hi = (lo + hi) / 2
                    new = (lo + hi) / 2
                elif h(new) > 0:
                    lo = max(lo, new)
                else:
                    hi = min(hi, new)
                if abs(new - mu) <= mp.mpf(10) ** -38 * abs(new):
                    mu = new
                    break
                mu = new
            v = [1 / (dk - mu) for dk in d]
            norm = mp.sqrt(mp.fsum(x * x for x in v) / 2 + mp.fsum(v) ** 2)
            lam.append(float(2 * mu))
            cols.append([float(x / norm) for x in v])
    V = tuple(tuple(cols[i][m] for i in range(n)) for m in range(n))
    return tuple(lam), V


# ---------------------------------------------------------------------------------------
# model.c
# ---------------------------------------------------------------------------------------


def _cnum(x) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise NativeBuildError(f"non-finite constant {x!r} in the generated data")
    return repr(x)


def _cstr(s: str) -> str:
    return json.dumps(s)   # a valid C string literal for the ASCII text used here


def _carray(ctype: str, name: str, values, per_line: int = 4) -> str:
    vals = [_cnum(v) if ctype == "double" else str(int(v)) for v in values]
    if not vals:
        vals = ["0"]
    lines = [", ".join(vals[i:i + per_line]) for i in range(0, len(vals), per_line)]
    body = ",\n    ".join(lines)
    return f"static const {ctype} {name}[{len(vals)}] = {{\n    {body}}};\n"


_C_CONSTANTS = """#include <math.h>

/* constants the sympy C printer may use (C99 <math.h> need not define them) */
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#ifndef M_E
#define M_E 2.7182818284590452354
#endif
#ifndef M_SQRT2
#define M_SQRT2 1.41421356237309504880
#endif
#ifndef M_SQRT1_2
#define M_SQRT1_2 0.70710678118654752440
#endif
#ifndef M_LN2
#define M_LN2 0.69314718055994530942
#endif
#ifndef M_LN10
#define M_LN10 2.30258509299404568402
#endif
#ifndef M_1_PI
#define M_1_PI 0.31830988618379067154
#endif
#ifndef M_2_PI
#define M_2_PI 0.63661977236758134308
#endif
#ifndef M_PI_2
#define M_PI_2 1.57079632679489661923
#endif
#ifndef M_PI_4
#define M_PI_4 0.78539816339744830962
#endif
#ifndef M_2_SQRTPI
#define M_2_SQRTPI 1.12837916709551257390
#endif
"""


def vehicle_matrices_c(unit: VehicleUnit) -> str:
    """The C function ``vehicle_matrices(p, M, C, K, offset, k, c, preload, gravity_load)``
    printed from the unit's sympy expressions (common subexpressions shared)."""
    import sympy as sp
    from sympy.printing.c import C99CodePrinter

    nv, nc = unit.nv, unit.nc
    syms = {name: sp.Symbol(name) for name in unit.params}
    local = {syms[name]: sp.Symbol(f"p_{i}") for i, name in enumerate(unit.params)}
    targets = []

    def add(arr, idx, expr):
        e = sp.sympify(expr)
        unknown = e.free_symbols - set(syms.values())
        if unknown:
            raise NativeBuildError(f"vehicle {arr}[{idx}] uses symbols "
                                   f"{sorted(map(str, unknown))} that are not parameters "
                                   f"{list(unit.params)}")
        targets.append((f"{arr}[{idx}]", e.xreplace(local)))

    for arr, mat in (("M", unit.M), ("C", unit.C), ("K", unit.K)):
        if len(mat) != nv or any(len(row) != nv for row in mat):
            raise NativeBuildError(f"vehicle {arr} must be {nv} x {nv}")
        for i in range(nv):
            for j in range(nv):
                add(arr, i * nv + j, mat[i][j])
    for arr in ("offset", "k", "c", "preload"):
        vals = getattr(unit, arr)
        if len(vals) != nc:
            raise NativeBuildError(f"vehicle {arr} must have {nc} entries")
        for j in range(nc):
            add(arr, j, vals[j])
    if len(unit.gravity_load) != nv:
        raise NativeBuildError(f"vehicle gravity_load must have {nv} entries")
    for i in range(nv):
        add("gravity_load", i, unit.gravity_load[i])
    printer = C99CodePrinter({"full_prec": True})
    subs, reduced = sp.cse([e for _, e in targets], symbols=sp.numbered_symbols("t_"),
                           order="none")
    lines = ["static void vehicle_matrices(const double *p, double *M, double *C, double *K,",
             "                             double *offset, double *k, double *c,",
             "                             double *preload, double *gravity_load)", "{"]
    for i, name in enumerate(unit.params):
        lines.append(f"    const double p_{i} = p[{i}];  /* {name} */")
    for s, e in subs:
        lines.append(f"    const double {s} = {printer.doprint(e)};")
    for (target, _), e in zip(targets, reduced, strict=True):
        lines.append(f"    {target} = {printer.doprint(e)};")
    used = {str(s) for e in reduced for s in e.free_symbols}
    used |= {str(s) for _, e in subs for s in e.free_symbols}
    for i in range(len(unit.params)):
        if f"p_{i}" not in used:
            lines.append(f"    (void)p_{i};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _road_data(spec: dict) -> dict:
    """The road kernel's data for a profile spec (node tables for cubic profiles)."""
    import numpy as np

    from vbfmu.physics.road import road_from_spec

    road = road_from_spec(spec)
    kind = (spec or {"profile": "flat"}).get("profile", "flat")
    data = {"profile": kind, "a": 0.0, "b": 0.0, "c": 0.0, "xn": [], "rn": [], "sn": [],
            "uniform": 0, "periodic": 0, "h0": 0.0, "x_start": 0.0, "length": 0.0}
    if kind == "sine":
        data.update(a=road.y0, b=road.Lr)
    elif kind == "step":
        data.update(a=road.h, b=road.x0, c=road.length)
    elif kind == "ramp":
        data.update(a=road.h, b=road.length, c=road.x0)
    elif kind in ("tabulated", "iso8608"):
        cub = road._cubic
        xn = np.asarray(cub.xn, dtype=float)
        if kind == "tabulated":
            rn, sn = np.asarray(road.r, float), np.asarray(road.s, float)
        else:   # the periodic node values: the cubic's c0, c1 with the first node appended
            rn = np.append(cub.c[:, 0], cub.c[0, 0])
            sn = np.append(cub.c[:, 1], cub.c[0, 1])
            data.update(periodic=1, x_start=road.x_start, length=road.length)
        data.update(xn=xn.tolist(), rn=rn.tolist(), sn=sn.tolist(),
                    uniform=int(bool(cub.uniform)), h0=float(cub.h0))
    elif kind != "flat":
        raise NativeBuildError(f"road profile {kind!r} has no native kernel")
    return data


_ROAD_KIND = {"flat": "VB_ROAD_FLAT", "sine": "VB_ROAD_SINE", "step": "VB_ROAD_STEP",
              "ramp": "VB_ROAD_RAMP", "tabulated": "VB_ROAD_TABULATED",
              "iso8608": "VB_ROAD_ISO8608"}
_BASIS = {("clamped-clamped", "cosine"): "VB_BASIS_CC_COSINE",
          ("clamped-clamped", "eigen"): "VB_BASIS_CC_EIGEN",
          ("simply-supported", "sine"): "VB_BASIS_SS_SINE",
          ("simply-supported", "eigen"): "VB_BASIS_SS_SINE"}


def _unit_c(unit) -> tuple[str, str, str]:
    """``(code, kind constant, unit data expression)`` of model.c for the unit."""
    if unit.kind == "vehicle":
        dofs = [-1 if d is None else int(d) for d in unit.contact_dof]
        if any(d >= unit.nv for d in dofs) or len(dofs) != unit.nc:
            raise NativeBuildError(f"contact DOFs {unit.contact_dof} out of range 0.."
                                   f"{unit.nv - 1}")
        names = ", ".join(_cstr(c) for c in unit.contacts)
        code = (vehicle_matrices_c(unit) + "\n" + _carray("int", "contact_dof", dofs, 16)
                + f"static const char *const contact_names[{unit.nc}] = {{{names}}};\n"
                f"static const vb_vehicle_data_t unit_data = {{\n    {unit.nv}, {unit.nc}, "
                f"{len(unit.params)}, contact_dof, contact_names, vehicle_matrices}};\n")
        return code, "VB_UNIT_VEHICLE", "&unit_data"
    if unit.kind == "bridge":
        key = (unit.support, unit.basis)
        if key not in _BASIS:
            raise NativeBuildError(f"bridge basis {unit.support}/{unit.basis} has no "
                                   f"native kernel; known: {sorted(_BASIS)}")
        if int(unit.n) < 1 or int(unit.nc) < 1:
            raise NativeBuildError("bridge needs n >= 1 and nc >= 1")
        if _BASIS[key] == "VB_BASIS_CC_COSINE":
            lam, V = cosine_modes(int(unit.n))
            code = (_carray("double", "lam_hat", lam)
                    + _carray("double", "V_hat", [x for row in V for x in row]))
            tables = "lam_hat, V_hat"
        else:
            code, tables = "", "NULL, NULL"
        code += (f"static const vb_bridge_data_t unit_data = {{{int(unit.n)}, {int(unit.nc)}, "
                 f"{_BASIS[key]}, {tables}}};\n")
        return code, "VB_UNIT_BRIDGE", "&unit_data"
    if unit.kind == "road":
        d = _road_data(unit.spec)
        code = ""
        if d["xn"]:
            code = (_carray("double", "road_x", d["xn"]) + _carray("double", "road_r", d["rn"])
                    + _carray("double", "road_s", d["sn"]))
            tables = "road_x, road_r, road_s"
        else:
            tables = "NULL, NULL, NULL"
        code += (f"static const vb_road_data_t unit_data = {{\n    {int(unit.nc)}, "
                 f"{_ROAD_KIND[d['profile']]}, {_cnum(d['a'])}, {_cnum(d['b'])}, "
                 f"{_cnum(d['c'])},\n    {len(d['xn'])}, {d['uniform']}, {d['periodic']}, "
                 f"{_cnum(d['h0'])}, {_cnum(d['x_start'])}, {_cnum(d['length'])},\n    "
                 f"{tables}}};\n")
        return code, "VB_UNIT_ROAD", "&unit_data"
    raise NativeBuildError(f"unknown unit kind {unit.kind!r}")


_BOUND_INDEX = {"gt": 0, "ge": 1, "lt": 2, "le": 3}


def generate_model_c(model_identifier: str, guid: str, variables: list[Variable], unit) -> str:
    """The text of ``model.c``: the variable table and the unit data of one FMU."""
    slots = check_variables(variables, unit)
    layout = role_layout(unit)
    code, kind, data = _unit_c(unit)
    rows = []
    for v in sorted(variables, key=lambda v: v.vr):
        mask, bound, text = 0, ["0.0"] * 4, ["NULL"] * 4
        for b in v.bounds:
            if v.causality != "parameter" or v.type != "Real":
                raise NativeBuildError(f"bound on {v.name}: only Real parameters have bounds")
            i = _BOUND_INDEX[b.kind]
            mask |= 1 << i
            bound[i] = _cnum(b.value)
            text[i] = _cstr(b.text)
        der = [-1, -1]
        if v.causality == "input":
            for i, dn in enumerate(_input_derivative_names(v.name)):
                if dn is not None and dn in slots:
                    der[i] = slots[dn]
        start = v.start if v.start is not None else 0.0
        start = 1.0 if start is True else 0.0 if start is False else float(start)
        causality = {"parameter": "VB_PARAMETER", "input": "VB_INPUT",
                     "output": "VB_OUTPUT"}[v.causality]
        variability = "VB_FIXED" if v.causality == "parameter" else "VB_CONTINUOUS"
        vtype = "VB_BOOLEAN" if v.type == "Boolean" else "VB_REAL"
        rows.append(f"    {{{_cstr(v.name)}, {v.vr}u, {vtype}, {causality}, {variability}, "
                    f"{slots[v.name]}, {_cnum(start)}, {mask}u,\n     "
                    f"{{{', '.join(bound)}}},\n     {{{', '.join(text)}}},\n     "
                    f"{{{der[0]}, {der[1]}}}}}")
    head = (f"/* Generated by vbfmu.fmu.native.generate (version {GENERATOR_VERSION}) for "
            f"{model_identifier}: do not edit.\n * The variable table and the {unit.kind} "
            f"data of this FMU (see vbfmu_model.h). */\n")
    return (head + "#include <stddef.h>\n" + _C_CONSTANTS + '\n#include "vbfmu_model.h"\n\n'
            + code + f"\nstatic const vb_variable_t variables[{len(rows)}] = {{\n"
            + ",\n".join(rows) + "};\n\n"
            + f"const vb_model_t vbfmu_model = {{\n    {_cstr(model_identifier)}, "
            f"{_cstr(guid)},\n    {kind}, {len(rows)}u, variables,\n    "
            f"{len(layout['parameter'])}, {len(layout['input'])}, {len(layout['output'])},\n"
            f"    {data}}};\n")


# ---------------------------------------------------------------------------------------
# modelDescription.xml
# ---------------------------------------------------------------------------------------


def initial_dependencies(variables: list[Variable], unit) -> dict[str, list[str]]:
    """Output name -> the knowns (inputs, parameters) it depends on in initialization mode.

    Before initialization the kernels compute the outputs from the start parameters: the
    vehicle's DOFs are their start values, its forces follow from the inputs and all its
    parameters; the bridge starts at rest (w, q, qd are 0; only der_wd sees the forces
    through the modal accelerations); the road reads x_j and v_j only.
    """
    by = {v.name: v for v in variables}
    params = [v.name for v in variables if v.causality == "parameter"]
    deps: dict[str, list[str]] = {}
    for v in variables:
        if v.causality != "output":
            continue
        d = list(v.depends_on)
        if unit.kind == "vehicle":
            if v.name in unit.dofs:
                d = [f"{v.name}_0"]
            elif v.name.endswith("_dot") and v.name[:-4] in unit.dofs:
                d = [f"{v.name}_0"]
            elif v.name.startswith("v_"):
                d = ["speed"]
            elif v.name.startswith("x_"):
                d = list(unit.params) + ["speed", "x_ref0"]
            else:
                d = d + params
        elif unit.kind == "bridge":
            if v.name.startswith("der_wd_"):
                d = d + ["L", "rho", "EI"] + [f"{p}_{j}" for p in ("x", "F")
                                              for j in range(1, unit.nc + 1)]
        deps[v.name] = [x for x in dict.fromkeys(d) if x in by]
    return deps


def model_description(model_identifier: str, guid: str, variables: list[Variable], unit, *,
                      description: str = "", version: str | None = None,
                      default_experiment: dict | None = None,
                      source_files=RUNTIME_SOURCES + ("model.c",)) -> bytes:
    """``modelDescription.xml``: the variables, units and ModelStructure of the table."""
    from vbfmu.fmu.build import _UNITS

    check_variables(variables, unit)
    vs = sorted(variables, key=lambda v: v.vr)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_identifier, "guid": guid,
        "description": description, "author": "vbfmu",
        "generationTool": f"vbfmu native (generate.py {GENERATOR_VERSION})",
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    if version:
        root.set("version", version)
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "true",
        "maxOutputDerivativeOrder": "2", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "false", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true", "providesDirectionalDerivative": "false"})
    sf = ET.SubElement(cs, "SourceFiles")
    for f in source_files:
        ET.SubElement(sf, "File", name=f)
    used = sorted({v.unit for v in vs if v.unit})
    if used:
        ud = ET.SubElement(root, "UnitDefinitions")
        for u in used:
            if u not in _UNITS:
                raise NativeBuildError(f"unit {u!r} has no SI definition")
            e = ET.SubElement(ud, "Unit", name=u)
            ET.SubElement(e, "BaseUnit", {k: str(x) for k, x in _UNITS[u].items()})
    lc = ET.SubElement(root, "LogCategories")
    for name, desc in LOG_CATEGORIES:
        ET.SubElement(lc, "Category", name=name, description=desc)
    if default_experiment:
        de = ET.SubElement(root, "DefaultExperiment")
        for key, attr in (("start_time", "startTime"), ("stop_time", "stopTime"),
                          ("step_size", "stepSize"), ("tolerance", "tolerance")):
            if default_experiment.get(key) is not None:
                de.set(attr, repr(float(default_experiment[key])))
    mv = ET.SubElement(root, "ModelVariables")
    index = {}
    for i, v in enumerate(vs, start=1):
        index[v.name] = i
        attrs = {"name": v.name, "valueReference": str(v.vr)}
        if v.description:
            attrs["description"] = v.description
        attrs.update(causality=v.causality, variability=v.variability)
        if v.causality == "parameter":
            attrs["initial"] = "exact"
        elif v.causality == "output":
            attrs["initial"] = "calculated"
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        t = {}
        if v.causality != "output":
            if v.type == "Boolean":
                t["start"] = "true" if v.start else "false"
            else:
                t["start"] = repr(float(v.start or 0.0))
        if v.unit and v.type == "Real":
            t["unit"] = v.unit
        ET.SubElement(sv, v.type, t)
    ms = ET.SubElement(root, "ModelStructure")
    outs = [v for v in vs if v.causality == "output"]
    init = initial_dependencies(variables, unit)
    if outs:
        oe = ET.SubElement(ms, "Outputs")
        for v in outs:
            d = sorted(index[n] for n in v.depends_on)
            ET.SubElement(oe, "Unknown", index=str(index[v.name]),
                          dependencies=" ".join(map(str, d)))
        ie = ET.SubElement(ms, "InitialUnknowns")
        for v in outs:
            d = sorted(index[n] for n in init[v.name])
            ET.SubElement(ie, "Unknown", index=str(index[v.name]),
                          dependencies=" ".join(map(str, d)))
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")


# ---------------------------------------------------------------------------------------
# compile and package
# ---------------------------------------------------------------------------------------


def model_guid(model_identifier: str, variables: list[Variable], unit) -> str:
    """Deterministic GUID: the same table, unit and runtime give the same GUID."""
    h = hashlib.sha256()
    h.update(GENERATOR_VERSION.encode())
    h.update(model_identifier.encode())
    h.update(json.dumps([v.__dict__ for v in sorted(variables, key=lambda v: v.vr)],
                        default=lambda o: o.__dict__, sort_keys=True).encode())
    h.update(repr(unit).encode())
    for f in RUNTIME_FILES:
        h.update((C_DIR / f).read_bytes())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"


#: compile flags of the Linux binary (the brief's line split into compile and link)
GCC_COMPILE = ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-fPIC", "-fvisibility=hidden")
GCC_LINK = ("-shared", "-Wl,-z,defs")


@functools.lru_cache(maxsize=8)
def _compiler_id(cc: str) -> str:
    res = subprocess.run([cc, "--version"], capture_output=True, text=True)
    if res.returncode != 0:
        raise NativeBuildError(f"compiler {cc!r} not usable: {res.stderr.strip()}")
    return res.stdout


def _run(cmd: list[str]) -> None:
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise NativeBuildError(f"{' '.join(cmd)} failed:\n{res.stderr}")


def _runtime_objects(cc: str, flags: tuple[str, ...]) -> list[Path]:
    """The runtime sources compiled once per compiler, flags and source text (cached in
    the temp folder: they are the same for every FMU; only model.c differs)."""
    h = hashlib.sha256(_compiler_id(cc).encode() + repr(flags).encode())
    for f in RUNTIME_FILES:
        h.update((C_DIR / f).read_bytes())
    cache = Path(tempfile.gettempdir()) / f"vbfmu_native_obj_{os.getuid()}" / h.hexdigest()[:20]
    objs = []
    for f in RUNTIME_SOURCES:
        obj = cache / (f[:-2] + ".o")
        if not obj.is_file():
            cache.mkdir(parents=True, exist_ok=True)
            tmp = obj.with_name(f".{obj.name}.{os.getpid()}")
            _run([cc, *flags, "-c", "-o", str(tmp), str(C_DIR / f)])
            os.replace(tmp, obj)
        objs.append(obj)
    return objs


def compile_linux64(src: Path, model_identifier: str, out_dir: Path, cc: str = "gcc") -> Path:
    """Compile the FMU's sources into ``out_dir/<id>.so`` with
    ``gcc -O2 -std=c99 -Wall -Wextra -Werror -fPIC -shared -fvisibility=hidden`` (runtime
    objects cached) and check that it exports only fmi2* symbols."""
    out_dir.mkdir(parents=True, exist_ok=True)
    so = out_dir / f"{model_identifier}.so"
    objs = _runtime_objects(cc, GCC_COMPILE)
    model_o = src.parent / ".model.o"
    _run([cc, *GCC_COMPILE, f"-I{src}", "-c", "-o", str(model_o), str(src / "model.c")])
    _run([cc, *GCC_LINK, "-o", str(so), *map(str, objs), str(model_o), "-lm"])
    model_o.unlink()
    bad = [s for s in exported_symbols(so) if not s.startswith("fmi2")]
    if bad:
        raise NativeBuildError(f"{so.name} exports symbols other than fmi2*: {bad}")
    return so


def exported_symbols(so: Path) -> list[str]:
    """Names of the dynamic symbols ``so`` defines (``nm -D --defined-only``)."""
    res = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True,
                         text=True, check=True)
    return [line.split()[-1] for line in res.stdout.splitlines() if line.strip()]


MINGW_COMPILE = ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror")
MINGW_LINK = ("-shared", "-static-libgcc", "-s")


def compile_win64(src: Path, model_identifier: str, out_dir: Path) -> Path:
    """Cross-compile the FMU's sources into ``out_dir/<id>.dll`` (MinGW-w64) and check
    that it imports only system DLLs."""
    out_dir.mkdir(parents=True, exist_ok=True)
    dll = out_dir / f"{model_identifier}.dll"
    objs = _runtime_objects(MINGW, MINGW_COMPILE)
    model_o = src.parent / ".model.obj"
    _run([MINGW, *MINGW_COMPILE, f"-I{src}", "-c", "-o", str(model_o), str(src / "model.c")])
    _run([MINGW, *MINGW_LINK, "-o", str(dll), *map(str, objs), str(model_o), "-lm"])
    model_o.unlink()
    bad = [d for d in dll_imports(dll) if not WIN_SYSTEM_DLLS.match(d)]
    if bad:
        raise NativeBuildError(f"{dll.name} imports non-system DLLs: {bad}")
    return dll


def dll_imports(dll: Path) -> list[str]:
    """DLL names a Windows binary imports (objdump -p)."""
    objdump = shutil.which("x86_64-w64-mingw32-objdump") or "objdump"
    res = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True)
    return re.findall(r"DLL Name:\s*(\S+)", res.stdout)


_DOC = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{mid}</title></head>
<body>
<h1>{mid}</h1>
<p>{desc}</p>
<p>An FMI 2.0 Co-Simulation FMU generated by vbfmu (native backend). Its binaries are C
compiled from the same model definitions as vbfmu's pythonfmu FMUs, with the same
variables, value references, units, start values and step numerics.</p>
<h2>What the host needs</h2>
<p>Nothing: no Python, no interpreter, no resources; the binaries depend only on the C
library (and libm). Binaries: {platforms}. The C sources are in <code>sources/</code>
(listed in <code>modelDescription.xml</code>, C99); any tool can rebuild the binary from them,
e.g. <code>gcc -O2 -std=c99 -shared -fPIC -o {mid}.so sources/*.c -lm</code>.</p>
<h2>Behaviour</h2>
<ul>
<li>Inputs inside a step: value + rate tau + second rate tau^2/2 (the <code>der_*</code>,
<code>der2_*</code> inputs, also settable by fmi2SetRealInputDerivatives); an input not set
again continues along its polynomial.</li>
<li>fmi2GetRealOutputDerivatives up to order 2; FMU state get/set/serialize (bit-exact).</li>
<li>A bad parameter makes fmi2ExitInitializationMode return fmi2Error with a logged message
naming it; a NaN or infinite input makes fmi2DoStep return fmi2Discard, state unchanged.</li>
</ul>
<p>Variables and signs: see the modelDescription's descriptions.</p>
</body></html>
"""


def build_fmu(dest, model_identifier: str, variables: list[Variable], unit, *,
              description: str = "", default_experiment: dict | None = None,
              version: str | None = None, win64: bool | None = None, cc: str = "gcc",
              validate: bool = True) -> Path:
    """Generate, compile and zip one native FMU into ``dest`` (atomically).

    Parameters
    ----------
    dest : path-like
        The ``.fmu`` file to write.
    model_identifier : str
        Binary name and modelIdentifier (a C identifier).
    variables : list of Variable
        The variable table.
    unit : VehicleUnit, BridgeUnit or RoadUnit
        The unit data.
    description, default_experiment, version
        modelDescription attributes (``default_experiment``: start_time, stop_time,
        step_size).
    win64 : bool, optional
        Also cross-compile ``binaries/win64`` (None: when ``x86_64-w64-mingw32-gcc`` is
        installed).
    validate : bool
        Run ``fmpy.validation.validate_fmu`` on the result.

    Raises
    ------
    NativeBuildError
        Bad table or unit data, a compiler error, an exported symbol other than fmi2*,
        a non-system DLL import, or a validation problem.
    """
    if not re.fullmatch(r"[A-Za-z_]\w*", model_identifier):
        raise NativeBuildError(f"model identifier {model_identifier!r} is not a C identifier")
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    guid = model_guid(model_identifier, variables, unit)
    model_c = generate_model_c(model_identifier, guid, variables, unit)
    if win64 is None:
        win64 = shutil.which(MINGW) is not None
    with tempfile.TemporaryDirectory(prefix="vbfmu_native_") as td:
        root = Path(td) / "fmu"
        src = root / "sources"
        src.mkdir(parents=True)
        for f in RUNTIME_FILES:
            shutil.copyfile(C_DIR / f, src / f)
        (src / "model.c").write_text(model_c)
        platforms = ["linux64"]
        compile_linux64(src, model_identifier, root / "binaries" / "linux64", cc=cc)
        if win64:
            compile_win64(src, model_identifier, root / "binaries" / "win64")
            platforms.append("win64")
        (root / "documentation").mkdir()
        (root / "documentation" / "index.html").write_text(_DOC.format(
            mid=model_identifier, desc=description or model_identifier,
            platforms=", ".join(platforms)))
        (root / "modelDescription.xml").write_bytes(model_description(
            model_identifier, guid, variables, unit, description=description,
            version=version, default_experiment=default_experiment))
        tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(root.rglob("*")):
                if p.is_file():
                    z.write(p, p.relative_to(root).as_posix())
        if validate:
            from fmpy.validation import validate_fmu

            problems = validate_fmu(str(tmp))
            if problems:
                tmp.unlink()
                raise NativeBuildError(f"{dest.name}: fmpy validation: {'; '.join(problems)}")
        os.replace(tmp, dest)
    return dest
