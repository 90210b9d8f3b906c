"""The monolithic (reference) vehicle-bridge solver.

One adaptive integration of the coupled first-order system
:class:`vbfmu.physics.coupled.ModalSystem` (bridge in its modal coordinates, contacts as
rank-one terms, M_v inverted once), restarted at every event of the scenario: a contact
entering or leaving the span (the right-hand side changes form) and the impulse (the
velocities jump by ``M_a^-1 Q``). States on an event time are reported *after* the event.
"""

from __future__ import annotations

import time as _time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853, LSODA, RK45, Radau, odeint

from ..channels import make_channels
from ..errors import ConfigError
from ..physics.contact import on_span
from ..physics.coupled import CoupledModel, ModalSystem
from ..results import SimulationResult

METHODS = {"DOP853": DOP853, "RK45": RK45, "Radau": Radau, "LSODA": LSODA}


def _check(scenario, rtol, atol, method):
    src = getattr(scenario.exp, "source", None)
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; allowed: {sorted(METHODS)}", src,
                          "monolithic.method")
    if not (0.0 < rtol < 1.0):
        raise ConfigError(f"rtol must be in (0, 1), got {rtol!r}", src, "monolithic.rtol")
    if not (atol > 0.0 and np.isfinite(atol)):
        raise ConfigError(f"atol must be > 0, got {atol!r}", src, "monolithic.atol")
    if not scenario.speed > 0:
        raise ConfigError(f"speed must be > 0 m/s, got {scenario.speed!r}", src,
                          "vehicle.speed")
    veh = scenario.vehicle
    if scenario.bridge is not None and veh.nc:
        span = float(veh.offsets.max() - veh.offsets.min())
        if span >= scenario.bridge.params.L:
            raise ConfigError(f"vehicle length {span} m must be < bridge span "
                              f"L = {scenario.bridge.params.L} m", src, "vehicle")
    imp = scenario.impulse
    if imp is not None:
        if veh.contacts[imp.contact].dof is None:
            raise ConfigError(f"impulse on contact {veh.contacts[imp.contact].name!r}, which "
                              "has no vehicle DOF (a moving force); use a vehicle with DOFs",
                              src, "events.impulse.contact")
        if not (scenario.t_start < imp.t < scenario.t_end):
            raise ConfigError(f"impulse time {imp.t:g} s lies outside the run "
                              f"({scenario.t_start:g} s, {scenario.t_end:g} s)", src,
                              "events.impulse")


