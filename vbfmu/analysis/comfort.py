"""Ride comfort: ISO 2631-1 frequency weighting Wk, weighted RMS, and acceleration PSDs.

The vertical whole-body weighting Wk of ISO 2631-1 is the product of four analogue
filters (parameters as tabulated in ISO 2631-1 / ISO 8041 for Wk)::

    band limiting   H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)          f1 = 0.4 Hz,  Q1 = 1/sqrt2
                    H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)          f2 = 100 Hz,  Q2 = 1/sqrt2
    a-v transition  H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)
                                                                   f3 = f4 = 12.5 Hz, Q4 = 0.63
    upward step     H_s = (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)
                                                                   f5 = 2.37 Hz, Q5 = 0.91,
                                                                   f6 = 3.35 Hz, Q6 = 0.91

with ``w_i = 2 pi f_i`` and gain K = 1. It is applied here in the frequency domain (exact
at every FFT bin of the record): the weighted signal is ``irfft(W(f) rfft(a))`` and the
weighted RMS is its RMS, ``a_w = sqrt(mean(a_w(t)^2))``. A second route, from a PSD,
``a_w = sqrt(int |W(f)|^2 G_a(f) df)``, is :func:`weighted_rms_from_psd`.
"""

from __future__ import annotations

import numpy as np

#: ISO 2631-1 Wk filter parameters [Hz] and quality factors [-]
WK_PARAMETERS = {
    "f1": 0.4, "Q1": 1.0 / np.sqrt(2.0),
    "f2": 100.0, "Q2": 1.0 / np.sqrt(2.0),
    "f3": 12.5, "f4": 12.5, "Q4": 0.63,
    "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91,
    "K": 1.0,
}

def wk_response(f, band_limiting: bool = True) -> np.ndarray:
    """Complex frequency response of the ISO 2631-1 Wk weighting at ``f`` [Hz].

    Parameters
    ----------
    f : array_like
        Frequencies [Hz], >= 0 (W(0) = 0 with band limiting).
    band_limiting : bool
        Include the 0.4 Hz high-pass and 100 Hz low-pass (the standard's weighting does).
    """
    p = WK_PARAMETERS
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    Ht = (1 + s / w3) / (1 + s / (p["Q4"] * w4) + s**2 / w4**2)
    Hs = (s**2 + w5 * s / p["Q5"] + w5**2) / (s**2 + w6 * s / p["Q6"] + w6**2)
    H = p["K"] * Ht * Hs
    if band_limiting:
        Hh = s**2 / (s**2 + w1 * s / p["Q1"] + w1**2)
        Hl = w2**2 / (s**2 + w2 * s / p["Q2"] + w2**2)
        H = H * Hh * Hl
    return H


def wk(f) -> np.ndarray:
    """Magnitude ``|Wk(f)|`` [-] of the ISO 2631-1 vertical weighting at ``f`` [Hz]."""
    return np.abs(wk_response(f))


def weight_signal(a, fs: float) -> np.ndarray:
    """Wk-weighted acceleration [m/s^2] of the uniformly sampled signal ``a``.

    Frequency-domain weighting of the whole record: mean removed (W(0) = 0), FFT,
    multiplied by ``Wk(f)`` at every bin, inverse FFT. The record is treated as periodic,
    so a signal with integer periods in the record is weighted exactly.

    Parameters
    ----------
    a : array_like, shape (n,)
        Acceleration samples [m/s^2].
    fs : float
        Sampling rate [Hz].
    """
    a = np.asarray(a, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise ValueError("weight_signal needs a 1-D signal of at least 2 samples")
    if not fs > 0:
        raise ValueError(f"sampling rate fs must be > 0, got {fs}")
    n = a.size
    A = np.fft.rfft(a - a.mean())
    f = np.fft.rfftfreq(n, 1.0 / fs)
    return np.fft.irfft(A * wk_response(f), n)


def rms(a) -> float:
    """Root mean square of ``a``."""
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a * a)))


def weighted_rms(a, fs: float) -> float:
    """ISO 2631-1 Wk frequency-weighted RMS acceleration a_w [m/s^2] of ``a``."""
    return rms(weight_signal(a, fs))


