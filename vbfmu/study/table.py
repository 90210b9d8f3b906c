"""The study's result table on disk: one Parquet file, and the partial progress a resumed
study reads.

``DIR/study.parquet`` exists only for a finished study: it is written atomically
(temporary file, then rename) once every run has a row, and removed when a run into the
same folder has work left to do. Until then every finished batch of runs is its own
Parquet file in ``DIR/study.partial/`` (each also written atomically), so an interrupted
study leaves no table that looks complete, and the next run into the folder finds every
finished run by its key.
"""

from __future__ import annotations

import json
import os
import uuid
from pathlib import Path

TABLE = "study.parquet"
PARTIAL = "study.partial"
#: the table's leading columns; then the axes, then the responses in first-seen order
LEADING = ("run", "run_key")
STATUS = ("status", "error", "wall_time_s", "worker")
#: Parquet schema metadata key holding what the table is (JSON)
META_KEY = b"vbfmu.study"


def columns(rows: list[dict], axes: list[str]) -> list[str]:
    """Column order of a table of ``rows``: run and key, the axes, status, error, wall
    time, worker, then every other key in first-seen order."""
    cols = [*LEADING, *axes, *STATUS]
    for r in rows:
        cols += [k for k in r if k not in cols]
    return cols


def to_arrow(rows: list[dict], axes: list[str], meta: dict | None = None):
    """A :class:`pyarrow.Table` of ``rows`` (missing values null)."""
    import pyarrow as pa

    cols = columns(rows, axes)
    table = pa.table({c: [r.get(c) for r in rows] for c in cols})
    if meta is not None:
        table = table.replace_schema_metadata({META_KEY: json.dumps(meta).encode()})
    return table


def _atomic_parquet(table, path: Path) -> Path:
    import pyarrow.parquet as pq

    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_rows(path) -> list[dict]:
    """Rows of a Parquet file as dicts (nulls as None)."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


def read_meta(path) -> dict:
    """What :func:`to_arrow` stored about a table (``{}`` if nothing)."""
    import pyarrow.parquet as pq

    md = pq.read_schema(path).metadata or {}
    return json.loads(md[META_KEY]) if META_KEY in md else {}


class ResultStore:
    """The table and partial progress of one study folder.

    Parameters
    ----------
    out_dir : path-like
        The study's folder (created).
    """

    def __init__(self, out_dir):
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.table_path = self.dir / TABLE
        self.partial = self.dir / PARTIAL

    def _parts(self) -> list[Path]:
        if not self.partial.is_dir():
            return []
        return sorted(p for p in self.partial.glob("*.parquet") if not p.name.startswith("."))

    def finished(self) -> dict[str, dict]:
        """Every row found in the folder (finished table, then partial batches, later
        ones winning), by run key."""
        rows: dict[str, dict] = {}
        sources = ([self.table_path] if self.table_path.is_file() else []) + self._parts()
        for p in sources:
            for r in read_rows(p):
                if r.get("run_key"):
                    rows[r["run_key"]] = r
        return rows

    def begin(self, axes: list[str]) -> None:
        """Before new runs: the finished table (if any) becomes a partial batch, so that
        until the study ends there is no table that looks complete."""
        self.partial.mkdir(exist_ok=True)
        for p in self.partial.glob(".*.tmp"):  # left by a process killed mid-write
            p.unlink(missing_ok=True)
        if self.table_path.is_file():
            rows = read_rows(self.table_path)
            if rows:
                self.add(rows, axes, prefix="carried")
            self.table_path.unlink()

    def add(self, rows: list[dict], axes: list[str], prefix: str = "batch") -> Path:
        """Keep finished ``rows`` as one partial batch file."""
        self.partial.mkdir(exist_ok=True)
        name = f"{prefix}-{os.getpid()}-{uuid.uuid4().hex[:12]}.parquet"
        return _atomic_parquet(to_arrow(rows, axes), self.partial / name)

    def finalize(self, rows: list[dict], axes: list[str], meta: dict) -> Path:
        """Write the finished table (atomically), then drop the partial batches."""
        path = _atomic_parquet(to_arrow(rows, axes, meta), self.table_path)
        for p in self._parts():
            p.unlink(missing_ok=True)
        try:
            self.partial.rmdir()
        except OSError:
            pass
        return path