def segments(scenario) -> list[tuple[float, float]]:
    """Integration stretches ``[(t_a, t_b), ...]`` between consecutive events."""
    bounds = [scenario.t_start, *[float(e) for e in scenario.events], scenario.t_end]
    return [(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


@dataclass
class Trajectory:
    """Raw states of a monolithic run on the output grid (basis coordinates).

    Attributes
    ----------
    t : ndarray, shape (nt,)
    q, qd : ndarray, shape (nt, n)
        Bridge assumed-mode coordinates [m] and rates [m/s] (n = 0 without a bridge).
    u, ud : ndarray, shape (nt, nv)
        Vehicle DOFs and rates.
    status, message : str
    counters : dict
    info : dict
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    ud: np.ndarray
    status: str
    message: str
    counters: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)


def _settings(scenario, rtol, atol, method):
    cfg = getattr(scenario.exp, "monolithic", None)
    rtol = float(rtol if rtol is not None else (cfg.rtol if cfg is not None else 1e-9))
    atol = float(atol if atol is not None else (cfg.atol if cfg is not None else 1e-12))
    method = method if method is not None else (cfg.method if cfg is not None else "DOP853")
    _check(scenario, rtol, atol, method)
    return rtol, atol, method


def integrate(scenario, rtol=None, atol=None, method=None) -> Trajectory:
    """Integrate the coupled equations of ``scenario``; the states behind
    :func:`solve_monolithic` (same arguments, same errors)."""
    rtol, atol, method = _settings(scenario, rtol, atol, method)
    wall0 = _time.perf_counter()
    model = CoupledModel.from_scenario(scenario)
    system = ModalSystem(model)
    N = system.N
    t_out = np.asarray(scenario.t_out, dtype=float)
    Z = np.full((t_out.size, 2 * N), np.nan)
    n = system.n
    z = system.state(np.zeros(n), np.zeros(n), scenario.u0, scenario.ud0)
    atol_z = system.atol_vector(atol)  # atol in physical units, mapped to modal states
    counters = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "segments": 0}
    segs = segments(scenario)
    imp = scenario.impulse
    status, message = "success", "integration finished"
    filled = 0  # number of output samples written
    solver_cls = METHODS[method]
    L = scenario.bridge.params.L if scenario.bridge is not None else None

    try:
        for iseg, (ta, tb) in enumerate(segs):
            last = iseg == len(segs) - 1
            if imp is not None and np.isclose(ta, imp.t, rtol=0, atol=1e-12 * max(1, ta)):
                z = z + system.impulse_jump(imp.contact, imp.I0)
            tm = 0.5 * (ta + tb)
            on = on_span(model.positions(tm), L) if L is not None else np.zeros(model.nc, bool)
            f = system.rhs_factory(on)
            jac = system.jacobian_factory(on) if method in ("Radau", "LSODA") else None
            # output samples in [ta, tb) (and tb itself on the last stretch)
            hi = np.searchsorted(t_out, tb, side="right" if last else "left")
            idx = np.arange(filled, hi)
            if idx.size and t_out[idx[0]] == ta:
                Z[idx[0]] = z
                idx = idx[1:]
                filled += 1
            counters["segments"] += 1
            if method == "LSODA":
                z, filled, idx = _segment_lsoda(f, jac, ta, tb, z, t_out, idx, Z, filled,
                                                rtol, atol_z, counters)
            else:
                z, filled, idx = _segment_ivp(solver_cls, f, jac, ta, tb, z, t_out, idx, Z,
                                              filled, rtol, atol_z, counters, method)
            if not np.all(np.isfinite(z)):
                raise _Failure(f"state became non-finite at t = {tb:.6g} s")
            if idx.size:  # samples at tb of the last stretch
                Z[idx] = z
                filled = int(idx[-1]) + 1
    except _Failure as exc:
        status, message = ("partial" if filled > 1 else "failed"), str(exc)
    except (FloatingPointError, ValueError, np.linalg.LinAlgError) as exc:
        status, message = ("partial" if filled > 1 else "failed"), f"{method}: {exc}"

    wall = _time.perf_counter() - wall0
    keep = slice(0, filled if status != "success" else t_out.size)
    q, qd, u, ud = system.split(Z[keep])
    info = {
        "method": method,
        "error_control": {"rtol": rtol, "atol": atol,
                          "norm": "weighted RMS of err / (atol_i + rtol |z_i|)",
                          "state": "[eta, eta', u, u'] (bridge modal, vehicle DOFs)",
                          "atol_units": "physical: m (m/s) on bridge basis coordinates "
                                        "and vehicle DOFs"},
        "wall_time_s": wall,
        "n_modes": n,
        "events": [float(e) for e in scenario.events],
    }
    return Trajectory(t_out[keep], q, qd, u, ud, status, message, counters, info)


def solve_monolithic(scenario, rtol=None, atol=None, method=None) -> SimulationResult:
    """Solve the coupled vehicle-bridge problem of ``scenario`` in one adaptive integration.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
        The run; ``bridge=None`` puts the vehicle on a rigid road.
    rtol, atol : float, optional
        Relative and absolute tolerance of the local error control (scipy's weighted RMS
        norm of ``err_i / (atol_i + rtol |z_i|)``). Defaults: ``scenario.exp.monolithic``.
        The state is ``[eta, eta', u, u']`` with ``eta`` the bridge's mass-normalized modal
        coordinates; ``atol`` is in physical units (m, m/s on the bridge basis coordinates
        q and the vehicle DOFs) and mapped onto eta by
        :meth:`~vbfmu.physics.coupled.ModalSystem.atol_vector`.
    method : str, optional
        ``"DOP853"`` (default), ``"RK45"``, ``"Radau"`` (scipy ``OdeSolver`` classes,
        dense output onto the grid) or ``"LSODA"`` (ODEPACK driven from Fortran through
        ``scipy.integrate.odeint``: the fastest for small systems).

    Returns
    -------
    SimulationResult
        Channels from :func:`vbfmu.channels.make_channels` on ``scenario.t_out``;
        ``counters``: ``nfev``, ``njev``, ``nlu``, ``steps``, ``segments``; ``info``:
        method, error control (rtol, atol), wall time, number of modes, event times.
        A numerical failure gives ``status="failed"`` (or ``"partial"`` with the samples up
        to the failing stretch) and a message; it never raises.

    Raises
    ------
    ConfigError
        Bad input: unknown method, tolerance out of range, speed <= 0, vehicle longer than
        the span, impulse outside the run or on a contact without a DOF.
    """
    tr = integrate(scenario, rtol, atol, method)
    channels = make_channels(scenario, tr.t, tr.q, tr.qd, tr.u, tr.ud)
    return SimulationResult(tr.t, channels, solver="monolithic", status=tr.status,
                            message=tr.message, counters=tr.counters, info=tr.info)


def _segment_ivp(solver_cls, f, jac, ta, tb, z, t_out, idx, Z, filled, rtol, atol, counters,
                 method):
    """One stretch with a scipy ``OdeSolver``; dense output onto the samples ``idx``."""
    kw = {"jac": jac} if jac is not None else {}
    solver = solver_cls(f, ta, z, tb, rtol=rtol, atol=atol, **kw)
    while True:
        msg = solver.step()
        if solver.status == "failed":
            raise _Failure(f"{method} failed at t = {solver.t:.6g} s: {msg}")
        counters["steps"] += 1
        if idx.size:
            k = np.searchsorted(t_out[idx], solver.t, side="right")
            if k:
                sel = idx[:k]
                Z[sel] = solver.dense_output()(t_out[sel]).T
                filled = int(sel[-1]) + 1
                idx = idx[k:]
        if solver.status == "finished":
            break
    counters["nfev"] += int(solver.nfev)
    counters["njev"] += int(getattr(solver, "njev", 0))
    counters["nlu"] += int(getattr(solver, "nlu", 0))
    return solver.y.copy(), filled, idx


def _segment_lsoda(f, jac, ta, tb, z, t_out, idx, Z, filled, rtol, atol, counters):
    """One stretch with ODEPACK's LSODA driven from Fortran (``scipy.integrate.odeint``):
    the same method as scipy's ``LSODA`` class, without a Python call per step. Samples
    come from LSODA's own interpolation (Nordsieck history), as accurate as its steps."""
    ts = np.concatenate([[ta], t_out[idx], [tb]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Y, info = odeint(f, z, ts, Dfun=jac, rtol=rtol, atol=atol, tfirst=True,
                         full_output=True, mxstep=10_000_000)
    counters["nfev"] += int(info["nfe"][-1])
    counters["njev"] += int(info["nje"][-1])
    counters["steps"] += int(info["nst"][-1])
    msg = str(info.get("message", ""))
    if not np.all(np.isfinite(Y)):
        raise _Failure(f"LSODA failed in ({ta:.6g} s, {tb:.6g} s): the state became "
                       "non-finite")
    if not msg.startswith("Integration successful"):
        raise _Failure(f"LSODA failed in ({ta:.6g} s, {tb:.6g} s): {msg}")
    if idx.size:
        Z[idx] = Y[1:-1]
        filled = int(idx[-1]) + 1
    return Y[-1].copy(), filled, idx[:0]


class _Failure(Exception):
    """Internal: a numerical failure to be reported in the result, not raised."""
