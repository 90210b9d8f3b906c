"""The Python entry points, in the style of ``fmpy.simulate_fmu`` and ``solve_ivp``.

>>> import vbfmu
>>> res = vbfmu.simulate("experiments/seed_bridge.yaml", solver="monolithic")  # doctest: +SKIP
>>> res["bridge.w_mid"].max()                                                   # doctest: +SKIP

``experiment`` is everywhere a path to a YAML file, a mapping with the same content, or an
:class:`~vbfmu.config.Experiment` already loaded. Overrides replace keys of the experiment
before it is validated: a section as a mapping (``master={"step": 5e-4}``, merged into
the file's section) or one key with ``__`` between section and key
(``vehicle__speed=20.0``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from .config.experiment import Experiment
from .results import SimulationResult

__all__ = ["Comparison", "build_fmus", "compare", "load_experiment", "simulate"]

Solver = Literal["cosim", "monolithic"]


def load_experiment(experiment: str | os.PathLike | Mapping | Experiment,
                    **overrides: Any) -> Experiment:
    """A validated experiment from a YAML file, a mapping or an experiment, with overrides.

    Parameters
    ----------
    experiment : path, mapping or Experiment
    **overrides
        ``section={...}`` merged into a section, or ``section__key=value``.

    Returns
    -------
    Experiment

    Raises
    ------
    ConfigError
        A missing file, malformed YAML, an unknown key, a wrong type or a non-physical
        value, after the overrides (the message names the file and the key).
    """
    from .config.loader import drop_none, validate_experiment
    from .config.loader import load_experiment as load_file

    if isinstance(experiment, Mapping):
        data, source = dict(experiment), "<experiment>"
    else:
        exp = experiment if isinstance(experiment, Experiment) else load_file(experiment)
        if not overrides:
            return exp
        data, source = exp.model_dump(exclude={"source"}), exp.source or "<experiment>"
    data = drop_none(data)
    for key, value in overrides.items():
        section, _, sub = key.partition("__")
        if sub:
            node = data.setdefault(section, {})
            for part in sub.split("__")[:-1]:
                node = node.setdefault(part, {})
            node[sub.split("__")[-1]] = value
        elif isinstance(value, Mapping) and isinstance(data.get(section), Mapping):
            data[section] = {**data[section], **value}
        else:
            data[section] = value
    return validate_experiment(data, source)


def simulate(experiment: str | os.PathLike | Mapping | Experiment, solver: Solver | None = None,
             *, backend: str | None = None, fmu_dir: str | os.PathLike = "fmus",
             progress: bool | None = False, **overrides: Any) -> SimulationResult:
    """Run an experiment and return its result.

    Parameters
    ----------
    experiment : path, mapping or Experiment
        The experiment (see :func:`load_experiment`).
    solver : {"cosim", "monolithic"}, optional
        Default: the experiment's ``solver``.
    backend : str, optional
        Co-simulation only: the FMU backend (``"pythonfmu"``, ``"native"`` where built, or
        ``"inprocess"`` for the FMU models without packaging); default: the experiment's
        ``fmu.backend``.
    fmu_dir : path-like
        Where FMUs are built and cached (co-simulation).
    progress : bool or None
        Progress bar on stderr (None: only on a terminal).
    **overrides
        Replace keys of the experiment (see the module docstring).

    Returns
    -------
    SimulationResult
        Time-first named channels (``result["vehicle.y1"]``), status, counters, info and
        the scenario it was run on; ``to_csv``, ``to_dataframe``, ``plot``.

    Raises
    ------
    ConfigError
        Bad experiment or overrides, or a run too large for memory or estimated longer
        than ``VBFMU_MAX_HOURS`` (before any work; :mod:`vbfmu.sizing`).
    UnstableStepError
        The co-simulation step is too large to be stable.
    FmuCallError
        An FMU cannot be built, loaded or initialized.
    """
    from .scenario import build_scenario

    exp = load_experiment(experiment, **overrides)
    sc = build_scenario(exp)
    solver = solver or exp.solver
    if solver == "monolithic":
        from .monolithic import solve_monolithic

        res = solve_monolithic(sc, exp.monolithic, progress=progress)
    elif solver == "cosim":
        from .cosim import run_cosim

        res = run_cosim(sc, exp.master, backend=backend or exp.fmu.backend, fmu_dir=fmu_dir,
                        progress=progress)
    else:
        from .errors import ConfigError

        raise ConfigError(f"unknown solver {solver!r}; allowed: cosim, monolithic",
                          exp.source, "solver")
    res.scenario = sc
    return res


def build_fmus(experiment: str | os.PathLike | Mapping | Experiment,
               out_dir: str | os.PathLike = "fmus", *, backend: str | None = None,
               force: bool = False, **overrides: Any) -> dict[str, Path]:
    """Build (or reuse) the FMUs an experiment's co-simulation needs.

    Parameters
    ----------
    experiment : path, mapping or Experiment
    out_dir : path-like
        Folder of the FMU files.
    backend : str, optional
        FMU backend (default: the experiment's ``fmu.backend``).
    force : bool
        Rebuild even if up to date.
    **overrides
        Replace keys of the experiment.

    Returns
    -------
    dict
        ``{"vehicle": Path, "bridge": Path}`` (``"road"`` instead of ``"bridge"`` on a
        rigid road). The FMUs carry the experiment's start values and its
        DefaultExperiment (communication step ``master.step``). A cached FMU is verified
        (content hash) and rebuilt if damaged (with a
        :class:`~vbfmu.fmu.verify.FmuRebuiltWarning`).

    Raises
    ------
    ConfigError
        Bad experiment, or ``out_dir`` a file or not writable (before any work).
    """
    from .fmu import ensure_fmus
    from .outdir import check_writable_dir
    from .scenario import build_scenario

    exp = load_experiment(experiment, **overrides)
    sc = build_scenario(exp)
    check_writable_dir(out_dir, "out_dir")  # a file, or a folder we cannot write: refused
    return ensure_fmus(sc, out_dir, force=force,
                       backend=backend or exp.fmu.backend, step=exp.master.step)


@dataclass
class Comparison:
    """Co-simulation against the monolithic solver (:func:`compare`).

    Attributes
    ----------
    cosim, reference : SimulationResult
        The co-simulation and the monolithic reference.
    rows : list of dict
        Per channel: ``channel``, ``peak``, ``max_abs``, ``rel_peak``, ``rel_l2``,
        ``tolerance``, ``pass``.
    passed : bool
        Every channel with a tolerance within it.
    """

    cosim: SimulationResult
    reference: SimulationResult
    rows: list
    passed: bool

    def error(self, channel: str) -> float:
        """Max abs error of ``channel`` relative to its peak."""
        return float(next(r["rel_peak"] for r in self.rows if r["channel"] == channel))


def compare(experiment: str | os.PathLike | Mapping | Experiment, *,
            backend: str | None = None, fmu_dir: str | os.PathLike = "fmus",
            **overrides: Any) -> Comparison:
    """Run the co-simulation and the monolithic solver and compare them per channel
    against the experiment's ``compare.tolerance``.

    Parameters
    ----------
    experiment : path, mapping or Experiment
    backend, fmu_dir
        As for :func:`simulate`.
    **overrides
        Replace keys of the experiment.
    """
    from .analysis.compare import compare_results

    exp = load_experiment(experiment, **overrides)
    ref = simulate(exp, "monolithic")
    cos = simulate(exp, "cosim", backend=backend, fmu_dir=fmu_dir)
    c = compare_results(cos, ref, exp.compare.tolerance, exp.source)
    return Comparison(cos, ref, c.rows, c.passed)
