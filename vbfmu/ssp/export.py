"""``export_ssp``: an experiment as an SSP 1.0 archive a generic FMI tool can run.

The archive holds ``SystemStructure.ssd`` (components, connectors, connections, units,
default experiment with vbfmu's master settings as an annotation), one SSV parameter set
per FMU (``resources/<component>.ssv``) and the FMUs (``resources/*.fmu``, built or
reused from ``fmu_dir``), and, for an experiment with an impulse, the impulse source FMU
(:mod:`vbfmu.fmu.core.impulse`) connected to the vehicle's ``impulse_j`` inputs.
"""

from __future__ import annotations

import os
from pathlib import Path

from .xml import SSD_FILE


def default_backend() -> str:
    """The backend an export uses unless told: ``native`` where it can be built (a C
    compiler is installed: FMUs that need nothing of the host), else ``pythonfmu``
    (:func:`vbfmu.fmu.resolve_backend`)."""
    from ..fmu import resolve_backend

    return resolve_backend("auto")


def system_specs(scenario, step: float) -> dict:
    """Component name -> FmuSpec of every FMU of the exported system: ``vehicle``,
    ``bridge`` or ``road``, and ``impulse`` when the scenario has one."""
    from ..fmu import impulse_spec, scenario_specs

    specs = dict(scenario_specs(scenario, step))
    if scenario.impulse is not None:
        specs["impulse"] = impulse_spec(scenario, step)
    return specs


def export_ssp(experiment, out=None, *, backend: str | None = None,
               fmu_dir: str | os.PathLike = "fmus", force: bool = False,
               **overrides) -> Path:
    """Write the SSP of an experiment.

    Parameters
    ----------
    experiment : path, mapping or Experiment
        As for :func:`vbfmu.load_experiment`.
    out : path-like, optional
        The ``.ssp`` file (default: ``<experiment name>.ssp`` in the working directory);
        written atomically.
    backend : str, optional
        FMU backend (a key of :data:`vbfmu.fmu.BACKENDS`; default
        :func:`default_backend`).
    fmu_dir : path-like
        Where the FMUs are built and cached (as for ``vbfmu build``).
    force : bool
        Rebuild the FMUs even if up to date.
    **overrides
        Replace keys of the experiment (as for :func:`vbfmu.simulate`).

    Returns
    -------
    Path
        The archive.

    Raises
    ------
    ConfigError
        Bad experiment, overrides or backend; an output folder that cannot be written.
    FmuCallError
        An FMU build failed.
    """
    from ..api import load_experiment
    from ..errors import ConfigError
    from ..fmu import ensure_fmu
    from ..scenario import build_scenario
    from .archive import write_archive
    from .schema import check_ssd, check_ssv
    from .ssd import write_ssd
    from .ssv import write_ssv
    from .system import RESOURCES, describe_system

    exp = load_experiment(experiment, **overrides)
    sc = build_scenario(exp)
    backend = backend or default_backend()
    specs = system_specs(sc, exp.master.step)
    fmus = {name: ensure_fmu(spec, fmu_dir, force, backend) for name, spec in specs.items()}
    d = describe_system(sc, specs, {n: p.name for n, p in fmus.items()}, exp.master,
                        exp.time.output_dt, {n: _variables(p) for n, p in fmus.items()})
    d.generation_tool = _tool(backend)
    members: dict = {SSD_FILE: write_ssd(d)}
    for c in d.components:
        for b in c.bindings:
            members[b.source] = write_ssv(c.name, b.values, d.units)
    for p in fmus.values():
        members[f"{RESOURCES}/{p.name}"] = p
    for name, data in members.items():  # what vbfmu writes must be valid: else a bug here
        if isinstance(data, bytes):
            (check_ssd if name == SSD_FILE else check_ssv)(data)
    dest = Path(out) if out is not None else Path(f"{sc.name}.ssp")
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        return write_archive(dest, members)
    except OSError as exc:
        raise ConfigError(f"cannot write {dest}: {exc.strerror or exc}", None, "--out") \
            from None


def _variables(fmu) -> set[str]:
    """The variable names of an FMU file (its modelDescription)."""
    from fmpy import read_model_description

    return {v.name for v in read_model_description(str(fmu), validate=False).modelVariables}


def _tool(backend: str) -> str:
    from .. import __version__

    return f"vbfmu {__version__} (FMU backend {backend})"
