"""Log-log plot of the co-simulation error against the communication step."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._pyplot import pyplot


def plot_convergence(steps, table, path, title="") -> Path:
    """Error against h per algorithm and order, with reference slopes p + 1.

    ``table`` is :meth:`vbfmu.analysis.convergence.ConvergenceStudy.table`.
    """
    plt = pyplot()
    h = np.asarray(steps, float)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    styles = {"gauss-seidel": "o-", "jacobi": "s--", "iterative": "^-."}
    for i, ((alg, p), (errs, order, _)) in enumerate(table.items()):
        e = np.asarray(errs, float)
        ax.loglog(h, e, styles.get(alg, "o-"), color=f"C{p}", alpha=1.0 - 0.2 * (i % 3),
                  label=f"{alg}, order {p} (slope {order:.2f})")
        ok = np.isfinite(e)
        if ok.any():
            j = int(np.flatnonzero(ok)[-1])
            ax.loglog(h, e[j] * (h / h[j]) ** (p + 1), ":", color=f"C{p}", lw=0.8)
    ax.set_xlabel("communication step h [s]")
    ax.set_ylabel("max |error| / peak [-]")
    ax.set_title(f"{title}: convergence (dotted: slope p + 1)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
