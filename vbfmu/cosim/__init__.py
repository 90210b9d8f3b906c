"""The FMI 2.0 co-simulation master on :class:`fmpy.fmi2.FMU2Slave`.

``run_cosim(scenario)`` builds (or reuses) the vehicle and bridge FMUs, couples them
through the contact interface of docs/ARCHITECTURE.md and returns a
:class:`vbfmu.results.SimulationResult` with the same channels as the monolithic solver.

Modules
-------
``slave``          thin wrapper over FMU2Slave: names, one status gate, always freed
``extrapolation``  input polynomials of order 0, 1, 2 from past outputs and FMU rates
``coupling``       ports and histories of the vehicle and ground units
``algorithms``     ``jacobi``, ``gauss-seidel``, ``iterative`` (strategy objects)
``master``         communication grid, events, initialization, stability, progress
``ground``         rigid road and road-on-deck grounds the master evaluates itself
``fakes``          pure-Python slaves with the FMU contract (tests, no FMUs needed)
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from .algorithms import ALGORITHMS, Algorithm, make_algorithm, register
from .master import Master, MasterSettings, communication_points
from .slave import FmuSlave, SlaveBase, live_slaves

__all__ = ["ALGORITHMS", "Algorithm", "FmuSlave", "Master", "MasterSettings", "SlaveBase",
           "communication_points", "live_slaves", "make_algorithm", "open_units",
           "register", "run_cosim"]


def open_units(scenario, stack: contextlib.ExitStack, fmu_dir="fmus", fmus=None,
               fake: bool = False):
    """Instantiate the vehicle and ground slaves of ``scenario`` on ``stack``.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
    stack : contextlib.ExitStack
        Every slave is entered on it, so it is freed when the stack closes.
    fmu_dir : str or Path
        Where FMUs are built and cached.
    fmus : dict, optional
        ``{"vehicle": path, "bridge": path or None}`` to use instead of building; without a
        bridge, ``"road": path`` (a rigid-road FMU, :func:`vbfmu.fmu.ensure_road_fmu`) is
        the ground instead of the master's own road evaluation.
    fake : bool
        Use the pure-Python slaves of :mod:`vbfmu.cosim.fakes` (no FMUs).

    Returns
    -------
    (vehicle, ground, vehicle_start, ground_start)
    """
    from .ground import RoadGround, RoadOnDeck

    nc = scenario.vehicle.nc
    if fake:
        from .fakes import FakeBridge, FakeVehicle

        vehicle = stack.enter_context(FakeVehicle(scenario))
        vstart = FakeVehicle.start_values(scenario)
        bridge = stack.enter_context(FakeBridge(scenario)) if scenario.bridge is not None \
            else None
        bstart = {}
        if bridge is None:
            ground = stack.enter_context(RoadGround(scenario.road, nc))
        elif scenario.road is not None:
            ground = stack.enter_context(RoadOnDeck(bridge, scenario.road, nc))
        else:
            ground = bridge
        return vehicle, ground, vstart, bstart
    from ..fmu import bridge_start_values, ensure_fmus, vehicle_start_values

    paths = fmus if fmus is not None else ensure_fmus(scenario, out_dir=fmu_dir)
    vehicle = stack.enter_context(FmuSlave(paths["vehicle"], "vehicle"))
    vstart = vehicle_start_values(scenario)
    bstart = {}
    if scenario.bridge is not None:
        bpath = paths.get("bridge")
        if bpath is None:
            from ..errors import FmuCallError

            raise FmuCallError("bridge", "load", "the scenario has a bridge but no "
                               "bridge FMU was given")
        ground = stack.enter_context(FmuSlave(bpath, "bridge"))
        bstart = bridge_start_values(scenario)
    elif paths.get("road") is not None:  # a road FMU
        ground = stack.enter_context(FmuSlave(paths["road"], "road"))
    else:
        ground = stack.enter_context(RoadGround(scenario.road, nc))
    return vehicle, ground, vstart, bstart


def run_cosim(scenario, progress=None, fmu_dir="fmus", *, fmus=None, fake: bool = False,
              settings: MasterSettings | None = None, wrap=None):
    """Run ``scenario`` by co-simulation of its vehicle and bridge FMUs.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
    progress : bool or None
        Progress bar on stderr; None: only when stderr is a terminal.
    fmu_dir : str or Path
        FMU build and cache directory (``vbfmu.fmu.ensure_fmus``).
    fmus : dict, optional
        FMU files to use instead of building: ``{"vehicle": path, "bridge": path}``, or
        ``{"vehicle": path, "road": path}`` for a rigid-road FMU as the ground.
    fake : bool
        Use pure-Python slaves instead of FMUs (testing).
    settings : MasterSettings, optional
        Default: from ``scenario.exp.master``.
    wrap : callable, optional
        ``wrap(role, slave) -> slave`` applied to both units (fault injection, timing).

    Returns
    -------
    SimulationResult
        ``status="success"``; or ``"partial"`` with the samples up to a fault (an FMU
        call failing during the run, a contact leaving the ground, Ctrl-C) and the reason
        in ``message``.

    Raises
    ------
    UnstableStepError
        The communication step is too large for a stable coupling (no result).
    FmuCallError
        An FMU cannot be loaded, instantiated or initialized.
    ConfigError
        Master settings that do not fit the run.
    """
    exp = getattr(scenario, "exp", None)
    if settings is None:
        settings = MasterSettings.from_config(getattr(exp, "master", None))
    with contextlib.ExitStack() as stack:
        vehicle, ground, vstart, gstart = open_units(scenario, stack, fmu_dir, fmus, fake)
        if wrap is not None:
            vehicle = wrap("vehicle", vehicle)
            ground = wrap("ground", ground)
        master = Master(scenario, vehicle, ground, vstart, gstart, settings, progress)
        result = master.run()
    def path_of(unit):
        unit = getattr(unit, "inner", unit)
        p = getattr(unit, "path", None)
        return str(Path(p)) if p is not None else None

    result.info["fmus"] = {"vehicle": path_of(vehicle), "ground": path_of(ground)}
    return result
