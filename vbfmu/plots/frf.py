"""Frequency-response plots like the seed's Figures 2 (amplitude) and 3 (phase).

Amplitude and phase against the circular frequency omega, the vehicle speed
``v = omega Lr`` on the top axis; the damped natural frequencies of the underdamped
modes are drawn as dotted vertical lines and the amplitude peaks on the grid are marked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._pyplot import pyplot

LABELS = {"x1": "front wheel x1", "x2": "rear wheel x2", "xb": "body heave xb",
          "theta_b": "body pitch theta_b", "xe": "engine xe"}




def _decorate(ax, study, axes: str, show_labels: bool):
    if axes == "log":
        ax.set_xscale("log")
    lo, hi = study.frf.omega.min(), study.frf.omega.max()
    scale = np.log if axes == "log" else (lambda x: x)
    d = study.analysis.damped
    for r, i in enumerate(d.oscillatory()):
        wn = d.natural_frequency[i]
        if lo <= wn <= hi:
            ax.axvline(wn, color="0.5", ls=":", lw=0.8)
            if show_labels:  # inside the axes, staggered, right-aligned near the right edge
                right = (scale(wn) - scale(lo)) > 0.8 * (scale(hi) - scale(lo))
                ax.annotate(f"{wn:.1f}", (wn, 0.97 - 0.09 * (r % 3)),
                            xycoords=("data", "axes fraction"),
                            xytext=(-2 if right else 2, 0), textcoords="offset points",
                            ha="right" if right else "left", va="top", fontsize=7,
                            color="0.35")
    ax.grid(True, which="both", alpha=0.3)


def _speed_axis(ax, Lr: float):
    top = ax.secondary_xaxis("top", functions=(lambda w: w * Lr, lambda v: v / Lr))
    top.set_xlabel("speed v = omega Lr [m/s]")
    return top


def _frf_figure(study, dofs, axes, panel, title):
    """One panel per DOF over omega: ``panel(ax, dof)`` draws it, the rest is shared
    (resonances, grid, speed axis on top, labels)."""
    plt = pyplot()
    fig, axs = plt.subplots(len(dofs), 1, sharex=True, figsize=(7.5, 1.9 + 1.9 * len(dofs)),
                            squeeze=False, layout="constrained")
    for k, (ax, dof) in enumerate(zip(axs[:, 0], dofs, strict=True)):
        panel(ax, dof)
        _decorate(ax, study, axes, show_labels=(k == 0))
        if k == 0:
            _speed_axis(ax, study.Lr)
    axs[-1, 0].set_xlabel("circular frequency omega = v / Lr [rad/s]  "
                          "(dotted: damped natural frequencies)")
    fig.suptitle(title, fontsize=10)
    return fig


def amplitude_figure(study, dofs, axes: str = "linear"):
    """Figure with one amplitude panel per DOF in ``dofs`` (resonances marked)."""
    w = study.frf.omega

    def panel(ax, dof):
        A = np.abs(study.frf[dof])
        ax.plot(w, A, lw=1.3, color="C0")
        pk = study.frf.peaks(dof)
        ax.plot(w[pk], A[pk], "o", ms=4, color="C3", label="peak on the grid")
        for n, i in enumerate(pk):
            ax.annotate(f"{w[i]:.1f} rad/s", (w[i], A[i]), xytext=(4, 4 - 12 * (n % 2)),
                        textcoords="offset points", fontsize=7, color="C3")
        if axes == "log":
            ax.set_yscale("log")
        unit = study.vehicle.dof_units.get(dof, "m")
        ax.set_ylabel(f"{LABELS.get(dof, dof)}\namplitude [{unit}]", fontsize=8)

    return _frf_figure(study, dofs, axes, panel,
                       f"{study.name}: amplitude response, road y0 = {study.y0:g} m, "
                       f"Lr = {study.Lr:g} m")


def phase_figure(study, dofs, axes: str = "linear"):
    """Figure with one phase panel per DOF (``x = A sin(omega t + phi)``, unwrapped)."""
    w = study.frf.omega

    def panel(ax, dof):
        ax.plot(w, np.unwrap(np.angle(study.frf[dof])), lw=1.3, color="C1")
        ax.set_ylabel(f"{LABELS.get(dof, dof)}\nphase phi [rad]", fontsize=8)

    return _frf_figure(study, dofs, axes, panel,
                       f"{study.name}: phase response (x = A sin(omega t + phi), unwrapped)")


def write_plots(study, out_dir) -> list[Path]:
    """Write the PNGs: the first response DOF alone (the engine, seed Figures 2 and 3) and
    all DOFs together. Returns the paths."""
    plt = pyplot()
    d = Path(out_dir)
    order = study.response_order
    first = order[0]
    name = "engine" if first == "xe" else first
    jobs = [
        (f"{name}_amplitude.png", amplitude_figure(study, [first], study.axes)),
        (f"{name}_phase.png", phase_figure(study, [first], study.axes)),
        ("frf_amplitude.png", amplitude_figure(study, order, study.axes)),
        ("frf_phase.png", phase_figure(study, order, study.axes)),
    ]
    paths = []
    for fname, fig in jobs:
        p = d / fname
        tmp = d / f".{fname}.tmp.png"
        fig.savefig(tmp, dpi=120)
        plt.close(fig)
        tmp.replace(p)
        paths.append(p)
    return paths
