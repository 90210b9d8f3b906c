"""Figures of a crossing (seed Figures 5-8) and a GIF animation, from a result and its
scenario. Every function writes one file and returns its path; matplotlib runs headless
(Agg) and figures are closed after saving.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._pyplot import pyplot


def _bridge_q(result, scenario) -> np.ndarray:
    n = scenario.bridge.n
    return np.column_stack([result[f"bridge.q{i + 1}"] for i in range(n)])


def snapshot_times(result, k: int = 6) -> np.ndarray:
    """Output times nearest to ``t = t_0 + i dt``, i = 0..k, dt = (t_end - t_0) / k [s]."""
    t = result.time
    target = t[0] + (t[-1] - t[0]) * np.arange(k + 1) / k
    return t[np.clip(np.searchsorted(t, target - 1e-12), 0, t.size - 1)]


def plot_deflection_snapshots(result, scenario, path, k: int = 6, nx: int = 401) -> Path:
    """Bridge deflection w(x, t) at t = k dt, k = 0..6, across the run (seed Figs. 5, 8);
    the contacts on the span are marked."""
    plt = pyplot()
    L = scenario.bridge.params.L
    x = np.linspace(0.0, L, nx)
    phi = scenario.bridge.basis.phi(x)
    Q = _bridge_q(result, scenario)
    fig, ax = plt.subplots(figsize=(8, 4.2))
    colors = plt.cm.viridis(np.linspace(0, 0.9, k + 1))
    for i, ts in enumerate(snapshot_times(result, k)):
        j = int(np.searchsorted(result.time, ts))
        j = min(j, result.time.size - 1)
        ax.plot(x, 1e3 * (phi @ Q[j]), color=colors[i], label=f"t = {result.time[j]:.3g} s")
        for c in scenario.vehicle.contacts:
            xc = result[f"contact.{c.name}.x"][j]
            if 0.0 <= xc <= L:
                wc = scenario.bridge.basis.phi(xc) @ Q[j]
                ax.plot([xc], [1e3 * wc], "v", color=colors[i], ms=5)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("deflection w [mm]")
    ax.set_title(f"{scenario.name}: bridge deflection at t = k dt, k = 0..{k}")
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _mark_events(ax, scenario):
    if scenario.impulse is not None:
        ax.axvline(scenario.impulse.t, color="r", ls="--", lw=0.8, label="impulse")


def plot_vehicle_response(result, scenario, path) -> Path:
    """Displacements and velocities of every vehicle DOF vs time (seed Figs. 6, 7: front
    and rear of the car); translations [mm, m/s] and angles [mrad, rad/s] on their own
    axes; the impulse time is marked."""
    plt = pyplot()
    veh = scenario.vehicle
    labels = _dof_labels(scenario)
    lin = [d for d in veh.dofs if veh.dof_units.get(d, "m") != "rad"]
    ang = [d for d in veh.dofs if veh.dof_units.get(d, "m") == "rad"]
    groups = [(g, u) for g, u in ((lin, "m"), (ang, "rad")) if g]
    fig, axes = plt.subplots(2, len(groups), figsize=(8 if len(groups) == 1 else 12, 5.5),
                             sharex=True, squeeze=False)
    for col, (dofs, unit) in enumerate(groups):
        top, bottom = axes[0][col], axes[1][col]
        for d in dofs:
            top.plot(result.time, 1e3 * result[f"vehicle.{d}"], label=labels.get(d, d))
            bottom.plot(result.time, result[f"vehicle.{d}_dot"], label=labels.get(d, d))
        big = "mm" if unit == "m" else "mrad"
        top.set_ylabel(f"{'displacement' if unit == 'm' else 'angle'} [{big}]")
        bottom.set_ylabel(f"{'velocity' if unit == 'm' else 'angular velocity'} "
                          f"[{unit}/s]")
        bottom.set_xlabel("time [s]")
        for ax in (top, bottom):
            _mark_events(ax, scenario)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    title = "vehicle response" + (" with impulse" if scenario.impulse is not None else "")
    fig.suptitle(f"{scenario.name}: {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_contacts(result, scenario, path) -> Path:
    """Ground motion under each contact (bridge deflection plus road, and the mid-span
    deflection with a bridge) and the contact forces."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    if scenario.bridge is not None:
        axes[0].plot(result.time, 1e3 * result["bridge.w_mid"], "k", label="deflection w(L/2)")
    what = "ground" if scenario.bridge is None else "deck + road" \
        if scenario.road is not None else "deflection"
    for c in scenario.vehicle.contacts:
        axes[0].plot(result.time, 1e3 * result[f"contact.{c.name}.w"],
                     label=f"{what} under {c.name}")
        axes[1].plot(result.time, 1e-3 * result[f"contact.{c.name}.F"], label=c.name)
    axes[0].set_ylabel("ground displacement [mm]" if scenario.bridge is None
                       else "displacement [mm]")
    axes[1].set_ylabel("contact force F [kN]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        _mark_events(ax, scenario)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    head = "road under the contacts" if scenario.bridge is None else "deflection"
    axes[0].set_title(f"{scenario.name}: {head} and contact forces")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_channels(result, channels=None):
    """One matplotlib Figure of ``channels`` against time, one axis each (default: the
    vehicle DOFs and ``bridge.w_mid``); for a quick look (``SimulationResult.plot()``)."""
    from .units import channel_label

    plt = pyplot()
    if channels is None:
        channels = [k for k in result.channels
                    if k.startswith("vehicle.") and not k.endswith("_dot")]
        channels += [k for k in ("bridge.w_mid",) if k in result.channels]
    missing = [c for c in channels if c not in result.channels]
    if missing:
        raise KeyError(f"no channel {missing[0]!r}; channels: {', '.join(result.channels)}")
    sc = getattr(result, "scenario", None)
    units = sc.vehicle.dof_units if sc is not None else None
    n = max(1, len(channels))
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.8), sharex=True, squeeze=False)
    for ax, k in zip(axes[:, 0], channels, strict=False):
        ax.plot(result.time, result[k], lw=1.0)
        ax.set_ylabel(channel_label(k, units), fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{result.solver}: {result.status}", fontsize=9)
    fig.tight_layout()
    return fig


def animate_crossing(result, scenario, path, frames: int = 60, nx: int = 201,
                     fps: int = 12) -> Path:
    """GIF of the crossing: deck deflection (exaggerated, in mm) and the contacts moving
    along it, ``frames`` frames evenly over the run."""
    plt = pyplot()
    L = scenario.bridge.params.L
    x = np.linspace(0.0, L, nx)
    phi = scenario.bridge.basis.phi(x)
    Q = _bridge_q(result, scenario)
    idx = np.unique(np.linspace(0, result.time.size - 1, frames).round().astype(int))
    W = 1e3 * (Q[idx] @ phi.T)
    names = [c.name for c in scenario.vehicle.contacts]
    XC = np.column_stack([result[f"contact.{n}.x"][idx] for n in names])
    WC = np.column_stack([1e3 * result[f"contact.{n}.w"][idx] for n in names])
    lim = max(float(np.abs(W).max()), float(np.abs(WC).max()), 1e-9) * 1.2
    fig, ax = plt.subplots(figsize=(6, 2.6), dpi=80)
    (deck,) = ax.plot([], [], "k-", lw=1.5)
    (wheels,) = ax.plot([], [], "o", color="tab:red", ms=6)
    (body,) = ax.plot([], [], "-", color="tab:red", lw=3, alpha=0.6)
    label = ax.text(0.01, 0.92, "", transform=ax.transAxes, fontsize=8)
    ax.set_xlim(min(0.0, XC.min()) - 0.02 * L, max(L, XC.max()) + 0.02 * L)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("w [mm]")
    ax.set_title(scenario.name, fontsize=9)
    fig.tight_layout()

    from PIL import Image

    moving = (deck, wheels, body, label)
    for a in moving:
        a.set_animated(True)
    canvas = fig.canvas
    canvas.draw()  # the static background once, then blit the moving artists per frame
    background = canvas.copy_from_bbox(fig.bbox)
    images: list = []
    palette = None
    for i in range(len(idx)):
        deck.set_data(x, W[i])
        wheels.set_data(XC[i], WC[i])
        body.set_data(XC[i], WC[i] + 0.15 * lim)
        label.set_text(f"t = {result.time[idx[i]]:.2f} s")
        canvas.restore_region(background)
        for a in moving:
            ax.draw_artist(a)
        frame = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        if palette is None:  # every frame has the same few colours: one palette for all
            palette = frame.quantize(colors=64)
            images.append(palette)
        else:  # (a median cut per frame was 17x slower)
            images.append(frame.quantize(palette=palette, dither=Image.Dither.NONE))
    plt.close(fig)
    images[0].save(str(path), save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, optimize=False)
    return Path(path)


def _dof_labels(scenario) -> dict:
    if scenario.vehicle.name == "rigid_2dof":
        return {"y1": "y1 (rear)", "y2": "y2 (front)"}
    return {}


def plot_run(result, scenario, out_dir, gif: bool = True) -> list[Path]:
    """All figures of a run into ``out_dir``; returns the paths written.

    * ``deflection.png`` — bridge deflection at t = k dt, k = 0..6 (with a bridge);
    * ``vehicle.png`` — vehicle DOFs and rates vs time (with vehicle DOFs);
    * ``contacts.png`` — mid-span and under-contact deflection, contact forces;
    * ``crossing.gif`` — animation of the crossing (with a bridge, ``gif=True``).
    """
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    paths = []
    if result.time.size < 2:
        return paths
    if scenario.bridge is not None:
        paths.append(plot_deflection_snapshots(result, scenario, d / "deflection.png"))
    if scenario.vehicle.nv:
        paths.append(plot_vehicle_response(result, scenario, d / "vehicle.png"))
    if scenario.vehicle.nc:
        paths.append(plot_contacts(result, scenario, d / "contacts.png"))
    if gif and scenario.bridge is not None:
        paths.append(animate_crossing(result, scenario, d / "crossing.gif"))
    return paths
