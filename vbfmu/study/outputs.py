"""A finished study's files: the table (``study.parquet``), ``summary.json`` (settings,
counts, statistics against the first axis) and the figures.

Statistics are taken against the **x axis** (``vehicle.speed`` if it is an axis, else the
first axis) over every other axis (the roughness realisations, vehicle parameters, ...):
per x value and response, the number of successful runs, mean, 5th, 50th and 95th
percentile (linear interpolation), minimum and maximum.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..results import write_json
from . import runner
from .table import LEADING, STATUS, ResultStore

#: response columns that get statistics (prefixes)
STAT_PREFIXES = ("DAF_", "Fmin_ratio_", "acc_peak_", "comfort_a", "comfort_crest")
PERCENTILES = (5, 50, 95)


def x_axis(spec) -> str:
    """The axis statistics and figures are drawn against."""
    return "vehicle.speed" if "vehicle.speed" in spec.paths else spec.paths[0]


def stat_columns(rows: list[dict], axes: list[str]) -> list[str]:
    """Numeric response columns with statistics, in table order."""
    skip = set(LEADING) | set(STATUS) | set(axes)
    cols: list[str] = []
    for r in rows:
        for k, v in r.items():
            if (k not in skip and k not in cols and k.startswith(STAT_PREFIXES)
                    and isinstance(v, (int, float)) and not isinstance(v, bool)):
                cols.append(k)
    return cols


def _finite(values) -> np.ndarray:
    a = np.array([np.nan if v is None else v for v in values], dtype=float)
    return a[np.isfinite(a)]


def statistics(rows: list[dict], x: str, cols: list[str]) -> list[dict]:
    """Per value of ``x`` (in order of appearance, sorted if numeric): ``n_runs``,
    ``n_success`` and for every column ``{n, mean, p5, p50, p95, min, max}`` over the
    successful runs (``None`` where no run gives a finite value)."""
    groups: dict = {}
    for r in rows:
        groups.setdefault(r[x], []).append(r)
    keys = list(groups)
    if all(isinstance(k, (int, float)) and not isinstance(k, bool) for k in keys):
        keys.sort()
    out = []
    for k in keys:
        g = groups[k]
        ok = [r for r in g if r.get("status") == "success"]
        entry = {x: k, "n_runs": len(g), "n_success": len(ok)}
        for c in cols:
            a = _finite(r.get(c) for r in ok)
            if a.size == 0:
                entry[c] = None
                continue
            p = np.percentile(a, PERCENTILES)
            entry[c] = {"n": int(a.size), "mean": float(a.mean()),
                        **{f"p{q}": float(v) for q, v in zip(PERCENTILES, p, strict=True)},
                        "min": float(a.min()), "max": float(a.max())}
        out.append(entry)
    return out


def extremes(rows: list[dict], axes: list[str], cols: list[str]) -> dict:
    """Largest value of every column (smallest of ``Fmin_ratio_*``) with its run."""
    out = {}
    for c in cols:
        best = None
        for r in rows:
            v = r.get(c)
            if r.get("status") != "success" or v is None or not math.isfinite(v):
                continue
            if best is None:
                best = (v, r)
            elif (v < best[0]) if c.startswith("Fmin_ratio_") else (v > best[0]):
                best = (v, r)
        if best is not None:
            v, r = best
            out[c] = {"min" if c.startswith("Fmin_ratio_") else "max": float(v),
                      "run": r["run"], **{a: r[a] for a in axes}}
    return out


def summary(spec, result) -> dict:
    """The ``summary.json`` of a study (JSON-serializable)."""
    rows = result.rows
    axes = spec.paths
    st = spec.settings
    cols = stat_columns(rows, axes)
    x = x_axis(spec)
    failed = [{"run": r["run"], **{a: r[a] for a in axes}, "error": r.get("error", "")}
              for r in result.failed]
    axis_info = []
    for (path, values), ax in zip(spec.axes, st.axes.values(), strict=True):
        d = {"path": path, "kind": ax.kind, "n": len(values)}
        skip = {"grid": {"seed"}, "points": {"seed", "scale"}, "random": {"scale"}}
        d.update(ax.model_dump(exclude_none=True, exclude=skip[ax.kind]))
        if len(values) <= 100:
            d["values"] = values
        axis_info.append(d)
    return {
        "experiment": spec.name, "source": spec.source,
        "description": spec.experiment.description,
        "status": "success" if result.success else "failed",
        "n_runs": len(rows), "n_success": len(rows) - len(failed), "n_failed": len(failed),
        "n_skipped": result.info.get("n_skipped", 0), "n_new": result.info.get("n_new", 0),
        "engine": {k: result.info.get(k) for k in ("engine", "workers", "batch_size",
                                                    "wall_time_s", "runs_per_s")},
        "study": {"axes": axis_info, "combine": st.combine, "solver": st.solver,
                  "backend": (runner.backend_of(spec.experiment) if st.solver == "cosim"
                              else None),
                  "responses": list(st.responses), "window": st.window,
                  "free_vibration_periods": st.free_vibration,
                  "points_per_period": st.points_per_period,
                  "method": st.method, "rtol": st.rtol, "atol": st.atol},
        "bridge": runner.bridge_info(spec.experiment),
        "table": "study.parquet",
        "x_axis": x,
        "statistics": statistics(rows, x, cols),
        "extremes": extremes(rows, axes, cols),
        "failed_runs": failed[:200],
    }


def write_outputs(spec, result, out_dir, plots: bool = True) -> list[Path]:
    """Write the table, ``summary.json`` and (if ``plots``) the figures into ``out_dir``,
    each atomically; the partial progress is removed once the table is written."""
    d = Path(out_dir)
    st = spec.settings
    meta = {"experiment": spec.name, "source": spec.source, "n_runs": len(result.rows),
            "complete": True, "axes": spec.paths, "combine": st.combine,
            "solver": st.solver, "backend": runner.backend_of(spec.experiment)}
    paths = [ResultStore(d).finalize(result.rows, spec.paths, meta)]
    s = summary(spec, result)
    paths.append(write_json(d / "summary.json", s))
    if plots:
        from .plots import plot_heatmap, plot_vs_x

        paths.append(plot_vs_x(spec, s, d / "daf_vs_speed.png"))
        if len(spec.axes) == 2 and st.combine == "product":
            p = plot_heatmap(spec, result.rows, d / "daf_heatmap.png",
                             stat_columns(result.rows, spec.paths), x_axis(spec))
            if p is not None:
                paths.append(p)
    return paths
