"""Identify a force/torque sensor's bias and its tool's mass and centre of mass.

The standard static procedure: hold the arm still at ``N >= 3`` poses without contact, read
the sensor (averaged over a dwell, to beat the noise down), and solve by linear least
squares the reading model of :mod:`motionforce.sensor.model` with ``omega_c = 0``. At pose
``i``, with ``g_i = R_s,i' g`` the gravity in sensor axes and ``s`` the sensor's sign::

    f_i = s m g_i + b_F                  =  [s g_i | I] [m; b_F]               (eqn S.3)
    t_i = s (m c) x g_i + b_T            =  [-s [g_i]x | I] [m c; b_T]          (eqn S.4)

The force rows (4 unknowns) and the torque rows (6 unknowns) are two independent linear
least-squares problems; ``c = (m c) / m``.

Identifiability. ``m`` and ``b_F`` separate when gravity takes at least two directions in the
sensor frame; ``m c`` and ``b_T`` when those directions do not all lie on one line (the
torque of gravity about ``g_i`` is zero, so the centre of mass along a single gravity
direction is invisible). Rotating the sensor only about the vertical axis moves nothing;
tilting it about two different horizontal axes identifies everything. The best set of 6
puts gravity along ``+-x, +-y, +-z`` of the sensor frame: the columns are then orthogonal
(both condition numbers 1.0) and each bias component's error is the reading
noise divided by ``sqrt(N)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .._validation import FloatArray, as_array, as_positive
from ..errors import CalibrationError, MotionForceError
from ..robot import RobotState
from .model import ForceTorqueSensor, SensorPose, Tool

__all__ = ["Calibration", "calibrate"]

_FIX = (
    "Add poses that tilt the sensor about two different horizontal axes (e.g. by +-90 deg "
    "about its x and its y axis); the 6 poses with gravity along +-x, +-y, +-z of the sensor "
    "frame condition best."
)


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` identified, and how well.

    Attributes:
        sensor: the input sensor with the identified ``tool`` and ``bias`` (use it to
            compensate readings: ``cal.sensor.wrench(pose, reading)``).
        tool: identified mass (kg) and centre of mass (m, sensor frame). When the mass is
            not distinguishable from zero (below 3 standard deviations) the centre of mass
            is undefined and set to zeros; the weight is then within the noise.
        bias: identified bias (6,), N and N m, sensor axes.
        residual_force: RMS of the force residuals, N (the readings' force noise, when the
            model holds; much larger for a wrong sensor frame).
        residual_torque: RMS of the torque residuals, N m.
        condition_force: condition number of the column-scaled force design (eqn S.3);
            1 is ideal.
        condition_torque: the same for the torque design (eqn S.4).
        mass_std: standard deviation of the mass estimate from the residuals, kg.
        com_std: standard deviations of the centre of mass (3,), m (first order).
        bias_std: standard deviations of the bias (6,), N and N m.
        poses: the number of poses used.
    """

    sensor: ForceTorqueSensor
    tool: Tool
    bias: FloatArray
    residual_force: float
    residual_torque: float
    condition_force: float
    condition_torque: float
    mass_std: float
    com_std: FloatArray
    bias_std: FloatArray
    poses: int


