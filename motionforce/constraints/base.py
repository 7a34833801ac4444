"""The contact-constraint interface ``h(chi, t) = 0`` (eqns 3.1, 3.1').

A constraint knows nothing about robots: it is a function of the end-effector placement
``chi`` (a :class:`pinocchio.SE3`, world frame) and of time ``t`` (s), with values in
``R^m``. See :mod:`motionforce.conventions` for frames and units.

Derivatives are taken along the ``LOCAL_WORLD_ALIGNED`` twist ``nu = [pdot; omega]``:
the placement moves as ``p(s) = p + s pdot``, ``R(s) = exp(s [omega]x) R`` (angular
velocity in world axes). With that,

* ``G = dh/dchi`` (m x 6) and ``h_t = dh/dt`` (m) give ``hdot = G nu + h_t``;
* the drift ``c(chi, nu, t)`` (m) gives ``hddot = G nudot + c`` for the classical
  acceleration ``nudot = [pddot; omegadot]``. Equivalently
  ``c = d^2/ds^2 h(p + s pdot, exp(s [omega]x) R, t + s)`` at ``s = 0``: the curvature of
  ``h`` along ``nu``, the cross term ``2 dG/dt nu`` and ``h_tt``.

Sign convention of surfaces: a surface row ``h_i`` is positive on the free-space side
(where the tool is) and zero on the surface, so its gradient points out of the surface.
The end-effector pressing on the surface exerts ``omega_c = G' lambda`` with
``lambda_i < 0`` on such a row; its pressing (normal) force is ``-lambda_i`` scaled by the
row's gradient norm. Rows flagged in :attr:`Constraint.unilateral` are such surface rows;
the others (orientation rows) can carry either sign.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

FloatArray = npt.NDArray[np.float64]

__all__ = ["Constraint", "ConstraintRow", "ConstraintTerms"]


@dataclass(slots=True)
class ConstraintTerms:
    """All terms of a constraint at one placement, time and twist.

    A plain record (not frozen, for speed in the control loop): treat it as read-only;
    built-in constraints may return shared read-only arrays (e.g. a constant ``G``).

    Attributes:
        h: value ``h(chi, t)``, shape (m,).
        G: ``dh/dchi`` w.r.t. the ``LOCAL_WORLD_ALIGNED`` twist, shape (m, 6).
        h_t: partial time derivative ``dh/dt``, shape (m,) (zero for a fixed surface).
        drift: ``hddot - G nudot`` along the twist, shape (m,).
    """

    h: FloatArray
    G: FloatArray
    h_t: FloatArray
    drift: FloatArray


class ConstraintRow(NamedTuple):
    """The terms of a one-equation constraint (``m = 1``) as Python floats: what
    :class:`ConstraintTerms` holds, without arrays (the ``row_terms`` method of the
    built-in :class:`~motionforce.constraints.Plane`,
    :class:`~motionforce.constraints.Sphere` and :class:`~motionforce.constraints.Cylinder`,
    which the Python law's ``m = 1`` step reads).

    The fields are ``h``, the value (m); ``G``, ``dh/dchi`` along the
    ``LOCAL_WORLD_ALIGNED`` twist, 6 floats ``[linear; angular]``; ``h_t = dh/dt`` (m/s);
    and ``drift = hddot - G nudot`` (m/s^2).
    """

    h: float
    G: tuple[float, float, float, float, float, float]
    h_t: float
    drift: float


class Constraint(ABC):
    """Base class of contact constraints ``h(chi, t) = 0`` with ``m = dim`` equations.

    Subclasses implement :meth:`value`, :meth:`jacobian`, :meth:`drift` and, for moving
    surfaces, :meth:`time_derivative`; they may override :meth:`evaluate` to share work.
    """

    @property
    @abstractmethod
    def dim(self) -> int:
        """Number of scalar equations ``m``."""

    @property
    def unilateral(self) -> tuple[bool, ...]:
        """Per row: True for a surface row (pressing means ``lambda_i < 0``)."""
        return (True,) * self.dim

    @property
    def is_stationary(self) -> bool:
        """True when ``h`` does not depend on time (``h_t = 0``)."""
        return True

    @abstractmethod
    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        """``h(chi, t)``, shape (m,)."""

    @abstractmethod
    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        """``G = dh/dchi`` (m x 6) w.r.t. the ``LOCAL_WORLD_ALIGNED`` twist ``[pdot; omega]``."""

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        """Partial ``h_t = dh/dt`` at fixed placement, shape (m,). Zero unless overridden."""
        return np.zeros(self.dim)

    @abstractmethod
    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        """Second-order term ``c`` with ``hddot = G nudot + c`` (see the module docstring)."""

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        """All terms at once (one call per controller step)."""
        return ConstraintTerms(
            h=self.value(placement, t),
            G=self.jacobian(placement, t),
            h_t=self.time_derivative(placement, t),
            drift=self.drift(placement, t, twist),
        )
