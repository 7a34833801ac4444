"""Several constraints imposed together: ``h = [h_1; h_2; ...]`` (eqn 3.1, ``i = 1..m``).

Frames and units follow :mod:`motionforce.conventions`; the derivative conventions
(``G``, ``h_t``, drift) are those of :mod:`motionforce.constraints.base`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import ConstraintError
from .base import Constraint, ConstraintTerms, FloatArray

__all__ = ["Stack"]


class Stack(Constraint):
    """The rows of several constraints, concatenated in the order given.

    ``dim`` is the sum of the parts' dims, ``G`` their ``G`` stacked vertically
    (``sum m_i`` x 6), ``unilateral`` their flags concatenated, and the stack is stationary
    when every part is. Whether the stacked rows are independent (``G`` of full row rank)
    is the caller's business: two parallel planes, for instance, are not.

    Args:
        *constraints: one or more :class:`~motionforce.constraints.base.Constraint`.

    Raises:
        ConstraintError: no constraint given, or an argument that is not a ``Constraint``.
    """

    def __init__(self, *constraints: Constraint) -> None:
        if not constraints:
            raise ConstraintError(
                "Stack needs at least one constraint, got none; e.g. Stack(Plane(...), "
                "AxisAlignment(...))."
            )
        for k, c in enumerate(constraints):
            if not isinstance(c, Constraint):
                raise ConstraintError(
                    f"Stack argument {k} must be a Constraint, got {type(c).__name__} "
                    f"({c!r}); pass the constraints themselves, not a list of them "
                    "(use Stack(*constraints))."
                )
        self._parts = tuple(constraints)
        self._dim = sum(c.dim for c in self._parts)
        self._unilateral = tuple(flag for c in self._parts for flag in c.unilateral)
        self._stationary = all(c.is_stationary for c in self._parts)

    @property
    def constraints(self) -> tuple[Constraint, ...]:
        """The stacked constraints, in row order."""
        return self._parts

    @property
    def dim(self) -> int:
        return self._dim

    @property
    def unilateral(self) -> tuple[bool, ...]:
        return self._unilateral

    @property
    def is_stationary(self) -> bool:
        return self._stationary

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return np.concatenate([c.value(placement, t) for c in self._parts])

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return np.vstack([c.jacobian(placement, t) for c in self._parts])

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return np.concatenate([c.time_derivative(placement, t) for c in self._parts])

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return np.concatenate([c.drift(placement, t, twist) for c in self._parts])

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        terms = [c.evaluate(placement, t, twist) for c in self._parts]
        return ConstraintTerms(
            h=np.concatenate([k.h for k in terms]),
            G=np.concatenate([k.G for k in terms]),
            h_t=np.concatenate([k.h_t for k in terms]),
            drift=np.concatenate([k.drift for k in terms]),
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(repr(c) for c in self._parts)})"
