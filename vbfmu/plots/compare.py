"""Overlay of a co-simulation on the monolithic reference, with the error against time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._pyplot import pyplot
from .units import channel_label


def plot_overlay(cos, ref, names, path, tol=None, title: str = "",
                 dof_units: dict | None = None) -> Path:
    """Co-simulation over monolithic per channel (left) and the error / peak (right).

    Parameters
    ----------
    cos, ref : vbfmu.results.SimulationResult
    names : list of str
        Channels to draw, one row each.
    path : path-like
        PNG file.
    tol : dict, optional
        Channel -> tolerance (error / peak), drawn as a dotted line.
    title : str
        Figure title (experiment and settings).
    dof_units : dict, optional
        The vehicle's DOF units (angles in rad) for the axis labels.
    """
    plt = pyplot()
    tol = tol or {}
    n = max(1, len(names))
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.4 * n + 0.6), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 2]})
    for ax, k in zip(axes, names, strict=False):
        r = np.interp(cos.time, ref.time, ref[k])
        ax[0].plot(ref.time, ref[k], "k-", lw=1.6, label="monolithic")
        ax[0].plot(cos.time, cos[k], "C1--", lw=1.0, label="co-simulation")
        ax[0].set_ylabel(channel_label(k, dof_units))
        peak = float(np.max(np.abs(ref[k]))) or 1.0
        e = np.abs(cos[k] - r) / peak
        pos = e[e > 0]
        floor = max(1e-16, float(np.percentile(pos, 2)) / 10) if pos.size else 1e-16
        ax[1].semilogy(cos.time, np.maximum(e, floor), "C3-", lw=0.8)
        ax[1].set_ylim(bottom=floor)
        if k in tol:
            ax[1].axhline(tol[k], color="k", ls=":", lw=1, label="tolerance")
            ax[1].set_ylim(top=max(ax[1].get_ylim()[1], 3 * tol[k]))
            ax[1].legend(loc="lower right", fontsize=8)
        ax[1].set_ylabel(f"|error| / peak of {k} [-]")
    axes[0][0].legend(loc="upper right", fontsize=8)
    axes[-1][0].set_xlabel("time [s]")
    axes[-1][1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
