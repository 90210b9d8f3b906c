"""Figure of a speed sweep: dynamic amplification factors and peak vehicle accelerations
against speed, with the speed parameter alpha on a second axis and the critical speeds
``v_cr,k = 2 f_k L / k`` marked (see :mod:`vbfmu.analysis.sweep`). Headless (Agg); the
figure is closed after saving.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._pyplot import pyplot

_LABELS = {
    "DAF_w_mid": "mid-span deflection",
    "DAF_w_contact": "deflection under the contacts",
}


def plot_daf_vs_speed(sweep, path) -> Path:
    """DAF vs speed (top) and peak vehicle accelerations vs speed (bottom, when the
    vehicle has DOFs); writes ``path`` (PNG) and returns it.

    Parameters
    ----------
    sweep : vbfmu.analysis.sweep.SweepResult
    path : str or Path
    """
    plt = pyplot()
    v = sweep.column("speed_m_s")
    alpha = sweep.column("alpha")
    cols = sweep.columns
    daf_cols = [c for c in cols if c.startswith("DAF_")]
    acc_cols = [c for c in cols if c.startswith("acc_peak_")]
    nrow = 2 if acc_cols else 1
    fig, axes = plt.subplots(nrow, 1, figsize=(10.5, 4.2 * nrow), sharex=True, squeeze=False)
    ax = axes[0, 0]
    few = v.size <= 40
    # curves that coincide (the front and rear force of a symmetric car) stay visible:
    # each its own line style and hollow marker, the later ones drawn thinner on top
    styles = ("-", "--", "-.", ":")
    annotated: set = set()
    markers = ("o", "s", "^", "v", "D")
    for n, c in enumerate(daf_cols):
        label = _LABELS.get(c, f"contact force {c[len('DAF_F_'):]}" if c.startswith("DAF_F_")
                            else c)
        y = sweep.column(c)
        ax.plot(v, y, ls=styles[n % len(styles)], lw=max(0.8, 2.0 - 0.4 * n),
                marker=markers[n % len(markers)] if few else None, ms=5 - 0.6 * (n % 4),
                mfc="none", label=label)
        if np.any(np.isfinite(y)) and np.nanmax(y) - np.nanmin(y) > 1e-6:
            i = int(np.nanargmax(y))
            label = f"{y[i]:.3f}"
            if (v[i], label) not in annotated:  # coinciding curves: their peak once
                annotated.add((v[i], label))
                ax.annotate(label, (v[i], y[i]), textcoords="offset points",
                            xytext=(4, 4), fontsize=8)
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    bad = [i for i, r in enumerate(sweep.rows) if r.get("status") != "success"]
    for i in bad:
        ax.axvline(v[i], color="red", lw=0.8, alpha=0.5)
    if bad:
        ax.plot([], [], color="red", lw=0.8, alpha=0.5, label="run not successful")
    ax.set_ylabel("dynamic amplification factor [-]")
    title = sweep.info.get("experiment") or "speed sweep"
    br = sweep.info.get("bridge", {})
    ax.set_title(f"{title}: DAF vs speed ({br.get('support', '')}, "
                 f"{br.get('basis', '')} n = {br.get('n_modes', '')})", fontsize=10)
    vmin, vmax = float(np.nanmin(v)), float(np.nanmax(v))
    pad = 0.02 * (vmax - vmin if vmax > vmin else max(vmax, 1.0))
    lo, hi = vmin - pad, vmax + pad
    for a in axes[:, 0]:
        for cs in sweep.info.get("critical_speeds", []):
            if lo <= cs["v_m_s"] <= hi:
                a.axvline(cs["v_m_s"], color="0.35", lw=0.9, ls="--")
                if a is ax:
                    a.text(cs["v_m_s"], 0.02, f"$v_{{cr,{cs['k']}}}$ ", rotation=90,
                           va="bottom", ha="right", fontsize=8, color="0.3",
                           transform=a.get_xaxis_transform())
    ax.plot([], [], color="0.35", lw=0.9, ls="--", label="$v_{cr,k} = 2 f_k L / k$")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_xlim(lo, hi)
    # speed parameter on a second axis: alpha is proportional to v
    ok = np.isfinite(alpha) & (v > 0)
    if np.any(ok):
        r = float(np.mean(alpha[ok] / v[ok]))
        sec = ax.secondary_xaxis("top", functions=(lambda x: x * r, lambda a: a / r))
        sec.set_xlabel(r"speed parameter $\alpha = v / (2 f_1 L)$")
    if acc_cols:
        ax2 = axes[1, 0]
        for c in acc_cols:
            dof = c[len("acc_peak_"):]
            unit = "rad/s$^2$" if sweep.info.get("dof_units", {}).get(dof) == "rad" \
                else "m/s$^2$"
            ax2.plot(v, sweep.column(c), marker="o" if few else None, ms=3.5,
                     label=f"{dof}'' [{unit}]")
        ax2.set_ylabel("peak vehicle acceleration")
        ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel("vehicle speed v [m/s]")
    for a in axes[:, 0]:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
