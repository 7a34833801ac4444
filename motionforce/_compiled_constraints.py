"""The built-in constraints as programs of the compiled kernel (internal; issue 11).

:func:`encode` writes a :class:`~motionforce.constraints.base.Constraint` as the flat
float64 "program" that ``motionforce/_ext/constraints.hpp`` parses (prefix order:
``[code, n_params, params..., children...]``), or returns None for a constraint the kernel
does not know (a user subclass, a :class:`~motionforce.constraints.FunctionConstraint`, a
:class:`~motionforce.constraints.Moving` on one of those or on a
:class:`~motionforce.constraints.FunctionMotion`): the kernel then calls the Python
constraint back for its terms. A :class:`~motionforce.constraints.SymbolicConstraint` is
encoded as the addresses of its C code (its ``compiled_terms()``, built on first use);
when that cannot be built (no C compiler, a failed build), encode() returns None and warns
once per reason (:class:`~motionforce.errors.CompilationWarning`). The codes and the order
of the params mirror ``mf::Code`` and ``mf::MotionCode`` in the header, which documents
them.

Only the exact built-in classes are encoded (``type(c) is Sphere``), so a user subclass
that overrides a method is never replaced by the built-in law; a
:class:`~motionforce.constraints.Stack` is encoded when its class is the package's
(``Stack`` itself or e.g. :class:`~motionforce.constraints.FlatFaceOnPlane`, whose rows
are those of its parts).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ._validation import FloatArray
from .errors import CompilationError, CompilationWarning

__all__ = ["encode"]

PLANE, SPHERE, CYLINDER, CIRCLE, AXIS_ALIGNMENT, FIXED_ORIENTATION, STACK, MOVING = range(1, 9)
CASADI = 9
OSCILLATION, ROTATION = 1, 2
_EXACT_ADDRESS = 2**53  # an address below this is exact in a float64

_WARNED: set[str] = set()  # the build failures already reported (once each)


def _symbolic(c: Any) -> list[float] | None:
    """``[CASADI, 4, m, stationary, function, work]`` of a SymbolicConstraint, or None
    (warning once per reason) when its C code cannot be built."""
    try:
        compiled = c.compiled_terms()
        addresses = (compiled.function, compiled.work)
        if not all(0 < a < _EXACT_ADDRESS for a in addresses):
            raise CompilationError(
                f"the C function addresses {addresses} do not fit exactly in a float64"
            )
    except CompilationError as exc:
        reason = str(exc)
        if reason not in _WARNED:
            _WARNED.add(reason)
            warnings.warn(
                f"SymbolicConstraint {c.name}: {reason}. The compiled controller calls the "
                "constraint back in Python for its terms each step (same results, slower); "
                "install a C compiler to compile them.",
                CompilationWarning,
                stacklevel=4,
            )
        return None
    return _node(CASADI, [c.dim, float(c.is_stationary), *(float(a) for a in addresses)])


def _node(code: int, params: Any) -> list[float]:
    p = [float(x) for x in np.ravel(np.asarray(params, dtype=float))]
    return [float(code), float(len(p)), *p]


def _motion(motion: Any) -> list[float] | None:
    """``[motion code, motion params...]`` of a built-in motion, or None."""
    from .constraints import Oscillation, Rotation

    kind = type(motion)
    if kind is Oscillation:
        return [
            float(OSCILLATION),
            *motion.direction,
            motion.amplitude,
            motion.angular_frequency,
            motion.phase,
        ]
    if kind is Rotation:
        return [float(ROTATION), *motion.axis, *motion.point, motion.rate]
    return None


def _encode(c: Any) -> list[float] | None:
    from .constraints import (
        AxisAlignment,
        Circle,
        Cylinder,
        FixedOrientation,
        Moving,
        Plane,
        Sphere,
        Stack,
        SymbolicConstraint,
    )

    kind = type(c)
    if kind is Plane:
        n = c.normal
        return _node(PLANE, [float(n @ c.point), *n])
    if kind is Sphere:
        sign = 1.0 if c.side == "outside" else -1.0
        return _node(SPHERE, [*c.center, c.radius, sign])
    if kind is Cylinder:
        sign = 1.0 if c.side == "outside" else -1.0
        return _node(CYLINDER, [*c.point, *c.axis, c.radius, sign])
    if kind is Circle:
        sign = 1.0 if c.side == "inside" else -1.0
        return _node(CIRCLE, [*c.center, c.radius, sign, *c.axes])
    if kind is AxisAlignment:
        t1, t2 = c.basis
        return _node(AXIS_ALIGNMENT, [*c.tool_axis, *t1, *t2])
    if kind is FixedOrientation:
        return _node(FIXED_ORIENTATION, c.rotation)  # row-major
    if kind is SymbolicConstraint:
        return _symbolic(c)
    if isinstance(c, Stack) and kind.__module__.startswith("motionforce."):
        out = _node(STACK, [len(c.constraints)])
        for child in c.constraints:
            sub = _encode(child)
            if sub is None:
                return None
            out += sub
        return out
    if kind is Moving:
        motion = _motion(c.motion)
        inner = _encode(c.constraint)
        if motion is None or inner is None:
            return None
        return _node(MOVING, motion) + inner
    return None


def encode(constraint: Any) -> FloatArray | None:
    """The kernel's program of ``constraint``, or None when the kernel does not know it."""
    prog = _encode(constraint)
    return None if prog is None else np.array(prog, dtype=float)
