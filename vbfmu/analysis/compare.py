"""Co-simulation against the monolithic solver: per-channel errors and tolerances.

The library side of ``vbfmu compare`` and :func:`vbfmu.compare`: both solvers run the
same scenario, every common channel gets its peak, maximum absolute error, that error
relative to the channel's peak and the relative L2 error, and the tolerances of the
experiment's ``compare.tolerance`` (max abs error relative to the peak; keys are channel
names or shell patterns such as ``vehicle.*``) decide pass or fail.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field

from ..errors import ConfigError


def resolve_tolerances(tolerance: dict, channels, source=None) -> dict[str, float]:
    """Channel -> tolerance from exact names and shell patterns.

    A channel takes the tolerance of its exact name, else of the longest pattern that
    matches it.

    Raises
    ------
    ConfigError
        A key that matches no channel (a typo would otherwise pass silently).
    """
    out: dict[str, float] = {}
    chosen: dict[str, str] = {}
    for key, tol in tolerance.items():
        hits = [c for c in channels if c == key or fnmatch.fnmatchcase(c, key)]
        if not hits:
            raise ConfigError(f"matches no result channel; channels are "
                              f"{', '.join(channels)}", source, f"compare.tolerance.{key}")
        for c in hits:
            prev = chosen.get(c)
            exact = c == key
            better = prev is None or (exact and prev != c) or (
                prev != c and not exact and len(key) > len(prev))
            if better:
                out[c], chosen[c] = float(tol), key
    return out


@dataclass
class Comparison:
    """Errors of a co-simulation against the monolithic reference.

    Attributes
    ----------
    rows : list of dict
        Per common channel: ``channel``, ``peak`` (of the reference) [SI], ``max_abs``
        [SI], ``rel_peak`` [-], ``rel_l2`` [-], ``tolerance`` (None without one) and
        ``pass`` (None without a tolerance).
    tolerance : dict
        Channel -> tolerance after pattern resolution.
    """

    rows: list[dict] = field(default_factory=list)
    tolerance: dict[str, float] = field(default_factory=dict)

    @property
    def failed(self) -> list[str]:
        """Channels whose error exceeds their tolerance."""
        return [r["channel"] for r in self.rows if r["pass"] is False]

    @property
    def passed(self) -> bool:
        return not self.failed

    def row(self, channel: str) -> dict:
        return next(r for r in self.rows if r["channel"] == channel)

    def worst(self) -> str | None:
        """The failed channel furthest above its tolerance (None if all pass)."""
        failed = self.failed
        if not failed:
            return None
        return max(failed, key=lambda k: self.row(k)["rel_peak"] / self.tolerance[k])


def compare_results(cosim, reference, tolerance: dict | None = None,
                    source: str | None = None) -> Comparison:
    """Per-channel errors of ``cosim`` against ``reference`` (both SimulationResults).

    Parameters
    ----------
    cosim, reference : vbfmu.results.SimulationResult
    tolerance : dict, optional
        ``compare.tolerance`` of the experiment (names or patterns -> max error / peak).
    source : str, optional
        Experiment file, for error messages.
    """
    names = [k for k in cosim.channels if k in reference.channels]
    tol = resolve_tolerances(dict(tolerance or {}), names, source)
    err = cosim.compare(reference, names)
    peaks = reference.peaks()
    rows = []
    for k in names:
        t = tol.get(k)
        ok = None if t is None else bool(err[k]["rel_peak"] <= t)
        rows.append({"channel": k, "peak": peaks[k], **err[k], "tolerance": t, "pass": ok})
    return Comparison(rows, tol)
