"""A fixed sphere ``h(chi) = +-(|p - c| - r) = 0`` (eqn 3.1), one equation.

Frames and units follow :mod:`motionforce.conventions`; the derivative conventions
(``G``, ``h_t``, drift) are those of :mod:`motionforce.constraints.base`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NoReturn

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_vector
from ..errors import ConstraintError
from ._round import RoundSurface, check_radius_side
from .base import ConstraintRow, ConstraintTerms, FloatArray

__all__ = ["Sphere"]

_ZERO1 = np.zeros(1)
_ZERO1.setflags(write=False)


class Sphere(RoundSurface):
    """The end-effector origin on a sphere (eqn 3.1), ``m = 1``, ``h`` in metres.

    Args:
        center: the centre ``c``, world frame (m), shape (3,).
        radius: ``r > 0`` (m).
        side: where the tool (free space) is. ``"outside"``: the tool presses on the outer
            surface of a ball, ``h = |p - c| - r``. ``"inside"``: the tool presses on the
            inner wall of a spherical shell, ``h = r - |p - c|``. Either way ``h > 0`` in
            free space and the gradient points out of the surface.

    Terms, with ``d = p - c``, ``u = d / |d|``, ``sigma = +1`` outside / ``-1`` inside:
        ``G = sigma [u', 0 0 0]`` (1 x 6); ``h_t = 0``;
        drift ``= sigma (|pdot|^2 - (u . pdot)^2) / |d|`` (the sphere's curvature along the
        linear velocity; rotations do not move the origin).

    Raises:
        ConstraintError: bad ``radius`` or ``side``; and from :meth:`jacobian`,
            :meth:`drift`, :meth:`evaluate` when ``p`` is at the centre, where the gradient
            is undefined.
    """

    def __init__(self, center: npt.ArrayLike, radius: float, side: str = "outside") -> None:
        self._center = as_vector(center, 3, "Sphere center")
        self._center_tuple = tuple(self._center.tolist())
        r, side = check_radius_side(
            "Sphere",
            radius,
            side,
            {"outside": "tool outside the ball", "inside": "tool inside the shell"},
        )
        self._radius = r
        self._side = side
        self._sign = 1.0 if side == "outside" else -1.0

    @property
    def center(self) -> FloatArray:
        """The centre ``c`` (m, world frame), shape (3,)."""
        return self._center.copy()

    def _offset(self, placement: pin.SE3) -> tuple[FloatArray, float]:
        d = placement.translation - self._center
        return d, math.sqrt(d @ d)

    def _unit(self, d: FloatArray, dist: float) -> FloatArray:
        if dist <= 1e-12 * self._radius:
            self._raise_at_centre(dist)
        return d / dist

    def _raise_at_centre(self, dist: float) -> NoReturn:
        raise ConstraintError(
            f"Sphere gradient is undefined at the centre {self._center.tolist()}: the "
            f"end-effector origin is {dist:.3g} m from it. Start the end-effector on the "
            f"surface (distance {self._radius} m from the centre)."
        )

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        _, dist = self._offset(placement)
        return np.array([self._sign * (dist - self._radius)])

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        d, dist = self._offset(placement)
        G = np.zeros((1, 6))
        G[0, :3] = self._sign * self._unit(d, dist)
        return G

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        d, dist = self._offset(placement)
        u = self._unit(d, dist)
        v = as_vector(twist, 6, "twist")[:3]
        uv = u @ v
        return np.array([self._sign * (v @ v - uv * uv) / dist])

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        h, G, _, drift = self.row_terms(placement, t, as_vector(twist, 6, "twist").tolist())
        return ConstraintTerms(
            h=np.array([h]), G=np.array([G]), h_t=_ZERO1, drift=np.array([drift])
        )

    def row_terms(self, placement: pin.SE3, t: float, twist: Sequence[float]) -> ConstraintRow:
        """The terms of :meth:`evaluate` as Python floats (one step's cost; ``twist``: 6
        floats, ``[linear; angular]``, m/s and rad/s, not checked here).

        Raises:
            ConstraintError: the end-effector origin is at the centre.
        """
        vx, vy, vz = twist[0], twist[1], twist[2]
        px, py, pz = placement.translation.tolist()
        cx, cy, cz = self._center_tuple
        dx, dy, dz = px - cx, py - cy, pz - cz
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        if dist <= 1e-12 * self._radius:
            self._raise_at_centre(dist)
        sign = self._sign
        uv = (dx * vx + dy * vy + dz * vz) / dist
        s = sign / dist
        return ConstraintRow(
            sign * (dist - self._radius),
            (s * dx, s * dy, s * dz, 0.0, 0.0, 0.0),
            0.0,
            sign * (vx * vx + vy * vy + vz * vz - uv * uv) / dist,
        )

    def __repr__(self) -> str:
        return (
            f"Sphere(center={self._center.tolist()}, radius={self._radius!r}, side={self._side!r})"
        )