def welch_psd(a, fs: float, segment: float | None = None):
    """One-sided PSD of ``a`` by Welch's method (Hann window, 50 % overlap, mean removed).

    Parameters
    ----------
    a : array_like
        Samples (e.g. acceleration [m/s^2]).
    fs : float
        Sampling rate [Hz].
    segment : float, optional
        Segment length [s]; default: a quarter of the record (7 half-overlapping
        segments), but at least 256 samples (or the whole record if shorter).

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    G : ndarray
        PSD [unit^2/Hz], so that ``int G df`` is the variance.
    """
    a = np.asarray(a, dtype=float)
    n = a.size
    if segment is None:
        nper = max(min(256, n), n // 4)
    else:
        nper = int(round(segment * fs))
    nper = min(max(8, min(nper, n)), n)
    # what scipy.signal.welch(a, fs, "hann", nper, nper // 2, detrend="constant",
    # scaling="density") computes, in numpy (importing scipy.signal costs ~0.5 s, every
    # run writes this PSD)
    step = nper - nper // 2
    nseg = (n - nper) // step + 1
    seg = a[np.arange(nper)[None, :] + step * np.arange(nseg)[:, None]]
    seg = seg - seg.mean(axis=1, keepdims=True)
    win = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nper) / nper)   # periodic Hann
    X = np.fft.rfft(seg * win, axis=1)
    P = (X.real**2 + X.imag**2) / (fs * np.sum(win * win))
    P[:, 1:nper // 2 + (nper % 2)] *= 2.0        # one-sided: all but DC (and Nyquist)
    return np.fft.rfftfreq(nper, 1.0 / fs), P.mean(axis=0)


def weighted_rms_from_psd(f, G) -> float:
    """Wk-weighted RMS [m/s^2] from an acceleration PSD ``G`` [(m/s^2)^2/Hz] at ``f`` [Hz]:
    ``sqrt(int |Wk(f)|^2 G(f) df)`` (trapezoidal rule)."""
    f = np.asarray(f, dtype=float)
    y = wk(f) ** 2 * np.asarray(G, dtype=float)
    return float(np.sqrt(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(f))))


# ---------------------------------------------------------------------------------------
# vehicle results
# ---------------------------------------------------------------------------------------


def vehicle_accelerations(result, scenario) -> np.ndarray:
    """Accelerations of all vehicle DOFs [m/s^2 or rad/s^2], shape (nt, nv).

    From the equations of motion, ``u'' = M^-1 (S^T F_dyn - C u' - K u)`` with the dynamic
    tire forces ``F_dyn = F - preload - [gravity] weight`` taken from the result's
    ``contact.<name>.F`` channels (exact, no differentiation). If those channels are
    missing, the velocity channels ``vehicle.<dof>_dot`` are differentiated numerically.
    """
    veh = scenario.vehicle
    nv = veh.nv
    if nv == 0:
        return np.zeros((result.time.size, 0))
    names = [f"contact.{c.name}.F" for c in veh.contacts]
    if all(n in result.channels for n in names):
        u = np.column_stack([result[f"vehicle.{d}"] for d in veh.dofs])
        ud = np.column_stack([result[f"vehicle.{d}_dot"] for d in veh.dofs])
        F = np.column_stack([result[n] for n in names])
        F = F - veh.preloads()
        if scenario.gravity:
            F = F - veh.static_weights()
        rhs = F @ veh.contact_selector() - ud @ veh.C.T - u @ veh.K.T
        return np.linalg.solve(veh.M, rhs.T).T
    if np.any(result.event != 0):
        raise ValueError("differentiating velocities needs the grid samples alone: pass "
                         "result.on_grid()")
    ud = np.column_stack([result[f"vehicle.{d}_dot"] for d in veh.dofs])
    return np.gradient(ud, result.time, axis=0)


def body_dof(scenario, dof: str | None = None) -> str:
    """The DOF whose acceleration is reported: ``dof`` if given, else the vehicle's body
    DOF (its registry entry's ``body_dof``; the last DOF when the entry names none)."""
    veh = scenario.vehicle
    if dof is None:
        dof = veh.body_dof
    if dof not in veh.dofs:
        raise ValueError(f"no vehicle DOF {dof!r}; allowed: {list(veh.dofs)}")
    return dof


