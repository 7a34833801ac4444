"""Shared parts of the one-equation round surfaces (sphere, cylinder, circle)."""

from __future__ import annotations

from typing import Any

from .._validation import as_scalar
from ..errors import ConstraintError
from .base import Constraint


def check_radius_side(
    kind: str, radius: Any, side: str, sides: dict[str, str]
) -> tuple[float, str]:
    """Validate ``radius > 0`` (m) and ``side`` in ``sides`` (name -> meaning) or raise."""
    r = as_scalar(radius, f"{kind} radius", hint="Pass the radius in metres, e.g. radius=0.5.")
    names = list(sides)
    if r <= 0.0:
        raise ConstraintError(
            f"{kind} radius must be > 0 (metres), got {r!r}; use a positive radius and "
            f"choose side='{names[0]}' or side='{names[1]}' for the orientation of the surface."
        )
    if side not in sides:
        options = " or ".join(f"'{k}' ({v})" for k, v in sides.items())
        raise ConstraintError(
            f"{kind} side must be {options}, got {side!r}. Pass e.g. side={names[0]!r}."
        )
    return r, side


class RoundSurface(Constraint):
    """A one-equation surface of radius :attr:`radius` with a free-space :attr:`side`."""

    _radius: float
    _side: str

    @property
    def radius(self) -> float:
        """The radius ``r`` (m)."""
        return self._radius

    @property
    def side(self) -> str:
        """The side of the surface where the tool (free space) is."""
        return self._side

    @property
    def dim(self) -> int:
        return 1
