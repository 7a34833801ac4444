"""Contact constraints ``h(chi, t) = 0`` (eqns 3.1, 3.1'): one surface per module."""

from .base import Constraint, ConstraintTerms

__all__ = ["Constraint", "ConstraintTerms"]