def comfort_summary(result, scenario, dof: str | None = None,
                    t_skip: float | None = None) -> dict:
    """Body acceleration statistics for a run summary (JSON-serializable).

    Parameters
    ----------
    result : SimulationResult
    scenario : Scenario
    dof : str, optional
        DOF to evaluate (default: the body DOF of the vehicle type).
    t_skip : float, optional
        Start-up time left out [s]; default: the first 10 % of the record (the vehicle
        starts at rest on a road that is not at zero).

    Returns
    -------
    dict
        ``{}`` for a vehicle without DOFs; else ``dof``, ``t_skip`` [s], ``fs`` [Hz],
        ``a_rms`` and ``a_w_rms`` (ISO 2631-1 Wk) [m/s^2], ``a_peak`` [m/s^2],
        ``crest_factor`` (weighted peak / weighted RMS), ``psd_peak_hz`` [Hz] and
        ``weighting_covered_hz`` (the Nyquist frequency, capped at 100 Hz).
    """
    veh = scenario.vehicle
    if veh.nv == 0 or result.time.size < 16:
        return {}
    dof = body_dof(scenario, dof)
    t, a = _body_signal(result, scenario, dof, t_skip)
    fs = 1.0 / float(np.mean(np.diff(t)))
    aw = weight_signal(a, fs)
    f, G = welch_psd(a, fs)
    a_w = rms(aw)
    return {
        "dof": dof,
        "t_skip": float(t[0] - result.time[0]),
        "fs": fs,
        "a_rms": rms(a - a.mean()),
        "a_w_rms": a_w,
        "a_peak": float(np.max(np.abs(a))),
        "crest_factor": float(np.max(np.abs(aw)) / a_w) if a_w > 0 else float("nan"),
        "psd_peak_hz": float(f[1:][np.argmax(G[1:])]) if f.size > 1 else float("nan"),
        "weighting_covered_hz": float(min(fs / 2.0, 100.0)),
    }


def _body_signal(result, scenario, dof, t_skip):
    result = result.on_grid()  # uniform samples (the event samples dropped)
    i = scenario.vehicle.dofs.index(dof)
    acc = vehicle_accelerations(result, scenario)[:, i]
    t = result.time
    if not result.success:  # a partial run: only the valid part
        n = int(np.count_nonzero(np.isfinite(acc)))
        t, acc = t[:n], acc[:n]
    if t_skip is None:
        t_skip = 0.1 * (t[-1] - t[0])
    keep = t >= t[0] + t_skip - 1e-12
    return t[keep], acc[keep]


def write_comfort_outputs(result, scenario, out_dir, dof: str | None = None,
                          t_skip: float | None = None, plot: bool = True) -> dict:
    """The run-summary hook: :func:`comfort_summary` plus files in ``out_dir``.

    Writes ``comfort_psd.csv`` (columns ``f`` [Hz], ``G`` and ``G_wk`` [(m/s^2)^2/Hz]: the
    body acceleration's Welch PSD, raw and Wk-weighted) and, with ``plot``,
    ``comfort_psd.png``. Returns the summary dict with the file names added under
    ``files`` (``{}`` for a vehicle without DOFs).
    """
    from pathlib import Path

    s = comfort_summary(result, scenario, dof, t_skip)
    if not s:
        return s
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    t, a = _body_signal(result, scenario, s["dof"], s["t_skip"])
    f, G = welch_psd(a, s["fs"])
    np.savetxt(d / "comfort_psd.csv", np.column_stack([f, G, wk(f) ** 2 * G]), delimiter=",",
               header="f,G,G_wk", comments="", fmt="%.10e")
    files = ["comfort_psd.csv"]
    if plot:
        plot_comfort_psd(result, scenario, d / "comfort_psd.png", s["dof"], s["t_skip"])
        files.append("comfort_psd.png")
    return {**s, "files": files}


def plot_comfort_psd(result, scenario, path, dof: str | None = None,
                     t_skip: float | None = None):
    """Write a log-log plot of the body acceleration PSD, raw and Wk-weighted, to ``path``.

    Returns the path written.
    """
    from ..plots._pyplot import pyplot

    plt = pyplot()
    dof = body_dof(scenario, dof)
    t, a = _body_signal(result, scenario, dof, t_skip)
    fs = 1.0 / float(np.mean(np.diff(t)))
    f, G = welch_psd(a, fs)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    m = f > 0
    ax.loglog(f[m], G[m], label=f"{dof}'' (unweighted)")
    ax.loglog(f[m], wk(f[m]) ** 2 * G[m], label="ISO 2631-1 Wk weighted")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("acceleration PSD [(m/s$^2$)$^2$/Hz]")
    ax.set_title(f"{scenario.name}: body acceleration, a_w = {weighted_rms(a, fs):.3g} m/s$^2$")
    ax.set_xlim(max(0.1, f[m][0]), fs / 2)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
