"""A fixed plane ``h(chi) = n . (p - p0) = 0`` (eqn 3.1), one equation.

Frames and units follow :mod:`motionforce.conventions`; the derivative conventions
(``G``, ``h_t``, drift) are those of :mod:`motionforce.constraints.base`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_vector
from ..errors import ConstraintError
from .base import Constraint, ConstraintRow, ConstraintTerms, FloatArray

__all__ = ["Plane"]

_ZERO1 = np.zeros(1)
_ZERO1.flags.writeable = False


class Plane(Constraint):
    """The end-effector origin on a plane: ``h = n . (p - p0)`` (m), ``m = 1`` (eqn 3.1).

    Args:
        point: a point ``p0`` of the plane, world frame (m), shape (3,).
        normal: the plane normal, world frame, shape (3,); normalised here. It must point
            OUT of the surface, into free space (towards the tool): ``h > 0`` on that side.

    Terms (``p`` is the end-effector origin, world frame):
        ``h = n . (p - p0)`` (m); ``G = [n', 0 0 0]`` (1 x 6); ``h_t = 0``; drift ``= 0``
        (a plane has no curvature).

    Raises:
        ConstraintError: if ``normal`` is (numerically) zero.
        ShapeError, NonFiniteError: if ``point`` or ``normal`` is not a finite 3-vector.
    """

    def __init__(self, point: npt.ArrayLike, normal: npt.ArrayLike) -> None:
        p0 = as_vector(point, 3, "Plane point")
        n = as_vector(normal, 3, "Plane normal")
        norm = float(np.sqrt(n @ n))
        if norm < 1e-12:
            raise ConstraintError(
                f"Plane normal must be a non-zero vector, got {n.tolist()} (norm {norm:.3g}); "
                "pass the direction pointing out of the surface into free space, e.g. (0, 0, 1)."
            )
        self._point = p0
        self._normal = n / norm
        self._offset = float(self._normal @ p0)
        self._G = np.zeros((1, 6))
        self._G[0, :3] = self._normal
        self._G_ro = self._G.view()
        self._G_ro.flags.writeable = False
        nx, ny, nz = self._normal.tolist()
        self._n_tuple = (nx, ny, nz)
        self._g6 = (nx, ny, nz, 0.0, 0.0, 0.0)

    @property
    def point(self) -> FloatArray:
        """The point ``p0`` of the plane given at construction (m, world frame), shape (3,)."""
        return self._point.copy()

    @property
    def normal(self) -> FloatArray:
        """The unit normal ``n`` (world frame, pointing into free space), shape (3,)."""
        return self._normal.copy()

    @property
    def dim(self) -> int:
        return 1

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return np.array([float(self._normal.dot(placement.translation)) - self._offset])

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._G.copy()

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        as_vector(twist, 6, "twist")
        return np.zeros(1)

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        as_vector(twist, 6, "twist")
        # G, h_t and the drift are constant: shared read-only arrays, no allocation per step
        return ConstraintTerms(h=self.value(placement, t), G=self._G_ro, h_t=_ZERO1, drift=_ZERO1)

    def row_terms(self, placement: pin.SE3, t: float, twist: Sequence[float]) -> ConstraintRow:
        """The terms of :meth:`evaluate` as Python floats (``twist`` is not read: a plane's
        ``G`` is constant and its drift zero)."""
        px, py, pz = placement.translation.tolist()
        nx, ny, nz = self._n_tuple
        return ConstraintRow(nx * px + ny * py + nz * pz - self._offset, self._g6, 0.0, 0.0)

    def __repr__(self) -> str:
        return f"Plane(point={self._point.tolist()}, normal={self._normal.tolist()})"
