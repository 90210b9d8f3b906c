"""Figures of a study: responses against the x axis with the mean and the 5-95 % band
over every other axis (the roughness realisations, ...), critical speeds marked; and for
a two-axis product a heat map of the mean DAF. Headless (Agg); figures are closed after
saving.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

_LABELS = {
    "DAF_w_mid": "DAF mid-span deflection",
    "DAF_w_contact": "DAF deflection under the contacts",
}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(col: str) -> str:
    if col in _LABELS:
        return _LABELS[col]
    for pre, words in (("DAF_F_", "DAF contact force "), ("Fmin_ratio_", "min F / P "),
                       ("acc_peak_", "peak acceleration "), ("comfort_", "comfort ")):
        if col.startswith(pre):
            return words + col[len(pre):]
    return col


def _panels(cols: list[str]) -> list[tuple[str, list[str]]]:
    """Columns grouped into panels: deflection DAFs, contact-force DAFs, force minima,
    comfort (a_w_rms), peak accelerations."""
    groups = [
        ("dynamic amplification factor [-]", [c for c in ("DAF_w_mid", "DAF_w_contact")
                                              if c in cols]),
        ("contact force DAF [-]", [c for c in cols if c.startswith("DAF_F_")]),
        ("min contact force / static load [-]",
         [c for c in cols if c.startswith("Fmin_ratio_")]),
        ("ISO 2631 weighted RMS a_w [m/s$^2$]", [c for c in cols if c == "comfort_a_w_rms"]),
        ("peak vehicle acceleration", [c for c in cols if c.startswith("acc_peak_")]),
    ]
    return [(label, cs) for label, cs in groups if cs]


def plot_vs_x(spec, summary: dict, path) -> Path:
    """Responses against the x axis (``summary["x_axis"]``): mean line and 5-95 % band of
    each response over the other axes; critical speeds ``v_cr,k = 2 f_k L / k`` marked
    when x is the speed, alpha on the top axis. Writes ``path`` (PNG) and returns it."""
    plt = _plt()
    stats = summary["statistics"]
    x = summary["x_axis"]
    xs = [s[x] for s in stats]
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs)
    xv = np.asarray(xs, dtype=float) if numeric else np.arange(len(xs), dtype=float)
    cols = [c for c in (stats[0] if stats else {}) if c not in (x, "n_runs", "n_success")]
    panels = _panels(cols) or [("response", cols)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(10.5, 3.2 * len(panels) + 0.6),
                             sharex=True, squeeze=False)
    many = max((s["n_success"] for s in stats), default=0) > 1
    for ax, (ylabel, cs) in zip(axes[:, 0], panels, strict=True):
        for c in cs:
            get = lambda key, c=c: np.array([np.nan if s.get(c) is None else s[c][key]
                                             for s in stats], dtype=float)
            line, = ax.plot(xv, get("mean"), marker="o" if xv.size <= 40 else None, ms=3,
                            label=_label(c) + (" (mean)" if many else ""))
            if many:
                ax.fill_between(xv, get("p5"), get("p95"), color=line.get_color(),
                                alpha=0.2, lw=0, label="5-95 %")
        if ylabel.startswith(("dynamic", "contact force DAF")):
            ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        if ylabel.startswith("min contact"):
            ax.axhline(0.0, color="red", lw=0.8, ls=":")
        ax.set_ylabel(ylabel, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    br = summary.get("bridge", {})
    if x == "vehicle.speed" and xv.size:
        lo, hi = float(xv.min()), float(xv.max())
        for a in axes[:, 0]:
            for cs in br.get("critical_speeds", []):
                if lo <= cs["v_m_s"] <= hi:
                    a.axvline(cs["v_m_s"], color="0.35", lw=0.9, ls="--")
                    a.text(cs["v_m_s"], 0.02, f"$v_{{cr,{cs['k']}}}$ ", rotation=90,
                           va="bottom", ha="right", fontsize=8, color="0.3",
                           transform=a.get_xaxis_transform())
        r = 1.0 / (2.0 * br["f1_Hz"] * br["L_m"])
        sec = axes[0, 0].secondary_xaxis("top", functions=(lambda v: v * r, lambda a: a / r))
        sec.set_xlabel(r"speed parameter $\alpha = v / (2 f_1 L)$", fontsize=9)
        axes[-1, 0].set_xlabel("vehicle speed v [m/s]")
    else:
        axes[-1, 0].set_xlabel(x)
        if not numeric:
            axes[-1, 0].set_xticks(xv, [str(v) for v in xs])
    others = [p for p in spec.paths if p != x]
    n = summary["n_runs"]
    over = f", band over {', '.join(others)}" if others and many else ""
    fig.suptitle(f"{spec.name}: {n} runs ({summary['n_failed']} failed){over}; "
                 f"{br.get('support', '')}, {br.get('basis', '')} n = {br.get('n_modes', '')}",
                 fontsize=9, y=0.998)
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_heatmap(spec, rows: list[dict], path, cols: list[str], x: str,
                 col: str | None = None) -> Path | None:
    """Mean of ``col`` (default: the first DAF column of ``cols``, the response columns
    with statistics) over a two-axis product grid, the axis ``x`` horizontal. Returns None
    when there is no such column."""
    col = col or next((c for c in cols if c.startswith("DAF_")), cols[0] if cols else None)
    if col is None:
        return None
    plt = _plt()
    y = next(p for p in spec.paths if p != x)
    xs = dict(spec.axes)[x]
    ys = dict(spec.axes)[y]
    grid = np.full((len(ys), len(xs)), np.nan)
    ix = {v: i for i, v in enumerate(xs)}
    iy = {v: i for i, v in enumerate(ys)}
    for r in rows:
        v = r.get(col)
        if r.get("status") == "success" and v is not None:
            grid[iy[r[y]], ix[r[x]]] = v
    fig, ax = plt.subplots(figsize=(9.0, 5.5))
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis",
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, label=_label(col))

    def ticks(values, n=10):
        step = max(1, len(values) // n)
        idx = list(range(0, len(values), step))
        return idx, [f"{values[i]:.4g}" if isinstance(values[i], float) else str(values[i])
                     for i in idx]

    ax.set_xticks(*ticks(xs))
    ax.set_yticks(*ticks(ys))
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    failed = np.argwhere(np.isnan(grid))
    if failed.size:
        ax.plot(failed[:, 1], failed[:, 0], "rx", ms=5, label="failed")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{spec.name}: {_label(col)}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
