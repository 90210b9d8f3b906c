"""The monolithic (reference) vehicle-bridge solver.

One adaptive integration of the coupled first-order system
:class:`vbfmu.physics.coupled.ModalSystem` (bridge in its modal coordinates, contacts as
rank-one terms, M_v inverted once), restarted at every event of the scenario: a contact
entering or leaving the span (the right-hand side changes form) and the impulse (the
velocities jump by ``M_a^-1 Q``). At every event the output has two samples, just before
and just after it (:attr:`vbfmu.scenario.Scenario.out_event`).
"""

from __future__ import annotations

import dataclasses
import time as _time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import odeint

from ..channels import make_channels
from ..physics.contact import on_span
from ..physics.coupled import ModalSystem
from ..results import SimulationResult
from ..scenario import event_sample_tol
from .settings import MonolithicSettings, method_class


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


def resolve_settings(settings: MonolithicSettings | None = None, **overrides
                     ) -> MonolithicSettings:
    """``settings`` (default :class:`MonolithicSettings`) with the overrides that are not
    None (``rtol``, ``atol``, ``method``), validated."""
    base = settings if settings is not None else MonolithicSettings()
    upd = {k: v for k, v in overrides.items() if v is not None}
    return dataclasses.replace(base, **upd) if upd else base


def integrate(scenario, settings: MonolithicSettings | None = None, *, rtol=None, atol=None,
              method=None, progress=False) -> Trajectory:
    """Integrate the coupled equations of ``scenario``; the states behind
    :func:`solve_monolithic` (same arguments)."""
    from .. import _markers
    from ..progress import TimeBar
    from ..sizing import check_monolithic

    settings = resolve_settings(settings, rtol=rtol, atol=atol, method=method)
    rtol, atol, method = settings.rtol, settings.atol, settings.method
    check_monolithic(scenario, method)  # refuse a run of hours up front
    wall0 = _time.perf_counter()
    bar = TimeBar(progress, scenario.t_start, scenario.t_end, f"monolithic {method}")
    interrupted = None
    model = scenario.model
    system = ModalSystem(model)
    N = system.N
    t_out = np.asarray(scenario.t_out, dtype=float)
    kinds = scenario.out_event
    etol = event_sample_tol(t_out)
    Z = np.full((t_out.size, 2 * N), np.nan)
    n = system.n
    z = system.state(np.zeros(n), np.zeros(n), scenario.u0, scenario.ud0)
    atol_z = system.atol_vector(atol)  # atol in physical units, mapped to modal states
    counters = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0, "segments": 0}
    segs = segments(scenario)
    imp = scenario.impulse
    status, message = "success", "integration finished"
    filled = 0  # number of output samples written
    solver_cls = method_class(method)
    L = scenario.bridge.params.L if scenario.bridge is not None else None

    try:
        _markers.reached("solving")
        for iseg, (ta, tb) in enumerate(segs):
            last = iseg == len(segs) - 1
            if imp is not None and np.isclose(ta, imp.t, rtol=0, atol=1e-12 * max(1, ta)):
                z = z + system.impulse_jump(imp.contact, imp.I0)
            tm = 0.5 * (ta + tb)
            on = on_span(model.positions(tm), L) if L is not None else np.zeros(model.nc, bool)
            f = _watched(system.rhs_factory(on), bar)
            jac = system.jacobian_factory(on) if method in ("Radau", "LSODA") else None
            # output samples of this stretch: [ta, tb), the sample just before the event at
            # tb, and tb itself on the last stretch; a sample within rounding of ta or tb
            # is at ta or tb (the state there, no integration to it). A grid time within
            # etol of an event is that event's after-sample (scenario.with_event_samples),
            # on whichever side of the event it lies: it starts the next stretch
            tol = 1e-12 * max(1.0, abs(tb))
            if last:
                hi = int(np.searchsorted(t_out, tb + tol, side="right"))
            else:
                hi = int(np.searchsorted(t_out, tb - etol, side="right"))
                while hi < t_out.size and kinds[hi] == -1 and abs(t_out[hi] - tb) <= etol:
                    hi += 1
            idx = np.arange(filled, hi)
            near = etol if iseg else 1e-12 * max(1.0, abs(ta))
            at_start = idx[np.abs(t_out[idx] - ta) <= near] if idx.size else idx
            if at_start.size:
                Z[at_start] = z
                idx = idx[at_start.size:]
                filled = int(at_start[-1]) + 1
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
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: the samples so far, flagged
        interrupted = getattr(exc, "signal", "SIGINT")
        # the rows are filled in order; the stretch being integrated may have filled more
        unfilled = np.flatnonzero(np.isnan(Z[:, 0])) if Z.shape[1] else np.array([filled])
        filled = int(unfilled[0]) if unfilled.size else t_out.size
        t_done = float(t_out[filled - 1]) if filled else scenario.t_start
        status = "partial"
        message = f"interrupted by {interrupted} at t = {t_done:.6g} s"
    finally:
        bar.close()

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
    if interrupted is not None:
        info["interrupted"] = interrupted
    if status != "success":
        info["partial"] = True
    return Trajectory(t_out[keep], q, qd, u, ud, status, message, counters, info)


