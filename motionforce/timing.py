"""Time scalings ``s(t)`` from 0 to 1 that start and end at rest.

A path ``p(s)``, ``s in [0, 1]``, becomes a trajectory ``p(s(t))``. Both scalings here have
``s'(0) = s'(T) = 0``; the quintic also has ``s''(0) = s''(T) = 0`` (C2, jerk-bounded), the
trapezoidal velocity profile has piecewise-constant acceleration (C1) with the switching
instants listed in :attr:`TimeScaling.breakpoints`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from ._validation import as_real
from .errors import InvalidReferenceError

__all__ = ["QuinticScaling", "TimeScaling", "TrapezoidalScaling"]


class TimeScaling(ABC):
    """``s(t)`` on ``[0, duration]`` with ``s(0) = 0``, ``s(duration) = 1``; held outside."""

    def __init__(self, duration: float) -> None:
        T = as_real(duration, "duration", error=InvalidReferenceError)
        if not T > 0:
            raise InvalidReferenceError(
                f"duration must be a positive number of seconds, got {duration!r}; e.g. 4.0."
            )
        self._T = T

    @property
    def duration(self) -> float:
        """Total time, s."""
        return self._T

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Interior times where ``s''`` is discontinuous (none for a C2 scaling)."""
        return ()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._T!r})"

    @abstractmethod
    def __call__(self, t: float) -> tuple[float, float, float]:
        """``(s, s', s'')`` at time ``t`` (1/s, 1/s^2 for the derivatives)."""


class QuinticScaling(TimeScaling):
    """``s = 10 u^3 - 15 u^4 + 6 u^5``, ``u = t / T``: rest to rest, zero end accelerations.

    Peak ``s' = 1.875 / T`` at ``t = T / 2``.
    """

    def __call__(self, t: float) -> tuple[float, float, float]:
        T = self._T
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return 1.0, 0.0, 0.0
        u = t / T
        s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
        sd = 30.0 * u**2 * (1.0 - u) ** 2 / T
        sdd = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (T * T)
        return s, sd, sdd


class TrapezoidalScaling(TimeScaling):
    """Trapezoidal speed profile: constant acceleration for ``accel_fraction * T``, cruise,
    constant deceleration. C1 (the acceleration jumps at the :attr:`breakpoints`).

    Args:
        duration: total time T, s.
        accel_fraction: fraction of T spent accelerating (and as much decelerating),
            in (0, 0.5].
    """

    def __init__(self, duration: float, accel_fraction: float = 0.25) -> None:
        super().__init__(duration)
        accel_fraction = as_real(accel_fraction, "accel_fraction", error=InvalidReferenceError)
        if not 0.0 < accel_fraction <= 0.5:
            raise InvalidReferenceError(
                f"accel_fraction must be in (0, 0.5], got {accel_fraction!r}; 0.5 gives a "
                "triangular speed profile, 0.25 (default) a cruise half of the time."
            )
        self._ta = accel_fraction * self._T
        # cruise speed v: v (T - ta) = 1
        self._v = 1.0 / (self._T - self._ta)
        self._a = self._v / self._ta
        self._fraction = accel_fraction

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._T!r}, accel_fraction={self._fraction!r})"

    @property
    def breakpoints(self) -> tuple[float, ...]:
        if self._ta * 2.0 >= self._T:
            return (self._ta,)
        return (self._ta, self._T - self._ta)

    def __call__(self, t: float) -> tuple[float, float, float]:
        T, ta, v, a = self._T, self._ta, self._v, self._a
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return 1.0, 0.0, 0.0
        if t < ta:
            return 0.5 * a * t * t, a * t, a
        if t <= T - ta:
            return 0.5 * a * ta * ta + v * (t - ta), v, 0.0
        r = T - t
        return 1.0 - 0.5 * a * r * r, a * r, -a
