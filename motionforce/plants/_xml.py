"""Text of MJCF attributes and option checks shared by the plant modules (internal)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import as_positive
from ..errors import PlantOptionError

__all__ = ["num", "positive", "vec"]


def num(x: float) -> str:
    """A float as MJCF text (round-trip exact)."""
    return repr(float(x))


def vec(a: Any) -> str:
    """A vector as MJCF text."""
    return " ".join(num(x) for x in np.asarray(a, dtype=float).ravel())


def positive(value: Any, name: str, unit: str, fix: str) -> float:
    """A finite real > 0 (str, bool, complex and None rejected) or :class:`PlantOptionError`."""
    return as_positive(value, name, error=PlantOptionError, unit=unit, hint=fix)