class _Fit:
    """One linear least-squares block: solution, residual RMS, condition, std."""

    def __init__(self, A: FloatArray, y: FloatArray) -> None:
        scale = np.linalg.norm(A, axis=0)
        scale[scale == 0.0] = 1.0
        As = A / scale
        U, S, Vt = np.linalg.svd(As, full_matrices=False)
        self.condition = float(S[0] / S[-1]) if S[-1] > 0.0 else float("inf")
        self.null = Vt[-1] / scale  # the least-identified direction, unscaled
        self.null /= np.linalg.norm(self.null)
        if not np.isfinite(self.condition):
            return
        xs = Vt.T @ ((U.T @ y) / S)
        self.x = xs / scale
        res = y - A @ self.x
        self.rms = float(np.sqrt(np.mean(res**2)))
        dof = A.shape[0] - A.shape[1]
        sigma2 = float(res @ res) / dof if dof > 0 else 0.0
        cov_s = (Vt.T / S**2) @ Vt  # (As' As)^-1
        self.std = np.sqrt(sigma2 * np.diag(cov_s)) / scale


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def calibrate(
    sensor: ForceTorqueSensor,
    poses: Sequence[SensorPose | npt.ArrayLike],
    readings: npt.ArrayLike,
    *,
    max_condition: float = 1e3,
) -> Calibration:
    """Identify the bias, the tool mass and its centre of mass (eqns S.3-S.4).

    Args:
        sensor: the sensor (its frame, offset and sign are used; its tool and bias are not).
        poses: ``N >= 3`` static poses without contact: each a configuration ``q`` (nq,) or
            a :class:`SensorPose` from ``sensor.pose(state)`` taken at that pose.
        readings: the readings at those poses, (N, 6), N and N m, sensor axes (average the
            readings over a dwell at each pose: the bias error is the noise / sqrt(N)).
        max_condition: the largest condition number accepted for either design (it
            multiplies the noise: the balanced six-pose set has 1.0, six poses tilted by
            3 deg about two axes about 70, turning only about the vertical axis 3e4).

    Returns:
        :class:`Calibration`, whose ``sensor`` compensates with the identified parameters.

    Raises:
        CalibrationError: fewer than 3 poses, readings of another shape, a degenerate pose
            set (the message names the parameters that cannot be identified and the poses
            to add), or a clearly negative mass (the sensor's sign is flipped).
    """
    if not isinstance(sensor, ForceTorqueSensor):
        raise CalibrationError(
            f"sensor must be a motionforce.sensor.ForceTorqueSensor, got "
            f"{type(sensor).__name__}; build it with ForceTorqueSensor(robot, frame)."
        )
    if isinstance(poses, (str, bytes)) or not isinstance(poses, (Sequence, np.ndarray)):
        raise CalibrationError(
            f"poses must be a sequence of configurations q or SensorPose records, got "
            f"{type(poses).__name__}; pass a list, one item per static pose."
        )
    n = len(poses)
    if n < 3:
        raise CalibrationError(f"calibrate needs at least 3 static poses, got {n}. {_FIX}")
    max_condition = as_positive(
        max_condition, "max_condition", error=CalibrationError, example="1e3"
    )
    r = as_array(
        readings,
        (n, 6),
        "readings",
        error=CalibrationError,
        hint=f"Pass one reading [f; t] (6 values) per pose: an array of shape ({n}, 6).",
    )
    g = np.empty((n, 3))
    for i, item in enumerate(poses):
        g[i] = _pose(sensor, item, i).gravity
    s = float(sensor.sign)
    A_f = np.zeros((3 * n, 4))
    A_t = np.zeros((3 * n, 6))
    for i in range(n):
        rows = slice(3 * i, 3 * i + 3)
        A_f[rows, 0] = s * g[i]
        A_f[rows, 1:] = np.eye(3)
        A_t[rows, :3] = -s * _skew(g[i])
        A_t[rows, 3:] = np.eye(3)
    fit_f = _Fit(A_f, r[:, :3].ravel())
    fit_t = _Fit(A_t, r[:, 3:].ravel())
    if not fit_f.condition <= max_condition:
        raise CalibrationError(
            f"the tool mass and the force bias cannot be separated (condition number "
            f"{fit_f.condition:.3g} > max_condition={max_condition:.3g}): gravity has the same "
            f"direction in the sensor frame at all {n} poses (they only rotate the sensor "
            f"about the vertical axis, or do not move it). {_FIX}"
        )
    if not fit_t.condition <= max_condition:
        d = fit_t.null[:3] / (np.linalg.norm(fit_t.null[:3]) or 1.0)
        raise CalibrationError(
            f"the centre of mass along the sensor-frame direction {np.round(d, 3).tolist()} "
            f"cannot be separated from the torque bias (condition number "
            f"{fit_t.condition:.3g} > max_condition={max_condition:.3g}): the gravity "
            f"directions in the sensor frame at the {n} poses lie on one line. {_FIX}"
        )
    m, m_std = float(fit_f.x[0]), float(fit_f.std[0])
    if m < -(3.0 * m_std + 1e-9):
        raise CalibrationError(
            f"the identified tool mass {m:.6g} kg (std {m_std:.2g} kg) is negative: the "
            f"readings carry the opposite sign of sensor.sign={sensor.sign:+d}. Build the sensor "
            f"with sign={-sensor.sign:+d} (or check how it is mounted and wired) and calibrate "
            "again."
        )
    mc, mc_std = fit_t.x[:3], fit_t.std[:3]
    if m > 3.0 * m_std + 1e-12:
        com = mc / m
        com_std = np.sqrt(mc_std**2 + (com * m_std) ** 2) / m
    else:  # the weight is within the noise: no centre of mass to speak of
        m, com, com_std = max(m, 0.0), np.zeros(3), np.full(3, np.inf)
    tool = Tool(mass=m, com=com)
    bias = np.concatenate([fit_f.x[1:], fit_t.x[3:]])
    return Calibration(
        sensor=sensor.replace(tool=tool, bias=bias),
        tool=tool,
        bias=bias,
        residual_force=fit_f.rms,
        residual_torque=fit_t.rms,
        condition_force=fit_f.condition,
        condition_torque=fit_t.condition,
        mass_std=m_std,
        com_std=com_std,
        bias_std=np.concatenate([fit_f.std[1:], fit_t.std[3:]]),
        poses=n,
    )


def _pose(sensor: ForceTorqueSensor, item: Any, i: int) -> SensorPose:
    if isinstance(item, SensorPose):
        if item.mounting != sensor.mounting:
            raise CalibrationError(
                f"poses[{i}] is a SensorPose of a sensor on another frame or mounting offset "
                f"than {sensor.frame!r}; compute it with this sensor's pose(state)."
            )
        return item
    if isinstance(item, RobotState):
        raise CalibrationError(
            f"poses[{i}] is a RobotState: a state is overwritten by its next update, so a list "
            "of them may hold one pose many times. Pass its configuration state.q.copy() or "
            "sensor.pose(state) for each pose."
        )
    try:
        return sensor.pose(item)
    except MotionForceError as exc:
        raise CalibrationError(
            f"poses[{i}] is not a configuration q of the sensor's robot: {exc}"
        ) from None
