"""The ``study:`` section of an experiment: runs over axes of experiment keys
(``vbfmu study``, :mod:`vbfmu.study`).

An axis varies one scalar key of the experiment, named by its dotted path
(``vehicle.speed``, ``road.seed``, ``vehicle.k1``, ``bridge.damping_ratio``): a grid
(``start``, ``stop``, ``num``; or ``points``) or ``count`` random draws from a
``distribution`` with a ``seed``. The axes are combined as a ``product`` (every
combination) or ``zip``-ped (the i-th value of every axis, all of one length). Whether a
path exists in the experiment and takes the values given is checked against the
experiment by :func:`vbfmu.study.spec.build_spec`.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .common import CrossingRuns, Finite, Strict

#: response group -> what it adds to a run's row
RESPONSES = {
    "w_mid": "mid-span deflection: static and dynamic maxima, DAF_w_mid",
    "w_contact": "bridge deflection under the contacts: maxima, DAF_w_contact",
    "contact_force": "contact force maxima and minima over the static load: "
                     "DAF_F_<contact>, Fmin_ratio_<contact>",
    "acceleration": "peak vehicle accelerations acc_peak_<dof>",
    "comfort": "ISO 2631-1 ride comfort of the body DOF: a_w_rms, a_rms, a_peak, "
               "crest_factor",
}

#: distribution -> its parameters (all required)
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("mean", "std"),
    "integers": ("low", "high"),
}

_GRID = ("start", "stop", "num")
_PARAMS = ("low", "high", "mean", "std")


class AxisConfig(Strict):
    """Values of one axis: a grid, points, or random draws.

    * grid: ``{start, stop, num}`` (``scale: log`` for a geometric grid);
    * ``{points: [...]}``: the values given directly (numbers, strings or booleans);
    * random: ``{distribution, count, seed}`` with the distribution's parameters:
      ``uniform`` (``low``, ``high``), ``normal`` (``mean``, ``std``), ``lognormal``
      (``mean``, ``std`` of the variable itself, > 0), ``integers`` (``low``..``high``
      inclusive, drawn without repetition).

    Values of an axis must not repeat (a repeated run would be the same run).
    """

    start: Finite | None = None
    stop: Finite | None = None
    num: int | None = Field(None, ge=1, le=1_000_000)
    scale: Literal["linear", "log"] = "linear"
    points: list[float | int | str | bool] | None = Field(None, min_length=1,
                                                          max_length=1_000_000)
    distribution: Literal["uniform", "normal", "lognormal", "integers"] | None = None
    count: int | None = Field(None, ge=1, le=1_000_000, description="number of draws")
    seed: int = Field(0, ge=0, description="random seed of the draws")
    low: Finite | None = None
    high: Finite | None = None
    mean: Finite | None = None
    std: Finite | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        grid = [k for k in _GRID if getattr(self, k) is not None]
        params = [k for k in _PARAMS if getattr(self, k) is not None]
        kinds = [bool(grid), self.points is not None, self.distribution is not None]
        if sum(kinds) != 1:
            raise ValueError("give exactly one of: 'start', 'stop', 'num' (a grid); "
                             "'points'; or 'distribution' with 'count'")
        if self.distribution is None:
            if params or self.count is not None:
                extra = params + (["count"] if self.count is not None else [])
                raise ValueError(f"{extra} belong to a random axis ('distribution')")
        if grid:
            if len(grid) != 3:
                raise ValueError("a grid needs 'start', 'stop' and 'num'")
            if self.scale == "log" and not (self.start > 0 and self.stop > 0):
                raise ValueError("a log grid needs start > 0 and stop > 0")
            if self.num > 1 and self.start == self.stop:
                raise ValueError("start == stop with num > 1 repeats one value")
        elif self.points is not None:
            if len({(type(p), p) for p in self.points}) != len(self.points):
                raise ValueError("points must not repeat")
        else:
            self._check_distribution(params)
        return self

    def _check_distribution(self, params) -> None:
        d = self.distribution
        need = DISTRIBUTIONS[d]
        if self.count is None:
            raise ValueError(f"a {d} axis needs 'count' (the number of draws)")
        missing = [k for k in need if getattr(self, k) is None]
        extra = [k for k in params if k not in need]
        if missing or extra:
            raise ValueError(f"{d} takes {', '.join(need)}"
                             + (f"; missing {missing}" if missing else "")
                             + (f"; not {extra}" if extra else ""))
        if d in ("uniform", "integers") and not self.low < self.high:
            if not (d == "integers" and self.low == self.high):
                raise ValueError(f"{d} needs low < high, got low = {self.low:g}, "
                                 f"high = {self.high:g}")
        if d in ("normal", "lognormal") and not self.std > 0:
            raise ValueError(f"{d} needs std > 0, got {self.std:g}")
        if d == "lognormal" and not self.mean > 0:
            raise ValueError(f"lognormal needs mean > 0, got {self.mean:g}")
        if d == "integers":
            if self.low != int(self.low) or self.high != int(self.high):
                raise ValueError("integers needs whole-number low and high")
            n = int(self.high) - int(self.low) + 1
            if self.count > n:
                raise ValueError(f"{self.count} draws without repetition from "
                                 f"{n} integers {int(self.low)}..{int(self.high)}")

    @property
    def kind(self) -> str:
        """``grid``, ``points`` or ``random``."""
        if self.points is not None:
            return "points"
        return "random" if self.distribution is not None else "grid"

    def values(self) -> list:
        """The axis values in order (Python scalars)."""
        import numpy as np

        if self.points is not None:
            return list(self.points)
        if self.distribution is None:
            f = np.geomspace if self.scale == "log" else np.linspace
            return [float(v) for v in f(self.start, self.stop, self.num)]
        rng = np.random.default_rng(self.seed)
        n = self.count
        if self.distribution == "uniform":
            v = rng.uniform(self.low, self.high, n)
        elif self.distribution == "normal":
            v = rng.normal(self.mean, self.std, n)
        elif self.distribution == "lognormal":
            s2 = np.log1p((self.std / self.mean) ** 2)
            v = rng.lognormal(np.log(self.mean) - 0.5 * s2, np.sqrt(s2), n)
        else:
            lo, hi = int(self.low), int(self.high)
            return [int(lo + k) for k in rng.choice(hi - lo + 1, size=n, replace=False)]
        return [float(x) for x in v]


class StudyConfig(CrossingRuns):
    """Runs over axes of experiment keys, with the responses kept per run.

    Each run is one crossing of the bridge (the vehicle must load it: ``options.gravity``
    or moving forces), its end time from its speed: ``window`` ``on_span`` ends when the
    front contact reaches x = L, ``exit`` when the last contact leaves the span, plus
    ``free_vibration`` fundamental periods 1/f1 of the bridge.
    """

    axes: dict[str, AxisConfig] = Field(min_length=1, description="dotted experiment key "
                                        "-> its values")
    combine: Literal["product", "zip"] = Field("product", description="every combination "
                                               "of the axes, or their i-th values together")
    responses: list[Literal["w_mid", "w_contact", "contact_force", "acceleration",
                            "comfort"]] = Field(
        default_factory=lambda: list(RESPONSES), min_length=1,
        description="response groups kept per run (vbfmu.config.study.RESPONSES)")
    solver: Literal["monolithic", "cosim"] = "monolithic"
    backend: str | None = Field(None, min_length=1, description="FMU backend of the "
                                "co-simulation (default: the experiment's fmu.backend)")
    window: Literal["on_span", "exit"] = "exit"
    batch_size: int | None = Field(None, ge=1, le=100_000, description="runs per task "
                                   "(default: chosen from the number of runs and workers)")
    retries: int = Field(3, ge=0, le=100, description="times a run whose worker died is "
                         "started again (local cluster; a remote scheduler's "
                         "distributed.scheduler.allowed-failures applies there)")

    @model_validator(mode="after")
    def _check(self):
        if self.combine == "zip":
            sizes = {p: len(a.values()) for p, a in self.axes.items()}
            if len(set(sizes.values())) > 1:
                raise ValueError("zip needs axes of one length, got "
                                 + ", ".join(f"{p}: {n}" for p, n in sizes.items()))
        return self
