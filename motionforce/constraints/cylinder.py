"""A fixed infinite circular cylinder ``h(chi) = +-(dist(p, axis) - r) = 0`` (eqn 3.1).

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

__all__ = ["Cylinder"]

_ZERO1 = np.zeros(1)
_ZERO1.setflags(write=False)


class Cylinder(RoundSurface):
    """The end-effector origin on an infinite circular cylinder (eqn 3.1), ``m = 1``.

    Args:
        point: a point on the cylinder's axis, world frame (m), shape (3,).
        axis: the axis direction, world frame, shape (3,); normalised here (its sign does
            not matter).
        radius: ``r > 0`` (m).
        side: where the tool (free space) is. ``"outside"``: on a rod or drum,
            ``h = rho - r``; ``"inside"``: in a pipe, ``h = r - rho``, where ``rho`` is the
            distance of the end-effector origin to the axis line. ``h > 0`` in free space.

    Terms, with ``P = I - a a'``, ``e = P (p - point)``, ``rho = |e|``, ``u = e / rho`` and
    ``sigma = +1`` outside / ``-1`` inside: ``h = sigma (rho - r)`` (m);
    ``G = sigma [u', 0 0 0]``; ``h_t = 0``; drift ``= sigma (|P pdot|^2 - (u . pdot)^2) / rho``.

    Raises:
        ConstraintError: zero ``axis``, bad ``radius`` or ``side``; and from
            :meth:`jacobian`, :meth:`drift`, :meth:`evaluate` when ``p`` is on the axis,
            where the gradient is undefined.
    """

    def __init__(
        self, point: npt.ArrayLike, axis: npt.ArrayLike, radius: float, side: str = "outside"
    ) -> None:
        self._point = as_vector(point, 3, "Cylinder point")
        self._point_tuple = tuple(self._point.tolist())
        a = as_vector(axis, 3, "Cylinder axis")
        norm = float(np.sqrt(a @ a))
        if norm < 1e-12:
            raise ConstraintError(
                f"Cylinder axis must be a non-zero vector, got {a.tolist()} (norm {norm:.3g}); "
                "pass the direction of the cylinder's axis, e.g. (0, 0, 1)."
            )
        r, side = check_radius_side(
            "Cylinder",
            radius,
            side,
            {"outside": "tool outside the rod", "inside": "tool inside the pipe"},
        )
        self._axis = a / norm
        self._axis_tuple = tuple(self._axis.tolist())
        self._proj = np.eye(3) - np.outer(self._axis, self._axis)
        self._radius = r
        self._side = side
        self._sign = 1.0 if side == "outside" else -1.0

    @property
    def point(self) -> FloatArray:
        """The point on the axis given at construction (m, world frame), shape (3,)."""
        return self._point.copy()

    @property
    def axis(self) -> FloatArray:
        """The unit axis direction (world frame), shape (3,)."""
        return self._axis.copy()

    def _radial(self, placement: pin.SE3) -> tuple[FloatArray, float]:
        e = self._proj @ (placement.translation - self._point)
        return e, math.sqrt(e @ e)

    def _unit(self, e: FloatArray, rho: float) -> FloatArray:
        if rho <= 1e-12 * self._radius:
            self._raise_on_axis(rho)
        return e / rho

    def _raise_on_axis(self, rho: float) -> NoReturn:
        raise ConstraintError(
            f"Cylinder gradient is undefined on the axis (through {self._point.tolist()} "
            f"along {self._axis.tolist()}): the end-effector origin is {rho:.3g} m from "
            f"it. Start the end-effector on the surface ({self._radius} m from the axis)."
        )

    def _drift(self, u: FloatArray, rho: float, twist: FloatArray) -> float:
        v = as_vector(twist, 6, "twist")[:3]
        pv = self._proj @ v
        uv = u @ v
        return float(self._sign * (pv @ pv - uv * uv) / rho)

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        _, rho = self._radial(placement)
        return np.array([self._sign * (rho - self._radius)])

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        e, rho = self._radial(placement)
        G = np.zeros((1, 6))
        G[0, :3] = self._sign * self._unit(e, rho)
        return G

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        e, rho = self._radial(placement)
        return np.array([self._drift(self._unit(e, rho), rho, twist)])

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        h, G, _, drift = self.row_terms(placement, t, as_vector(twist, 6, "twist").tolist())
        return ConstraintTerms(
            h=np.array([h]), G=np.array([G]), h_t=_ZERO1, drift=np.array([drift])
        )

    def row_terms(self, placement: pin.SE3, t: float, twist: Sequence[float]) -> ConstraintRow:
        """The terms of :meth:`evaluate` as Python floats (one step's cost; ``twist``: 6
        floats, ``[linear; angular]``, m/s and rad/s, not checked here). With the unit
        axis ``n``: ``e = P d = d - (n.d) n``, ``P v = v - (n.v) n``.

        Raises:
            ConstraintError: the end-effector origin is on the axis.
        """
        vx, vy, vz = twist[0], twist[1], twist[2]
        px, py, pz = placement.translation.tolist()
        ox, oy, oz = self._point_tuple
        dx, dy, dz = px - ox, py - oy, pz - oz
        nx, ny, nz = self._axis_tuple
        nd = nx * dx + ny * dy + nz * dz
        ex, ey, ez = dx - nd * nx, dy - nd * ny, dz - nd * nz
        rho = math.sqrt(ex * ex + ey * ey + ez * ez)
        if rho <= 1e-12 * self._radius:
            self._raise_on_axis(rho)
        sign = self._sign
        s = sign / rho
        uv = (ex * vx + ey * vy + ez * vz) / rho
        nv = nx * vx + ny * vy + nz * vz
        qx, qy, qz = vx - nv * nx, vy - nv * ny, vz - nv * nz  # P v
        return ConstraintRow(
            sign * (rho - self._radius),
            (s * ex, s * ey, s * ez, 0.0, 0.0, 0.0),
            0.0,
            sign * (qx * qx + qy * qy + qz * qz - uv * uv) / rho,
        )

    def __repr__(self) -> str:
        return (
            f"Cylinder(point={self._point.tolist()}, axis={self._axis.tolist()}, "
            f"radius={self._radius!r}, side={self._side!r})"
        )
