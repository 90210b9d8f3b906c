"""A progress bar over simulated time, on stderr, for runs longer than a couple of seconds.

``enabled``: True (always, e.g. ``--progress``), False (never, ``--quiet``), None (only
when stderr is a terminal). The bar appears only after :data:`DELAY_S` of wall time, so
short runs print nothing; updates are throttled to a few per second.
"""

from __future__ import annotations

import sys
import time

#: wall time [s] before a bar appears
DELAY_S = 2.0


class TimeBar:
    def __init__(self, enabled, t_start: float, t_end: float, desc: str):
        if enabled is None:
            enabled = sys.stderr.isatty()
        self.enabled = bool(enabled)
        self.t_start, self.t_end = float(t_start), float(t_end)
        self.desc = desc
        self.bar = None
        self.shown = self.t_start
        self._next = time.monotonic() + DELAY_S if self.enabled else float("inf")

    def update(self, t: float) -> None:
        """Simulated time ``t`` reached (cheap when nothing is to be drawn)."""
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + 0.25
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=round(self.t_end - self.t_start, 6), unit="s",
                            desc=self.desc, file=sys.stderr, leave=False,
                            bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s "
                                       "[{elapsed}<{remaining}]")
        t = min(max(float(t), self.shown), self.t_end)
        self.bar.update(round(t - self.shown, 9))
        self.shown = t

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
