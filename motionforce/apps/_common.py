"""Small helpers shared by the applications (internal): JSON-ready values, text tables."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["json_ready", "table"]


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
