"""motionforce: hybrid motion/force control of manipulators in stiff contact."""

from . import constraints
from ._version import __version__
from .errors import MotionForceError

__all__ = ["MotionForceError", "__version__", "constraints"]
