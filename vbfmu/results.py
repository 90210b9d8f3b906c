"""One result type for every solver: time-first named channels plus status and counters.

``SimulationResult`` is what the monolithic solver and the co-simulation master both
return, so "co-simulation vs monolithic" is ``a.compare(b)``. Files are written atomically
(temporary file, then rename): a run that failed never leaves a file that looks complete.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

STATUSES = ("success", "partial", "failed")


@dataclass
class SimulationResult:
    """Time histories of named channels.

    Attributes
    ----------
    time : ndarray, shape (nt,)
        Output times [s].
    channels : dict[str, ndarray]
        Channel name (``vehicle.y1``, ``bridge.w_mid``, ...) to values on ``time``, SI.
    solver : str
        ``"monolithic"`` or ``"cosim"`` (with the algorithm in ``info``).
    status : str
        ``"success"``, ``"partial"`` (stopped early: only ``time`` up to the stop is valid)
        or ``"failed"``.
    message : str
        Human-readable outcome.
    counters : dict
        Solver counters (function evaluations, steps, doStep calls, ...).
    info : dict
        Anything else worth keeping in the summary (settings, wall time, peaks, DAF).
    event : ndarray of int, shape (nt,)
        Per sample: 0 on the output grid, -1 just before an event (impulse, a contact
        entering or leaving the span, a road breakpoint), +1 just after an event off the
        grid; an event time appears twice, so a jump shows. :meth:`on_grid` drops the
        event samples (what uniformly sampled analyses need).
    """

    time: np.ndarray
    channels: dict[str, np.ndarray]
    solver: str
    status: str = "success"
    message: str = ""
    counters: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    event: np.ndarray = None  # type: ignore[assignment]  # None: all 0, set in __post_init__
    #: the :class:`~vbfmu.scenario.Scenario` the result was computed for (when known)
    scenario: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        self.time = np.asarray(self.time, dtype=float)
        self.event = (np.zeros(self.time.shape, dtype=int) if self.event is None
                      else np.asarray(self.event, dtype=int).reshape(self.time.shape))
        for k, v in self.channels.items():
            v = np.asarray(v, dtype=float)
            if v.shape != self.time.shape:
                raise ValueError(f"channel {k!r} has shape {v.shape}, time has {self.time.shape}")
            self.channels[k] = v

    @property
    def success(self) -> bool:
        return self.status == "success"

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        return self.channels[name]

    def names(self) -> list[str]:
        return list(self.channels)

    def on_grid(self) -> SimulationResult:
        """The result on its output grid only: the samples added at events dropped, so
        the times are strictly increasing (uniform up to a shortened last step)."""
        keep = self.event == 0
        return SimulationResult(self.time[keep], {k: v[keep] for k, v in self.channels.items()},
                                self.solver, self.status, self.message, dict(self.counters),
                                dict(self.info), scenario=self.scenario)

    def to_structured(self) -> np.ndarray:
        """NumPy structured array, ``time`` first, one field per channel."""
        dtype = [("time", float)] + [(k, float) for k in self.channels]
        out = np.empty(self.time.shape, dtype=dtype)
        out["time"] = self.time
        for k, v in self.channels.items():
            out[k] = v
        return out

    def peaks(self) -> dict[str, float]:
        """Peak absolute value of each channel."""
        return {k: float(np.max(np.abs(v))) if v.size else 0.0 for k, v in self.channels.items()}

    def compare(self, reference: SimulationResult, channels=None) -> dict[str, dict]:
        """Errors of this result against ``reference`` on this result's time grid.

        On the same times (events included) the samples are compared one to one; else
        the reference's grid samples are interpolated linearly onto this result's.

        Returns
        -------
        dict
            Per channel: ``max_abs`` [SI], ``rel_peak`` (max_abs / peak of the reference),
            ``rel_l2`` (||e||_2 / ||ref||_2).
        """
        names = channels or [k for k in self.channels if k in reference.channels]
        same = reference.time.shape == self.time.shape and np.allclose(
            reference.time, self.time, rtol=0, atol=1e-12)
        mine, theirs = (self, reference) if same else (self.on_grid(), reference.on_grid())
        out = {}
        for k in names:
            ref = theirs.channels[k]
            if not same:
                ref = np.interp(mine.time, theirs.time, ref)
            e = mine.channels[k] - ref
            peak = float(np.max(np.abs(ref))) if ref.size else 0.0
            l2 = float(np.linalg.norm(ref))
            out[k] = {
                "max_abs": float(np.max(np.abs(e))) if e.size else 0.0,
                "rel_peak": float(np.max(np.abs(e)) / peak) if peak > 0 else float("nan"),
                "rel_l2": float(np.linalg.norm(e) / l2) if l2 > 0 else float("nan"),
            }
        return out

    def summary(self) -> dict:
        """JSON-serializable summary (no time histories)."""
        return {
            "solver": self.solver,
            "status": self.status,
            "message": self.message,
            "n_samples": int(self.time.size),
            "t_start": float(self.time[0]) if self.time.size else None,
            "t_end": float(self.time[-1]) if self.time.size else None,
            "counters": self.counters,
            "peaks": self.peaks(),
            **self.info,
        }

    def to_csv(self, path) -> Path:
        """Write the channels as CSV, atomically: ``time``, ``event`` (0 grid sample, -1
        just before an event, +1 just after one), then the channels; a result that did not
        succeed starts with a ``# status: ...`` line. The ``results.csv`` of a run."""
        header = ",".join(["time", "event", *self.channels])
        data = np.column_stack([self.time, self.event, *self.channels.values()])
        fmt = ["%.12e", "%d"] + ["%.12e"] * len(self.channels)
        path = Path(path)
        with atomic_write(path) as fh:
            if self.status != "success":
                fh.write(f"# status: {self.status}: {self.message}\n")
            np.savetxt(fh, data, delimiter=",", header=header, comments="", fmt=fmt)
        return path

    def to_dataframe(self):
        """The channels as a ``pandas.DataFrame`` indexed by time (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe needs pandas: pip install pandas") from None
        df = pd.DataFrame({"event": self.event, **self.channels},
                          index=pd.Index(self.time, name="time"))
        df.attrs.update(solver=self.solver, status=self.status, message=self.message)
        return df

    def plot(self, out_dir=None, channels=None):
        """Figures of the result.

        Parameters
        ----------
        out_dir : path-like, optional
            Write the run's figures there (as ``vbfmu run`` does; needs the scenario) and
            return their paths. Without it, return one matplotlib Figure of ``channels``.
        channels : list of str, optional
            Channels of the figure (default: the vehicle DOFs and ``bridge.w_mid``).
        """
        from .plots.crossing import plot_channels, plot_run

        if out_dir is not None:
            if self.scenario is None:
                raise ValueError("plot(out_dir) needs the scenario (results of "
                                 "vbfmu.simulate carry it)")
            return plot_run(self, self.scenario, out_dir)
        return plot_channels(self, channels)

    def write(self, out_dir) -> tuple[Path, Path]:
        """Write ``results.csv`` and ``summary.json`` into ``out_dir`` atomically."""
        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        csv_path = self.to_csv(d / "results.csv")
        json_path = d / "summary.json"
        write_json(json_path, self.summary())
        return csv_path, json_path

    @classmethod
    def read_csv(cls, path, solver="unknown") -> SimulationResult:
        """Read a ``results.csv`` written by :meth:`write`."""
        lines = Path(path).read_text().splitlines()
        status, message = "success", ""
        while lines and lines[0].startswith("#"):
            head = lines.pop(0)[1:].strip()
            if head.startswith("status:"):
                _, status, *rest = [s.strip() for s in head.split(":", 2)]
                message = rest[0] if rest else ""
        names = lines[0].split(",")
        data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
        first = 2 if names[1:2] == ["event"] else 1
        event = data[:, 1].astype(int) if first == 2 else np.zeros(len(data), dtype=int)
        return cls(data[:, 0], {n: data[:, i + first] for i, n in enumerate(names[first:])},
                   solver=solver, status=status, message=message, event=event)


class atomic_write:
    """Context manager writing text to ``path`` via a temporary file and a rename."""

    def __init__(self, path):
        self.path = Path(path)

    def __enter__(self):
        fd, self._tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.")
        self._fh = os.fdopen(fd, "w")
        return self._fh

    def __exit__(self, exc_type, exc, tb):
        self._fh.close()
        if exc_type is None:
            os.chmod(self._tmp, 0o666 & ~_umask())  # mkstemp makes 0600; honour the umask
            os.replace(self._tmp, self.path)
        else:
            os.unlink(self._tmp)
        return False


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def write_json(path, obj) -> Path:
    """Write ``obj`` as indented JSON atomically (NumPy values converted)."""
    with atomic_write(path) as fh:
        json.dump(obj, fh, indent=2, default=_jsonable, allow_nan=True)
        fh.write("\n")
    return Path(path)
