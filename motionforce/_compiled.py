"""Loader of the optional compiled control step (``motionforce._cstep``).

The extension is built at install time when a C++ compiler is available (``setup.py``) and
used by :meth:`MotionForceController.compute` for the case it covers (a :class:`Plane`,
6-D workspace, ``nq == nv``, :class:`ConstraintForce`, scalar ``K_F``, no force integral,
no torque limits, ``friction`` ``"measured"`` or None; it declines every other option).
It is used only when it was compiled against the ``pin`` release imported now (the
libraries carry no ABI version). Set ``MOTIONFORCE_NO_COMPILED=1`` to always use the Python
step, which is the reference implementation.
"""

from __future__ import annotations

import os
from typing import Any

import pinocchio as pin

__all__ = ["compiled_step_module"]

_MODULE: Any = None
_LOADED = False


def compiled_step_module() -> Any | None:
    """The ``motionforce._cstep`` module, or None when absent, disabled or built for another
    ``pin`` release."""
    global _MODULE, _LOADED
    if os.environ.get("MOTIONFORCE_NO_COMPILED"):
        return None
    if not _LOADED:
        _LOADED = True
        try:
            from . import _cstep  # type: ignore[attr-defined]
        except ImportError:
            _MODULE = None
        else:
            _MODULE = _cstep if _cstep.PIN_VERSION == pin.__version__ else None
    return _MODULE