def solve_monolithic(scenario, settings: MonolithicSettings | None = None, *, rtol=None,
                     atol=None, method=None, progress=False) -> SimulationResult:
    """Solve the coupled vehicle-bridge problem of ``scenario`` in one adaptive integration.

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
        The run; ``bridge=None`` puts the vehicle on a rigid road.
    settings : MonolithicSettings, optional
        Method and tolerances (default ``MonolithicSettings()``; an experiment's are
        ``exp.monolithic``).
    rtol, atol : float, optional
        Override the settings' relative and absolute tolerance of the local error control
        (scipy's weighted RMS norm of ``err_i / (atol_i + rtol |z_i|)``).
        The state is ``[eta, eta', u, u']`` with ``eta`` the bridge's mass-normalized modal
        coordinates; ``atol`` is in physical units (m, m/s on the bridge basis coordinates
        q and the vehicle DOFs) and mapped onto eta by
        :meth:`~vbfmu.physics.coupled.ModalSystem.atol_vector`.
    method : str, optional
        Override the settings' method: ``"DOP853"``, ``"RK45"``, ``"Radau"`` (scipy
        ``OdeSolver`` classes, dense output onto the grid) or ``"LSODA"`` (ODEPACK driven
        from Fortran through ``scipy.integrate.odeint``: the fastest for small systems).

    progress : bool or None
        Progress bar on stderr for runs longer than 2 s (None: only on a terminal).

    Returns
    -------
    SimulationResult
        Channels from :func:`vbfmu.channels.make_channels` on ``scenario.t_out``;
        ``counters``: ``nfev``, ``njev``, ``nlu``, ``steps``, ``segments``; ``info``:
        method, error control (rtol, atol), wall time, number of modes, event times.
        A numerical failure gives ``status="failed"`` (or ``"partial"`` with the samples up
        to the failing stretch) and a message; it never raises. Ctrl-C (or SIGTERM under
        the CLI) gives ``"partial"`` with the samples reached and ``info["interrupted"]``
        the signal's name (LSODA, which runs in Fortran, keeps the samples up to the last
        event before the interrupt).

    Raises
    ------
    ValueError
        An override out of range (unknown method, tolerance out of range); the scenario
        itself was checked when it was built.
    ConfigError
        A run estimated to take longer than ``VBFMU_MAX_HOURS`` (:mod:`vbfmu.sizing`).
    """
    tr = integrate(scenario, settings, rtol=rtol, atol=atol, method=method,
                   progress=progress)
    channels = make_channels(scenario, tr.t, tr.q, tr.qd, tr.u, tr.ud)
    return SimulationResult(tr.t, channels, solver="monolithic", status=tr.status,
                            message=tr.message, counters=tr.counters, info=tr.info,
                            event=scenario.out_event[:tr.t.size], scenario=scenario)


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
    come from LSODA's own interpolation (Nordsieck history), as accurate as its steps.

    ``odeint`` needs strictly increasing times: samples within rounding of ``tb`` take
    the end state instead of being passed to it."""
    tol = 1e-12 * max(1.0, abs(tb))
    inner = idx[t_out[idx] < tb - tol]
    end = idx[inner.size:]
    ts = np.concatenate([[ta], t_out[inner], [tb]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Y, info = odeint(f, z, ts, Dfun=jac, rtol=rtol, atol=atol, tfirst=True,
                         full_output=True, mxstep=10_000_000)
    msg = str(info.get("message", ""))
    if not msg.startswith("Integration successful"):
        raise _Failure(f"LSODA failed in ({ta:.6g} s, {tb:.6g} s): {msg.strip()}")
    counters["nfev"] += int(info["nfe"][-1])
    counters["njev"] += int(info["nje"][-1])
    counters["steps"] += int(info["nst"][-1])
    if not np.all(np.isfinite(Y)):
        raise _Failure(f"LSODA: the state became non-finite in ({ta:.6g} s, {tb:.6g} s)")
    if inner.size:
        Z[inner] = Y[1:-1]
        filled = int(inner[-1]) + 1
    if end.size:
        Z[end] = Y[-1]
        filled = int(end[-1]) + 1
    return Y[-1].copy(), filled, idx[:0]


def _watched(f, bar):
    """``f`` reporting its time to the progress bar (``f`` itself when no bar can show)."""
    if not bar.enabled:
        return f
    update = bar.update

    def fw(t, z):
        update(t)
        return f(t, z)

    return fw


class _Failure(Exception):
    """Internal: a numerical failure to be reported in the result, not raised."""
