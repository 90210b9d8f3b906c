"""``run_ssp``: vbfmu's master (or the monolithic solver) on the system of an SSP."""

from __future__ import annotations

import os

from ..results import SimulationResult


def run_ssp(path: str | os.PathLike, solver: str = "cosim", *, progress: bool | None = False,
            monolithic=None) -> SimulationResult:
    """Run the system an SSP describes.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` archive (vbfmu's export, or another tool's with vbfmu FMUs).
    solver : {"cosim", "monolithic"}
        ``cosim``: vbfmu's master on the archive's FMUs, wired and started as the SSD and
        its parameter sets say (:mod:`vbfmu.ssp.plan`); ``monolithic``: the reference
        solver on the same physics (``monolithic``: its settings, default
        :class:`~vbfmu.monolithic.MonolithicSettings`).
    progress : bool or None
        Progress bar on stderr (None: only on a terminal).

    Returns
    -------
    SimulationResult
        As :func:`vbfmu.simulate`; ``info["ssp"]`` is the archive, ``info["fmus"]`` the
        FMUs in it.

    Raises
    ------
    ConfigError
        A bad archive (one line naming the file in it and what is wrong).
    UnstableStepError, FmuCallError
        As for :func:`vbfmu.cosim.run_cosim`.
    """
    from .plan import plan
    from .read import open_ssp

    with open_ssp(path) as system:
        p = plan(system)
        if solver == "monolithic":
            from ..monolithic import solve_monolithic

            res = solve_monolithic(p.scenario, monolithic)
        elif solver == "cosim":
            from ..cosim import run_cosim

            res = run_cosim(p.scenario, p.settings, fmus=p.fmus, progress=progress)
            by_path = {c.path: c for c in system.components.values()}
            res.info["fmus"] = {role: by_path[f].source for role, f in p.fmus.items()}
        else:
            from ..errors import ConfigError

            raise ConfigError(f"unknown solver {solver!r}; allowed: cosim, monolithic")
    res.info["ssp"] = str(path)
    res.info["ssp_settings"] = "vbfmu annotation" if p.annotated else "defaults"
    res.scenario = p.scenario
    return res
