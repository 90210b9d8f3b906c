"""The modal study of an experiment: run it, write summary.json, frf.csv and the plots, and
render the short human-readable report (``vbfmu modal``).

The study works for any vehicle with DOFs on the common interface; the seed's half car is
the default experiment (``experiments/halfcar_seed.yaml``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..physics.vehicle import LinearVehicle
from ..results import atomic_write, write_json
from .frf import FrequencyResponse, sine_road_response
from .modal import ModalAnalysis, modal_analysis


@dataclass
class ModalStudy:
    """Result of :func:`run_study`.

    Attributes
    ----------
    name : str
        Experiment name.
    source : str
        Experiment file.
    vehicle : LinearVehicle
    y0, Lr : float
        Road amplitude [m] and length scale [m] (``r = y0 sin(x / Lr)``).
    grid : str
        ``"omega"`` or ``"speed"``: which grid the experiment gave.
    axes : str
        ``"linear"`` or ``"log"`` plot axes.
    analysis : ModalAnalysis
    frf : FrequencyResponse
    """

    name: str
    source: str
    vehicle: LinearVehicle
    y0: float
    Lr: float
    grid: str
    axes: str
    analysis: ModalAnalysis
    frf: FrequencyResponse

    @property
    def response_order(self) -> list[str]:
        """DOFs in output order: the engine (``xe``) first if there is one."""
        dofs = list(self.vehicle.dofs)
        return (["xe"] + [d for d in dofs if d != "xe"]) if "xe" in dofs else dofs

    def resonance_peaks(self, dof: str) -> list[dict]:
        """Local amplitude maxima of ``dof`` on the grid (frequency, speed, amplitude)."""
        out = []
        X = self.frf[dof]
        for i in self.frf.peaks(dof):
            out.append({"omega_rad_s": float(self.frf.omega[i]),
                        "speed_m_s": float(self.frf.speed[i]),
                        "amplitude": float(abs(X[i])), "phase_rad": float(np.angle(X[i]))})
        return out


def run_study(exp, method: str = "modal") -> ModalStudy:
    """Modal analysis and frequency response of a validated experiment.

    Raises
    ------
    ConfigError
        The experiment has no ``frequency_response`` section, no sine road, or a vehicle
        without DOFs.
    """
    src = exp.source or "<experiment>"
    if exp.frequency_response is None:
        raise ConfigError("required for 'vbfmu modal': give an 'omega' or 'speed' grid",
                          src, "frequency_response")
    if exp.road is None or exp.road.profile != "sine":
        got = "none" if exp.road is None else repr(exp.road.profile)
        raise ConfigError(f"'vbfmu modal' needs a sine road (profile: sine, y0, Lr or "
                          f"wavelength), got {got}", src, "road")
    vehicle = exp.vehicle.build()
    if vehicle.nv == 0:
        raise ConfigError(f"vehicle type {exp.vehicle.type!r} has no DOFs: nothing to "
                          "analyse", src, "vehicle.type")
    fr = exp.frequency_response
    Lr = float(exp.road.length_scale())
    y0 = float(exp.road.y0)
    M, C, K = vehicle.rigid_ground_matrices()
    analysis = modal_analysis(M, C, K)
    if fr.omega is not None:
        grid, values = "omega", fr.omega.values()
        frf = sine_road_response(vehicle, y0, Lr, omega=values, method=method)
    else:
        grid, values = "speed", fr.speed.values()
        frf = sine_road_response(vehicle, y0, Lr, speed=values, method=method)
    return ModalStudy(exp.name, src, vehicle, y0, Lr, grid, fr.axes, analysis, frf)


def summary(study: ModalStudy) -> dict:
    """JSON-ready summary (SI units; modes as one list per mode, in the listed order)."""
    a = study.analysis
    und, dmp = a.undamped, a.damped
    offM, offK = und.max_offdiagonal()
    shapes = dmp.mode_shapes.T
    return {
        "experiment": study.name,
        "source": study.source,
        "vehicle": study.vehicle.name,
        "dofs": list(study.vehicle.dofs),
        "M": a.M, "C": a.C, "K": a.K,
        "proportionally_damped": bool(a.proportional),
        "proportional_damping_test": {
            "relative_residual": a.proportional_residual,
            "rtol": a.proportional_rtol,
            "definition": "||C M^-1 K - K M^-1 C||_F / max(||C M^-1 K||_F, ||K M^-1 C||_F)",
        },
        "undamped": {
            "omega_rad_s": und.omega,
            "frequency_hz": und.frequency_hz,
            "modes_unit": und.modes_unit.T,
            "modes_mass_normalized": und.modes_mass.T,
            "orthogonality_M": und.orthogonality_M,
            "orthogonality_K": und.orthogonality_K,
            "max_offdiagonal_relative_M": offM,
            "max_offdiagonal_relative_K": offK,
        },
        "damped": {
            "eigenvalues_re": dmp.eigenvalues.real,
            "eigenvalues_im": dmp.eigenvalues.imag,
            "natural_frequency_rad_s": dmp.natural_frequency,
            "damping_ratio": dmp.damping_ratio,
            "mode_shapes_re": shapes.real,
            "mode_shapes_im": shapes.imag,
        },
        "frequency_response": {
            "road": {"y0_m": study.y0, "Lr_m": study.Lr},
            "grid": study.grid,
            "n": int(study.frf.omega.size),
            "omega_range_rad_s": [float(study.frf.omega.min()), float(study.frf.omega.max())],
            "speed_range_m_s": [float(study.frf.speed.min()), float(study.frf.speed.max())],
            "peaks": {d: study.resonance_peaks(d) for d in study.response_order},
        },
    }


def frf_table(study: ModalStudy) -> tuple[list[str], np.ndarray]:
    """Header and data of ``frf.csv``: omega, speed, then amplitude and phase per DOF."""
    head = ["omega_rad_s", "speed_m_s"]
    cols = [study.frf.omega, study.frf.speed]
    for d in study.response_order:
        X = study.frf[d]
        head += [f"{d}_amplitude", f"{d}_phase_rad"]
        cols += [np.abs(X), np.angle(X)]
    return head, np.column_stack(cols)


def write_outputs(study: ModalStudy, out_dir, plots: bool = True) -> list[Path]:
    """Write ``summary.json``, ``frf.csv`` and (unless ``plots`` is False) the PNG plots
    into ``out_dir``; return the paths written."""
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    head, data = frf_table(study)
    csv = d / "frf.csv"
    with atomic_write(csv) as fh:
        np.savetxt(fh, data, delimiter=",", header=",".join(head), comments="", fmt="%.12e")
    paths = [write_json(d / "summary.json", summary(study)), csv]
    if plots:
        from ..plots.frf import write_plots

        paths += write_plots(study, d)
    return paths


def text_report(study: ModalStudy) -> str:
    """Short human-readable report: damping test, modes, damping ratios, resonances."""
    a = study.analysis
    dofs = list(study.vehicle.dofs)
    w = max(8, *(len(s) for s in dofs))
    lines = [f"{study.name}: {study.vehicle.name}, DOFs {', '.join(dofs)} "
             f"(source {study.source})"]
    verdict = "yes" if a.proportional else "no"
    lines.append(f"proportionally damped: {verdict} (relative residual of C M^-1 K = "
                 f"K M^-1 C: {a.proportional_residual:.3g}, tolerance {a.proportional_rtol:g})")
    und = a.undamped
    lines.append("")
    lines.append("undamped modes (unit-norm shapes)")
    lines.append(f"  {'mode':>4} {'omega [rad/s]':>14} {'f [Hz]':>8}  "
                 + " ".join(f"{s:>{w}}" for s in dofs))
    for i in range(und.omega.size):
        lines.append(f"  {i + 1:>4} {und.omega[i]:>14.4f} {und.frequency_hz[i]:>8.4f}  "
                     + " ".join(f"{v:>{w}.4f}" for v in und.modes_unit[:, i]))
    offM, offK = und.max_offdiagonal()
    lines.append(f"  orthogonality: max |v_i^T M v_j| / max diag = {offM:.1e}, "
                 f"max |v_i^T K v_j| / max diag = {offK:.1e} (i != j)")
    dmp = a.damped
    lines.append("")
    lines.append("damped modes (eigenvalues of the state matrix; conjugates omitted)")
    lines.append(f"  {'mode':>4} {'Re [1/s]':>11} {'Im [rad/s]':>11} {'omega_n [rad/s]':>16} "
                 f"{'zeta [-]':>9}")
    keep = [i for i, lam in enumerate(dmp.eigenvalues) if lam.imag >= 0]
    for r, i in enumerate(keep):
        lam = dmp.eigenvalues[i]
        lines.append(f"  {r + 1:>4} {lam.real:>11.4f} {lam.imag:>11.4f} "
                     f"{dmp.natural_frequency[i]:>16.4f} {dmp.damping_ratio[i]:>9.4f}")
    frf = study.frf
    lines.append("")
    lines.append(f"frequency response to r(x) = {study.y0:g} sin(x / {study.Lr:g}) m: "
                 f"{frf.omega.size} points on the {study.grid} grid, omega "
                 f"{frf.omega.min():.4g}..{frf.omega.max():.4g} rad/s, speed "
                 f"{frf.speed.min():.4g}..{frf.speed.max():.4g} m/s")
    lines.append(f"  {'dof':>{w}} {'peak omega [rad/s]':>19} {'speed [m/s]':>12} "
                 f"{'amplitude':>11} {'phase [rad]':>12}")
    for d in study.response_order:
        for pk in study.resonance_peaks(d):
            lines.append(f"  {d:>{w}} {pk['omega_rad_s']:>19.4f} {pk['speed_m_s']:>12.2f} "
                         f"{pk['amplitude']:>11.4g} {pk['phase_rad']:>12.4f}")
    return "\n".join(lines) + "\n"
