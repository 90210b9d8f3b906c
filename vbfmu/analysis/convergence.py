"""Measured order of convergence of the co-simulation in the communication step h.

The library side of ``vbfmu convergence``: for every algorithm and extrapolation order,
run the co-simulation at each step, take the error of the chosen channels against one
monolithic reference (max abs error relative to the channel's peak) and fit the slope of
log error against log h. Expected: order p + 1 for extrapolation order p.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def measured_order(h, err) -> float:
    """Least-squares slope of log(err) against log(h) (NaN with fewer than 2 finite points)."""
    h, err = np.asarray(h, float), np.asarray(err, float)
    ok = np.isfinite(err) & (err > 0)
    if np.count_nonzero(ok) < 2:
        return float("nan")
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])


@dataclass
class ConvergenceStudy:
    """Errors per (algorithm, extrapolation order) and step.

    Attributes
    ----------
    steps : list of float
        Communication steps [s], decreasing.
    channels : list of str
        Channels measured; the error of a run is the largest over them.
    rows : list of dict
        One per run: algorithm, extrapolation, step, error, wall_time_s and the error of
        every channel (NaN where the run was unstable).
    """

    steps: list[float]
    channels: list[str]
    rows: list[dict] = field(default_factory=list)

    def table(self) -> dict[tuple[str, int], tuple[list[float], float, dict[str, float]]]:
        """``(algorithm, order) -> (errors per step, measured order, order per channel)``."""
        out = {}
        keys = dict.fromkeys((r["algorithm"], r["extrapolation"]) for r in self.rows)
        for key in keys:
            rows = [r for r in self.rows if (r["algorithm"], r["extrapolation"]) == key]
            errs = [r["error"] for r in rows]
            per = {k: measured_order(self.steps, [r[k] for r in rows]) for k in self.channels}
            out[key] = (errs, measured_order(self.steps, errs), per)
        return out

    def summary(self) -> list[dict]:
        return [{"algorithm": a, "extrapolation": p, "errors": e, "measured_order": o,
                 "expected_order": p + 1, "per_channel_order": pc}
                for (a, p), (e, o, pc) in self.table().items()]


def convergence_study(exp, steps, algorithms, orders, reference, channels,
                      fmu_dir="fmus") -> ConvergenceStudy:
    """Run the co-simulation of ``exp`` at every step, algorithm and extrapolation order.

    Parameters
    ----------
    exp : vbfmu.config.Experiment
    steps : sequence of float
        Communication steps [s].
    algorithms : sequence of str
        Master algorithms.
    orders : sequence of int
        Extrapolation orders.
    reference : vbfmu.results.SimulationResult
        Monolithic reference of the same experiment.
    channels : list of str
        Channels to measure.
    fmu_dir : path-like
        FMU build/cache folder.

    Raises
    ------
    VbfmuError
        A run ended early (partial) for another reason than an unstable coupling.
    """
    from ..cosim import run_cosim
    from ..cosim.overrides import with_overrides
    from ..errors import UnstableStepError, VbfmuError
    from ..scenario import build_scenario

    steps = sorted(steps, reverse=True)
    study = ConvergenceStudy(list(steps), list(channels))
    for alg in algorithms:
        for p in orders:
            for h in steps:
                variant = with_overrides(exp, {"master.algorithm": alg, "master.step": h,
                                               "master.extrapolation": p})
                try:
                    res = run_cosim(build_scenario(variant), variant.master, fmu_dir=fmu_dir,
                                    progress=False)
                    if not res.success:
                        raise VbfmuError(f"{alg}, order {p}, h = {h:g} s: {res.message}")
                    cmp = res.compare(reference, list(channels))
                    per = {k: cmp[k]["rel_peak"] for k in channels}
                    wall = res.info.get("wall_time_s")
                except UnstableStepError:
                    per, wall = {k: float("nan") for k in channels}, None
                study.rows.append({"algorithm": alg, "extrapolation": p, "step": h,
                                   "error": max(per.values()), "wall_time_s": wall, **per})
    return study
