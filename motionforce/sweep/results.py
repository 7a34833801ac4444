"""Results: the tidy table of a sweep (one row per run), its files, and the run cache.

Columns, in order: ``run`` (index in the study), ``seed``, the study's parameters (grid,
sample, fixed), the metrics' columns, ``status`` (``"ok"`` or ``"failed"``), ``error`` (the
failure reason, ``""`` when ok), ``warnings`` (the distinct warning classes the run issued,
``;``-separated), ``wall_time_s`` (s, one run's build + simulation + metrics in its worker),
``version`` (motionforce's) and ``key`` (the run's cache key).

:class:`RunCache` keeps one JSON file per finished run, named by its key, written atomically
(temporary file then rename), so a sweep killed at any instant leaves only whole records and
a restart reuses every finished run.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import SweepError

__all__ = ["META_COLUMNS", "ResultTable", "RunCache", "TIMING_COLUMNS"]

#: Columns after the metrics, in order.
META_COLUMNS = ("status", "error", "warnings", "wall_time_s", "version", "key")
#: Columns that differ between two executions of the same runs.
TIMING_COLUMNS = ("wall_time_s",)

Row = dict[str, Any]


@dataclass(frozen=True)
class ResultTable:
    """A sweep's rows (sorted by ``run``) and its column order."""

    columns: tuple[str, ...]
    rows: tuple[Row, ...]

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[Row]:
        return iter(self.rows)

    def column(self, name: str) -> list[Any]:
        """One column's values, in row order."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns: {list(self.columns)}")
        return [r.get(name) for r in self.rows]

    def ok(self) -> ResultTable:
        """The rows whose run succeeded."""
        return ResultTable(self.columns, tuple(r for r in self.rows if r["status"] == "ok"))

    def without(self, columns: Sequence[str] = TIMING_COLUMNS) -> list[tuple[Any, ...]]:
        """Rows as tuples without ``columns`` (to compare two executions exactly)."""
        keep = [c for c in self.columns if c not in columns]
        return [tuple(r.get(c) for c in keep) for r in self.rows]

    # -------------------------------------------------------------- files
    def to_arrow(self) -> Any:
        """A ``pyarrow.Table`` (needs the ``sweep`` extra)."""
        pa = _pyarrow()
        return pa.table({c: self.column(c) for c in self.columns})

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame`` (needs pandas)."""
        return self.to_arrow().to_pandas()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``.parquet`` (pyarrow) or ``.csv`` (full float precision), by suffix."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        if p.suffix == ".parquet":
            import pyarrow.parquet as pq

            pq.write_table(self.to_arrow(), p)
        elif p.suffix == ".csv":
            with open(p, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(self.columns)
                for r in self.rows:
                    w.writerow([_csv_cell(r.get(c)) for c in self.columns])
        else:
            raise SweepError(f"cannot save a table as {p.name!r}: use a .parquet or .csv name.")
        return p

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ResultTable:
        """Read a table written by :meth:`save` (CSV cells come back as str, int or float)."""
        p = Path(path)
        if p.suffix == ".parquet":
            import pyarrow.parquet as pq

            t = pq.read_table(p)
            cols = tuple(t.column_names)
            return cls(cols, tuple(t.to_pylist()))
        if p.suffix == ".csv":
            with open(p, newline="") as fh:
                rd = csv.reader(fh)
                cols = tuple(next(rd))
                rows = tuple(
                    {c: _parse_cell(v) for c, v in zip(cols, line, strict=True)} for line in rd
                )
            return cls(cols, rows)
        raise SweepError(f"cannot read a table from {p.name!r}: use a .parquet or .csv file.")


def _csv_cell(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    return "" if value is None else str(value)


def _parse_cell(text: str) -> Any:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _pyarrow() -> Any:
    try:
        import pyarrow as pa
    except ImportError:
        raise SweepError(
            "Parquet needs pyarrow: pip install 'motionforce[sweep]' (or save as .csv)."
        ) from None
    return pa


class RunCache:
    """Finished runs on disk, one JSON record per key (see the module docstring).

    Args:
        directory: created if missing.
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self._dir = Path(directory)
        try:
            self._dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SweepError(
                f"cannot create the cache directory {str(self._dir)!r}: {exc}"
            ) from None

    @property
    def directory(self) -> Path:
        return self._dir

    def _path(self, key: str) -> Path:
        return self._dir / key[:2] / f"{key}.json"

    def get(self, key: str) -> Row | None:
        """The cached row of ``key``, or None (also for an unreadable record)."""
        p = self._path(key)
        try:
            with open(p) as fh:
                row = json.load(fh)
        except (OSError, ValueError):
            return None
        return row if isinstance(row, dict) and row.get("key") == key else None

    def put(self, key: str, row: Mapping[str, Any]) -> None:
        """Store ``row`` atomically (a reader sees the old state or the whole record)."""
        p = self._path(key)
        p.parent.mkdir(exist_ok=True)
        tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
        with open(tmp, "w") as fh:
            json.dump(dict(row), fh, allow_nan=True)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)

    def keys(self) -> set[str]:
        """Keys of every cached run."""
        return {p.stem for p in self._dir.glob("*/*.json")}


def nan_row(columns: Sequence[str]) -> dict[str, float]:
    """NaN for each of ``columns`` (a failed run's metrics)."""
    return {c: math.nan for c in columns}
