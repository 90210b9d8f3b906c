"""A study as a list of runs: the axes checked against the experiment, their values
combined, every run keyed by a hash of what it computes.

A **run key** is the SHA-256 (first 20 hex digits) of the experiment the run solves
(the base experiment without its name, description and study bookkeeping, plus the
run's axis values) and of the settings that change its numbers (window, sampling,
solver, tolerances, responses, backend): the same key means the same numbers, so a
study resumed into a folder reuses exactly the runs whose key it finds there, also
after axes were extended or reordered.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field

from ..errors import ConfigError
from . import runner

#: study settings that do not change a run's numbers (left out of the run key)
_BOOKKEEPING = ("axes", "combine", "batch_size", "retries")
#: sections that cannot be varied by an axis
_FIXED = ("study", "sweep", "compare", "name", "description", "output_channels",
          "frequency_response", "solver")


@dataclass
class StudySpec:
    """What a study runs.

    Attributes
    ----------
    experiment : vbfmu.config.Experiment
        The base experiment (with its ``study`` section; a ``sweep``-only experiment gets
        one from :func:`study_from_sweep`).
    data : dict
        ``experiment`` as plain data (what workers receive).
    source : str
    axes : list of (str, list)
        Dotted path and values of every axis, in the file's order.
    runs : list of dict
        ``{path: value}`` per run, in study order.
    keys : list of str
        Run key per run (see the module docstring).
    """

    experiment: object
    data: dict
    source: str
    axes: list
    runs: list
    keys: list = field(default_factory=list)

    @property
    def settings(self):
        return self.experiment.study

    @property
    def name(self) -> str:
        return self.experiment.name

    @property
    def paths(self) -> list[str]:
        return [p for p, _ in self.axes]

    def __len__(self) -> int:
        return len(self.runs)


def study_from_sweep(exp):
    """A ``study`` section equivalent to the experiment's ``sweep`` section (one axis,
    ``vehicle.speed``, with the sweep's responses, window and solver settings)."""
    from ..config.study import StudyConfig

    sw = exp.sweep
    g = sw.speeds
    axis = ({"points": [float(v) for v in g.points]} if g.points is not None
            else {"start": g.start, "stop": g.stop, "num": g.num, "scale": g.scale})
    return StudyConfig(axes={"vehicle.speed": axis},
                       responses=list(sw.responses) + ["acceleration"],
                       window=sw.window, free_vibration=sw.free_vibration,
                       points_per_period=sw.points_per_period, method=sw.method,
                       rtol=sw.rtol, atol=sw.atol)


def _lookup(data: dict, path: str, src: str):
    """The value at ``path`` in the experiment ``data`` (ConfigError if there is none or
    it is not a scalar)."""
    key = f"study.axes.{path}"
    parts = path.split(".")
    if not path or any(not p for p in parts):
        raise ConfigError(f"not a dotted key path: {path!r}", src, key)
    if parts[0] in _FIXED:
        raise ConfigError(f"'{parts[0]}' cannot be varied by a study axis", src, key)
    node, seen = data, []
    for p in parts:
        if not isinstance(node, dict):
            raise ConfigError(f"unknown path: {'.'.join(seen)} is a value, it has no "
                              f"key {p!r}", src, key)
        if p not in node:
            where = ".".join(seen) or "the experiment"
            keys = ", ".join(sorted(k for k in node if node[k] is not None))
            raise ConfigError(f"unknown path: {where} has no key {p!r} (keys: {keys}); "
                              f"an axis varies a key the experiment sets or defaults",
                              src, key)
        node = node[p]
        seen.append(p)
    if isinstance(node, (dict, list)):
        what = "a section" if isinstance(node, dict) else "a list"
        raise ConfigError(f"{path} is {what}, not a scalar: an axis varies one number, "
                          "string or boolean", src, key)
    if node is None:
        raise ConfigError(f"{path} is not set in the experiment: give it a value there "
                          "first", src, key)
    return node


def _coerce(values: list, current, path: str, src: str) -> list:
    """Axis values in the type of the key's current value (int keys take whole numbers)."""
    key = f"study.axes.{path}"
    out = []
    for v in values:
        if isinstance(current, bool):
            ok = isinstance(v, bool)
        elif isinstance(current, int):
            ok = (isinstance(v, (int, float)) and not isinstance(v, bool)
                  and math.isfinite(v) and float(v) == int(v))
            v = int(v) if ok else v
        elif isinstance(current, float):
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            v = float(v) if ok else v
        else:
            ok = isinstance(v, str)
        if not ok:
            kind = {bool: "booleans", int: "whole numbers", float: "numbers",
                    str: "strings"}[type(current)]
            raise ConfigError(f"{path} takes {kind} (it is {current!r}), got {v!r}", src,
                              key)
        out.append(v)
    if len(set(out)) != len(out):
        raise ConfigError(f"values repeat once taken as {path}'s type: {out}", src, key)
    return out


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def run_key(core: dict, settings: dict, assignments: dict) -> str:
    """Run key of a run (see the module docstring)."""
    h = hashlib.sha256(_canonical([core, settings, sorted(assignments.items())]).encode())
    return h.hexdigest()[:20]


def build_spec(exp, check_runs: bool = True) -> StudySpec:
    """The runs of ``exp``'s study, every one validated before any work.

    Parameters
    ----------
    exp : vbfmu.config.Experiment
        With a ``study`` section, or a ``sweep`` section (taken as a one-axis study).
    check_runs : bool
        Validate every run's experiment (each a ConfigError naming the axis).

    Raises
    ------
    ConfigError
        No study, a path that is unknown, not a scalar or fixed, values of the wrong
        type, a run that is not a valid experiment, or an experiment a study cannot run
        (no bridge, no constant load, ``time.t_end`` set, unknown backend).
    """
    src = exp.source or "<experiment>"
    if exp.study is None:
        if exp.sweep is None:
            raise ConfigError("no 'study' section: add study: {axes: {vehicle.speed: "
                              "{start, stop, num}}}", src, "study")
        exp = exp.model_copy(update={"study": study_from_sweep(exp)})
    st = exp.study
    data = runner.experiment_data(exp)
    full = exp.model_dump(by_alias=True)  # unset keys as None: "not set", not "unknown"
    axes = []
    for path, ax in st.axes.items():
        current = _lookup(full, path, src)
        axes.append((path, _coerce(ax.values(), current, path, src)))
    if st.combine == "zip":
        combos = list(zip(*[v for _, v in axes], strict=True))
    else:
        combos = list(itertools.product(*[v for _, v in axes]))
    runs = [dict(zip([p for p, _ in axes], c, strict=True)) for c in combos]
    runner.check(exp)
    if check_runs:
        for i, a in enumerate(runs):
            try:
                runner.variant(exp, a)
            except ConfigError as exc:
                path = exc.key if exc.key in a else next(iter(a))
                vals = ", ".join(f"{p} = {v!r}" for p, v in a.items())
                raise ConfigError(f"run {i} ({vals}) is not a valid experiment: "
                                  f"{exc.key or ''}: {exc.reason}", src,
                                  f"study.axes.{path}") from None
        for i in {0, len(runs) - 1}:  # the slowest and fastest (grid ends) build
            runner.check(runner.variant(exp, runs[i]))
    core = {k: v for k, v in data.items() if k not in _FIXED}
    settings = {k: v for k, v in data["study"].items() if k not in _BOOKKEEPING}
    keys = [run_key(core, settings, a) for a in runs]
    return StudySpec(exp, data, src, axes, runs, keys)
