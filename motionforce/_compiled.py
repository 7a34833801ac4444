"""Loader of the optional compiled kernel (``motionforce._cstep``, issue 11).

The extension is built at install time when a C++ compiler is available (``setup.py``) and
used by :class:`~motionforce.MotionForceController` (``compute()``, ``evaluate()``, hence
both Simulator modes) for every controller with a constraint, except the options it
declines (a model-based friction feed-forward, the velocity governor,
``surface_motion_terms=False``; see ``MotionForceController``'s ``compiled``). It is used
only when it was compiled against the ``pin`` release imported now (the libraries carry no
ABI version). Where it cannot be used the controller runs its Python law, the reference
implementation, and :func:`warn_unavailable` says why, once per process. Set
``MOTIONFORCE_NO_COMPILED=1`` to always use the Python law (no warning then).
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import pinocchio as pin

from .errors import CompiledKernelWarning

__all__ = ["compiled_step_module", "unavailable_reason", "warn_unavailable"]

_MODULE: Any = None
_LOADED = False
_WHY: str | None = None
_WARNED = False


def _load() -> None:
    global _MODULE, _LOADED, _WHY
    _LOADED = True
    try:
        from . import _cstep  # type: ignore[attr-defined]
    except ImportError as exc:
        _MODULE = None
        _WHY = (
            f"motionforce._cstep is not built ({exc}): the package was installed without a "
            "C++ compiler, or its build failed. Reinstall with g++ (Debian: apt install g++) "
            "to get the compiled kernel: pip install --force-reinstall --no-deps motionforce"
        )
    else:
        if _cstep.PIN_VERSION == pin.__version__:
            _MODULE = _cstep
        else:
            _MODULE = None
            _WHY = (
                f"motionforce._cstep was built against pin {_cstep.PIN_VERSION} but pin "
                f"{pin.__version__} is installed (the C++ layouts may differ). Reinstall "
                "motionforce to rebuild it: pip install --force-reinstall --no-deps motionforce"
            )


def compiled_step_module() -> Any | None:
    """The ``motionforce._cstep`` module, or None when absent, disabled or built for another
    ``pin`` release."""
    if os.environ.get("MOTIONFORCE_NO_COMPILED"):
        return None
    if not _LOADED:
        _load()
    return _MODULE


def unavailable_reason() -> str | None:
    """Why the compiled kernel cannot be used (None: it can, or it is disabled on purpose
    with ``MOTIONFORCE_NO_COMPILED``)."""
    if compiled_step_module() is not None or os.environ.get("MOTIONFORCE_NO_COMPILED"):
        return None
    return _WHY


def warn_unavailable(stacklevel: int = 3) -> None:
    """Issue :class:`~motionforce.errors.CompiledKernelWarning` with the reason, once."""
    global _WARNED
    why = unavailable_reason()
    if why is None or _WARNED:
        return
    _WARNED = True
    warnings.warn(
        why + " The controllers run the Python law (the same results, slower).",
        CompiledKernelWarning,
        stacklevel=stacklevel,
    )
