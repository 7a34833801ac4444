"""A fixed circle for planar arms, in the paper's squared form (eqn 3.1, Section 5).

The paper's example constrains a planar two-link arm whose base is at the origin to the
circle ``x^2 + y^2 = l^2``, pressing outward on a ring: the tool is INSIDE the circle.
Frames and units follow :mod:`motionforce.conventions`; the derivative conventions
(``G``, ``h_t``, drift) are those of :mod:`motionforce.constraints.base`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import as_vector
from ..errors import ConstraintError
from ._round import RoundSurface, check_radius_side
from .base import ConstraintTerms, FloatArray

__all__ = ["Circle"]

_PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


class Circle(RoundSurface):
    """The end-effector origin on a circle in a coordinate plane, squared form, ``m = 1``.

    Only the two in-plane coordinates of the end-effector origin enter; the third
    coordinate and the orientation are free (their ``G`` columns are zero), which is what
    a planar arm with ``workspace="xy"`` needs.

    Args:
        center: the centre ``(cx, cy)`` in the plane's two coordinates (m), shape (2,).
        radius: ``r > 0`` (m); required (it defaults to None only so that ``center`` can
            keep its default in front of it).
        side: where the tool (free space) is. ``"inside"`` (default, the paper's case: the
            tool inside a ring, pressing outward): ``h = r^2 - (x-cx)^2 - (y-cy)^2``.
            ``"outside"`` (the tool outside a disc): ``h = (x-cx)^2 + (y-cy)^2 - r^2``.
            ``h > 0`` in free space.
        plane: the coordinate plane, ``"xy"`` (default), ``"xz"`` or ``"yz"``; ``x, y``
            above stand for its two coordinates in that order.

    Terms (``h`` in m^2), with ``d = (x - cx, y - cy)``, ``sigma = +1`` inside / ``-1``
    outside: ``G = -2 sigma [d_x, d_y]`` in the two in-plane columns, zero elsewhere;
    ``h_t = 0``; drift ``= -2 sigma (xdot^2 + ydot^2)``.

    The squared form has a gradient of norm ``2 r`` on the circle, so a row force
    ``lambda`` corresponds to a normal force ``2 r |lambda|`` (N).

    Raises:
        ConstraintError: bad ``radius``, ``side`` or ``plane``.
    """

    def __init__(
        self,
        center: Any = (0.0, 0.0),
        radius: float | None = None,
        side: str = "inside",
        plane: str = "xy",
    ) -> None:
        self._center = as_vector(
            center, 2, "Circle center", hint="Give the 2 in-plane coordinates."
        )
        if radius is None:
            raise ConstraintError(
                "Circle needs a radius (metres): Circle(center=(cx, cy), radius=r)."
            )
        r, side = check_radius_side(
            "Circle",
            radius,
            side,
            {
                "inside": "tool inside the ring, the paper's case",
                "outside": "tool outside the disc",
            },
        )
        if plane not in _PLANES:
            raise ConstraintError(
                f"Circle plane must be one of {sorted(_PLANES)}, got {plane!r}. Pass the two "
                "world axes the circle lies in, e.g. plane='xy'."
            )
        self._radius = r
        self._side = side
        self._plane = plane
        self._axes = _PLANES[plane]
        self._sign = 1.0 if side == "inside" else -1.0

    @property
    def center(self) -> FloatArray:
        """The centre in the plane's two coordinates (m), shape (2,)."""
        return self._center.copy()

    @property
    def plane(self) -> str:
        """The coordinate plane: ``"xy"``, ``"xz"`` or ``"yz"``."""
        return self._plane

    @property
    def axes(self) -> tuple[int, int]:
        """The world coordinates of :attr:`plane`, ``(i, j)``: ``xy`` is ``(0, 1)``, ``xz``
        ``(0, 2)``, ``yz`` ``(1, 2)``; the centre is ``(p[i], p[j])`` at ``h``'s zero."""
        return self._axes

    def _offset(self, placement: pin.SE3) -> tuple[float, float]:
        p = placement.translation
        i, j = self._axes
        return float(p[i] - self._center[0]), float(p[j] - self._center[1])

    def _h(self, dx: float, dy: float) -> FloatArray:
        return np.array([self._sign * (self._radius * self._radius - dx * dx - dy * dy)])

    def _G(self, dx: float, dy: float) -> FloatArray:
        G = np.zeros((1, 6))
        i, j = self._axes
        G[0, i] = -2.0 * self._sign * dx
        G[0, j] = -2.0 * self._sign * dy
        return G

    def _drift(self, twist: FloatArray) -> FloatArray:
        nu = as_vector(twist, 6, "twist")
        i, j = self._axes
        vx, vy = float(nu[i]), float(nu[j])  # floats: an overflow is inf (reported by the law)
        return np.array([-2.0 * self._sign * (vx * vx + vy * vy)])

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._h(*self._offset(placement))

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._G(*self._offset(placement))

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return self._drift(twist)

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        dx, dy = self._offset(placement)
        return ConstraintTerms(
            h=self._h(dx, dy), G=self._G(dx, dy), h_t=np.zeros(1), drift=self._drift(twist)
        )

    def __repr__(self) -> str:
        return (
            f"Circle(center={self._center.tolist()}, radius={self._radius!r}, "
            f"side={self._side!r}, plane={self._plane!r})"
        )
