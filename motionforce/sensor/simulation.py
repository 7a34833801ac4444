"""A simulated force/torque sensor in a sampled loop: noise, delay, sampling rate, faults.

:class:`SensorSimulator` sits between a plant and the controller. At every control period::

    q, v = plant.state()
    reading = sim.read(plant.time, q, plant.contact_wrench())     # what the sensor outputs
    w = sensor.wrench(sensor.pose(q), reading)                    # compensated: omega_c (6,)
    tau = controller.compute(plant.time, q, v, w[robot.workspace_rows])
    plant.advance(tau, T)

``plant.contact_wrench()`` is the true ``omega_c`` (:mod:`motionforce.plants.base`);
``sim`` turns it into the reading of the *true* sensor (eqn S.1 of
:mod:`motionforce.sensor.model`: its tool, bias, sign and frame) and ``sensor`` is the
model the controller believes (for instance a :class:`~motionforce.sensor.Calibration`'s).
A :class:`~motionforce.RobotState` the loop has already updated can replace ``q`` in both
calls.

Timing. The sensor samples at ``t0 + k / rate`` (``t0``: the first call; ``rate=None``:
at every call) and holds its output between samples (zero-order hold). Each sample is the
static reading of the truth at that call plus Gaussian noise (std per axis, seeded), and
the output is the sample taken ``delay`` samples earlier (the first sample until the delay
line has filled). A loop faster than the sensor therefore reads the same value for several
periods; a sensor faster than the loop advances its delay line by the samples elapsed.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import FloatArray, as_int, as_positive, as_real, as_vector
from ..errors import SensorError
from ..robot import RobotState
from .model import ForceTorqueSensor, _as_offset

__all__ = ["SensorSimulator"]


class SensorSimulator:
    """The true sensor of a simulation (see the module docstring).

    Args:
        sensor: the true sensor (frame, tool, bias, sign, offset).
        rate: sampling rate, Hz (``None``: a new sample at every :meth:`read`).
        delay: output delay, whole samples, ``>= 0``.
        noise: standard deviation per axis, ``(force, torque)`` (N, N m) or 6 values;
            default none.
        seed: seed of the noise generator (an int, or a ``numpy.random.Generator``).
        flip_sign: fault: the sensor reads with the opposite of ``sensor.sign``.
        frame_error: fault: the sensor frame is rotated by this rotation (3x3, or a
            ``pinocchio.SE3`` which may also shift it) from where ``sensor`` says.

    Raises:
        SensorError: an argument out of its range (the message names it and the fix).
    """

    def __init__(
        self,
        sensor: ForceTorqueSensor,
        *,
        rate: float | None = None,
        delay: int = 0,
        noise: npt.ArrayLike | None = None,
        seed: int | np.random.Generator | None = 0,
        flip_sign: bool = False,
        frame_error: pin.SE3 | npt.ArrayLike | None = None,
    ) -> None:
        if not isinstance(sensor, ForceTorqueSensor):
            raise SensorError(
                f"sensor must be a motionforce.sensor.ForceTorqueSensor, got "
                f"{type(sensor).__name__}; build it with ForceTorqueSensor(robot, frame)."
            )
        self._rate = (
            None
            if rate is None
            else as_positive(rate, "rate", error=SensorError, unit="Hz", example="1000")
        )
        self._delay = as_int(
            delay, "delay", error=SensorError, what="whole sensor samples", example=1
        )
        self._std = np.zeros(6) if noise is None else _noise(noise)
        if isinstance(seed, np.random.Generator):
            self._rng = seed
        elif seed is None or (isinstance(seed, int) and not isinstance(seed, bool)):
            self._rng = np.random.default_rng(seed)
        else:
            raise SensorError(
                f"seed must be an int, None or a numpy.random.Generator, got {seed!r}; pass "
                "e.g. seed=0 for reproducible noise."
            )
        if not isinstance(flip_sign, (bool, np.bool_)):
            raise SensorError(f"flip_sign must be True or False, got {flip_sign!r}.")
        true = sensor
        if flip_sign:
            true = true.replace(sign=-true.sign)
        if frame_error is not None:
            true = true.replace(offset=sensor.offset * _as_offset(frame_error, "frame_error"))
        self._nominal = sensor
        self._sensor = true
        self.reset()

    @property
    def sensor(self) -> ForceTorqueSensor:
        """The sensor as simulated (with the faults applied)."""
        return self._sensor

    @property
    def rate(self) -> float | None:
        return self._rate

    @property
    def delay(self) -> int:
        return self._delay

    @property
    def noise(self) -> FloatArray:
        """Standard deviation per axis (6,), N and N m."""
        return self._std.copy()

    @property
    def samples(self) -> int:
        """Number of samples taken since the last :meth:`reset`."""
        return self._count

    def reset(self) -> None:
        """Forget the samples and the start time (the noise generator runs on)."""
        self._line: deque[FloatArray] = deque(maxlen=self._delay + 1)
        self._t0: float | None = None
        self._t_last = -math.inf
        self._index = -1
        self._count = 0
        self._output = np.zeros(6)

    def read(
        self,
        t: float,
        state: RobotState | npt.ArrayLike,
        omega_c: npt.ArrayLike | None,
    ) -> FloatArray:
        """The sensor's output at time ``t``: a new sample when one is due, else the held one.

        Args:
            t: time, s, non-decreasing from call to call.
            state: an updated :class:`~motionforce.RobotState` or ``q`` (nq,): the pose.
            omega_c: the true wrench the end-effector exerts on the surface, (6,) or the
                workspace components (k,), or ``None`` (no contact).

        Returns:
            the reading (6,), N and N m, sensor axes (a copy).
        """
        t = as_real(t, "t", error=SensorError, expected="(the time in seconds)")
        if t < self._t_last:
            raise SensorError(
                f"t={t!r} s is before the previous read at t={self._t_last!r} s: the time must "
                "not decrease. Call reset() to start again."
            )
        self._t_last = t
        if self._t0 is None:
            self._t0 = t
        due = 1 if self._rate is None else 0
        if self._rate is not None:
            index = math.floor((t - self._t0) * self._rate + 1e-9)
            due = index - self._index
            if due > 0:
                self._index = index
        elif self._index < 0:
            self._index = 0
        if due > 0:
            sensor = self._sensor
            clean = sensor.reading(sensor.pose(state), omega_c)
            if not self._line:
                first = clean + self._std * self._rng.standard_normal(6)
                self._line.extend([first] * self._delay)
                self._line.append(first)
                due -= 1
                self._count += 1
            for _ in range(min(due, self._delay + 1)):
                self._line.append(clean + self._std * self._rng.standard_normal(6))
            self._count += due
            self._output = self._line[0]
        return self._output.copy()

    def __repr__(self) -> str:
        faults = []
        if self._sensor.sign != self._nominal.sign:
            faults.append("flipped sign")
        if self._sensor.mounting != self._nominal.mounting:
            faults.append("frame error")
        return (
            f"SensorSimulator({self._sensor!r}, rate={self._rate}, delay={self._delay}, "
            f"noise={self._std.tolist()}{', faults: ' + ', '.join(faults) if faults else ''})"
        )


def _noise(noise: npt.ArrayLike) -> FloatArray:
    size = int(np.size(noise)) if np.ndim(noise) == 1 else -1
    if size == 2:
        pair = as_vector(noise, 2, "noise", error=SensorError)
        std = np.repeat(pair, 3)
    else:
        std = as_vector(
            noise,
            6,
            "noise",
            error=SensorError,
            hint="Pass (force_std, torque_std), e.g. noise=(0.05, 0.0025), or 6 values.",
        ).copy()
    if np.any(std < 0.0):
        raise SensorError(
            f"noise standard deviations must be >= 0, got {std.tolist()}. Pass e.g. "
            "noise=(0.05, 0.0025) (N, N m)."
        )
    return std
