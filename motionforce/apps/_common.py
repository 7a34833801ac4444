"""Small helpers shared by the applications (internal): JSON-ready values, text tables."""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputPathError

__all__ = ["check_output_dir", "json_ready", "table"]


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """Create the output folder ``path`` (and its parents) and check that a file can be
    written in it, before any simulation runs.

    Raises:
        OutputPathError: the folder cannot be created (a file is in the way, no permission,
            a read-only file system) or written; the message names the path and the fix.
    """
    out = Path(path)
    fix = "pass --out with a folder you can write to (e.g. --out out/paper)"
    if out.exists() and not out.is_dir():
        raise OutputPathError(
            f"the output path {str(out)!r} exists and is not a folder; remove it or {fix}."
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputPathError(
            f"cannot create the output folder {str(out)!r}: {exc.strerror or exc}; {fix}."
        ) from None
    try:
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise OutputPathError(
            f"cannot write in the output folder {str(out)!r}: {exc.strerror or exc}; {fix}."
        ) from None
    return out


def json_ready(value: Any) -> Any:
    """Plain JSON types, recursively; NaN and infinities become None (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    return value


def table(rows: list[list[str]], indent: str = "  ") -> list[str]:
    """Left-aligned columns, one string per row (trailing blanks stripped)."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return [
        indent + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
        for r in rows
    ]
