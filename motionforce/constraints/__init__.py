"""Contact constraints ``h(chi, t) = 0`` (eqns 3.1, 3.1'): one surface per module.

See :mod:`motionforce.constraints.base` for the interface and the definitions of ``G``,
``h_t`` and the drift, and :mod:`motionforce.conventions` for frames and units.
"""

from ..errors import DerivativeCheckError
from .base import Constraint, ConstraintRow, ConstraintTerms
from .check import DerivativeCheck, check_derivatives
from .circle import Circle
from .cylinder import Cylinder
from .function import FunctionConstraint
from .motion import FunctionMotion, Oscillation, RigidMotion, Rotation
from .moving import Moving
from .orientation import AxisAlignment, FixedOrientation, FlatFaceOnPlane
from .plane import Plane
from .sphere import Sphere
from .stack import Stack
from .symbolic import CompiledTerms, SymbolicConstraint

__all__ = [
    "AxisAlignment",
    "Circle",
    "CompiledTerms",
    "Constraint",
    "ConstraintRow",
    "ConstraintTerms",
    "Cylinder",
    "DerivativeCheck",
    "DerivativeCheckError",
    "FixedOrientation",
    "FlatFaceOnPlane",
    "FunctionConstraint",
    "FunctionMotion",
    "Moving",
    "Oscillation",
    "Plane",
    "RigidMotion",
    "Rotation",
    "Sphere",
    "Stack",
    "SymbolicConstraint",
    "check_derivatives",
]
