"""Road section of an experiment: one schema per road profile of vbfmu.physics.road."""

from __future__ import annotations

from typing import Literal

from pydantic import ConfigDict, Field, ValidationInfo, field_validator, model_validator

from .common import Finite, NonNegative, Positive, Strict


class SineRoadConfig(Strict):
    """Road profile r(x) = y0 sin(x / Lr) (the seed's Task 1 road)."""

    profile: Literal["sine"]
    y0: NonNegative = Field(description="amplitude [m]")
    Lr: Positive | None = Field(None, description="length scale: r = y0 sin(x / Lr) [m]")
    wavelength: Positive | None = Field(None, description="wavelength = 2 pi Lr [m]")

    @model_validator(mode="after")
    def _one_length(self):
        if self.Lr is not None and self.wavelength is not None:
            raise ValueError("give at most one of 'Lr' and 'wavelength'")
        return self

    def length_scale(self) -> float:
        """``Lr`` [m], from ``Lr`` or ``wavelength``."""
        import math

        if self.Lr is not None:
            return self.Lr
        if self.wavelength is not None:
            return self.wavelength / (2.0 * math.pi)
        return 10.0

    def build(self):
        from ..physics.road import SineRoad

        return SineRoad(self.y0, self.length_scale())


class FlatRoadConfig(Strict):
    """Flat rigid road."""

    profile: Literal["flat"]

    def build(self):
        from ..physics.road import FlatRoad

        return FlatRoad()


class StepRoadConfig(Strict):
    """A step of ``height`` at ``x0``: ideal (``length: 0``) or a half-cosine rise."""

    profile: Literal["step"]
    height: Finite = Field(description="step height [m] (negative: step down)")
    x0: Finite = Field(0.0, description="start of the step [m]")
    length: NonNegative = Field(0.0, description="length of the smooth rise [m]; 0: ideal")

    def build(self):
        from ..physics.road import StepRoad

        return StepRoad(self.height, self.x0, self.length)


class RampRoadConfig(Strict):
    """A straight rise of ``height`` over ``length`` from ``x0``, level after it."""

    profile: Literal["ramp"]
    height: Finite = Field(description="total rise [m] (negative: downhill)")
    length: Positive = Field(description="horizontal length of the ramp [m]")
    x0: Finite = Field(0.0, description="start of the ramp [m]")

    def build(self):
        from ..physics.road import RampRoad

        return RampRoad(self.height, self.length, self.x0)


def read_profile_csv(path, x_column: str = "x", r_column: str = "r"):
    """Read a road profile CSV: a header line naming the columns, then one row per point.

    Lines starting with ``#`` and blank lines are skipped; separators are commas.

    Returns
    -------
    x, r : ndarray
        Positions [m] (strictly increasing) and elevations [m].

    Raises
    ------
    ValueError
        Missing file or column, a cell that is not a number, fewer than 2 rows, or x not
        strictly increasing: one line naming the file, line or column.
    """
    import csv

    import numpy as np

    try:
        with open(path, newline="") as fh:
            rows = [(i + 1, row) for i, row in enumerate(csv.reader(fh))
                    if row and any(c.strip() for c in row)
                    and not row[0].lstrip().startswith("#")]
    except OSError as exc:
        raise ValueError(f"cannot read profile file {str(path)!r}: "
                         f"{exc.strerror or exc}") from None
    if not rows:
        raise ValueError(f"profile file {str(path)!r} is empty")
    header = [c.strip() for c in rows[0][1]]
    for col in (x_column, r_column):
        if col not in header:
            raise ValueError(f"profile file {str(path)!r} has no column {col!r}; "
                             f"columns: {header}")
    ix, ir = header.index(x_column), header.index(r_column)
    x, r = [], []
    for line, row in rows[1:]:
        try:
            x.append(float(row[ix]))
            r.append(float(row[ir]))
        except (ValueError, IndexError):
            raise ValueError(f"profile file {str(path)!r} line {line}: columns "
                             f"{x_column!r}, {r_column!r} must hold numbers") from None
    x, r = np.array(x), np.array(r)
    if x.size < 2:
        raise ValueError(f"profile file {str(path)!r} needs at least 2 data rows")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(r))):
        raise ValueError(f"profile file {str(path)!r}: values must be finite")
    bad = np.flatnonzero(np.diff(x) <= 0)
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"profile file {str(path)!r}: column {x_column!r} must be strictly "
                         f"increasing, but {x[k + 1]:g} follows {x[k]:g} "
                         f"(data row {k + 2})")
    return x, r


class CsvRoadConfig(Strict):
    """A measured profile from a CSV file (columns ``x`` [m] and ``r`` [m] by default).

    A relative ``file`` is taken relative to the experiment file's folder. The file is read
    and checked when the experiment is loaded (``file`` then holds the resolved path).
    """

    profile: Literal["csv"]
    x_column: str = Field("x", description="column of positions [m]")
    r_column: str = Field("r", description="column of elevations")
    r_scale: Positive = Field(1.0, description="factor to metres (0.001 for mm)")
    offset: Finite = Field(0.0, description="shift added to every position [m]")
    file: str = Field(description="CSV file with a header line; relative to the experiment")

    @field_validator("file")
    @classmethod
    def _read(cls, v, info: ValidationInfo):
        from pathlib import Path

        base = (info.context or {}).get("base_dir")
        path = Path(v)
        if not path.is_absolute() and base is not None:
            path = Path(base) / path
        read_profile_csv(path, info.data.get("x_column", "x"), info.data.get("r_column", "r"))
        return str(path)

    def data(self):
        """``(x, r)`` [m] as read from the file (r scaled to metres, x not offset)."""
        x, r = read_profile_csv(self.file, self.x_column, self.r_column)
        return x, self.r_scale * r

    def build(self):
        from ..physics.road import TabulatedRoad

        x, r = self.data()
        return TabulatedRoad(x, r, self.offset)


class ISO8608RoadConfig(Strict):
    """Random roughness of ISO 8608 class A-H, reproducible from ``seed``."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    profile: Literal["iso8608"]
    road_class: Literal["A", "B", "C", "D", "E", "F", "G", "H"] = Field(
        alias="class", description="ISO 8608 class, A (smoothest) ... H")
    seed: int = Field(0, ge=0, description="random seed of the phases")
    length: Positive = Field(1000.0, description="generated length (the profile's period) [m]")
    n_min: Positive = Field(0.01, description="lowest spatial frequency [cycles/m]")
    n_max: Positive = Field(3.0, le=100.0, description="highest spatial frequency [cycles/m]")
    x_start: Finite = Field(0.0, description="where the profile starts [m]")
    gd_n0: Positive | None = Field(None, description="override G_d(0.1 cycles/m) [m^3]")

    @model_validator(mode="after")
    def _band(self):
        if not self.n_min < self.n_max:
            raise ValueError(f"n_min = {self.n_min} must be < n_max = {self.n_max}")
        if self.n_max * self.length > 2e7:
            raise ValueError("length * n_max > 2e7 harmonics: shorten the profile or lower "
                             "n_max")
        import math

        k_lo = max(1, math.ceil(self.n_min * self.length - 1e-9))
        if math.floor(self.n_max * self.length + 1e-9) < k_lo:
            raise ValueError(f"a {self.length} m profile has no harmonic in "
                             f"[{self.n_min}, {self.n_max}] cycles/m: make it longer")
        return self

    def build(self):
        from ..physics.road import ISO8608Road

        return ISO8608Road(self.road_class, self.seed, self.length, self.n_min, self.n_max,
                           self.x_start, gd_n0=self.gd_n0)
