"""A six-axis force/torque sensor: its model, its calibration and its simulation.

* :mod:`~motionforce.sensor.model`: :class:`ForceTorqueSensor` on any frame of the URDF,
  carrying a :class:`Tool`; the reading of a static tool (eqn S.1) and its compensation into
  ``omega_c`` at the end-effector, ``LOCAL_WORLD_ALIGNED`` (eqn S.2); the sign convention.
* :mod:`~motionforce.sensor.calibration`: :func:`calibrate` identifies the bias, the tool mass
  and the centre of mass from static poses (eqns S.3-S.4).
* :mod:`~motionforce.sensor.simulation`: :class:`SensorSimulator`, the true sensor of a
  sampled loop (noise, delay, sampling rate, a flipped sign or a frame error).

The documentation page ``docs/sensor.md`` shows the loop.
"""

from .calibration import Calibration, calibrate
from .model import ForceTorqueSensor, SensorPose, Tool
from .simulation import SensorSimulator

__all__ = [
    "Calibration",
    "ForceTorqueSensor",
    "SensorPose",
    "SensorSimulator",
    "Tool",
    "calibrate",
]
