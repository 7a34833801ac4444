"""The built-in constraints as programs of the compiled kernel (internal; issue 11).

:func:`encode` writes a :class:`~motionforce.constraints.base.Constraint` as the flat
float64 "program" that ``motionforce/_ext/constraints.hpp`` parses (prefix order:
``[code, n_params, params..., children...]``), or returns None for a constraint the kernel
does not know (a user subclass, a :class:`~motionforce.constraints.FunctionConstraint`, a
:class:`~motionforce.constraints.Moving` on one of those): the kernel then calls the
Python constraint back for its terms. The codes mirror ``mf::Code`` in the header.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validation import FloatArray

__all__ = ["encode"]

PLANE, SPHERE, CYLINDER, CIRCLE, AXIS_ALIGNMENT, FIXED_ORIENTATION, STACK, MOVING = range(1, 9)


def _node(code: int, params: Any) -> list[float]:
    p = [float(x) for x in np.ravel(np.asarray(params, dtype=float))]
    return [float(code), float(len(p)), *p]


def _encode(c: Any) -> list[float] | None:
    from .constraints import Plane, Stack

    kind = type(c)
    if kind is Plane:
        n = c.normal
        return _node(PLANE, [float(n @ c.point), *n])
    if isinstance(c, Stack) and kind.__module__.startswith("motionforce."):
        out = _node(STACK, [len(c.constraints)])
        for child in c.constraints:
            sub = _encode(child)
            if sub is None:
                return None
            out += sub
        return out
    return None


def encode(constraint: Any) -> FloatArray | None:
    """The kernel's program of ``constraint``, or None when the kernel does not know it."""
    prog = _encode(constraint)
    return None if prog is None else np.array(prog, dtype=float)
