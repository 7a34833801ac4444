"""A six-axis force/torque sensor on a frame of the robot: its reading and its compensation.

Frames (:mod:`motionforce.conventions` for the rest):

* ``S``, the sensor frame: a frame of the URDF (:attr:`ForceTorqueSensor.frame`, for example
  the Panda's flange ``"panda_link8"``), composed with a constant mounting ``offset``
  (``pinocchio.SE3``, default identity): ``oMs = oMf(frame) * offset``. ``R_s`` (world from
  ``S``) and ``p_s`` (its origin, world) are its pose. The sensor reads the wrench in ``S``:
  its axes, about its origin.
* ``E``, the robot's end-effector frame (``robot.ee_frame``, the contact point): ``omega_c``
  is the wrench the end-effector exerts ON the surface, at ``p_e``, in world axes
  (``LOCAL_WORLD_ALIGNED``), ``[F; T]``, N and N m.

The tool is the rigid body between the sensor and the contact: mass ``m`` (kg), centre of
mass ``c`` (m, in ``S``), gravity ``g`` the robot model's (world, m/s^2; ``g_s = R_s' g``).

Sign. With ``sign = +1`` the sensor reads the wrench the tool exerts ON the sensor (the load
it carries: ATI's convention, "the wrench applied to the tool side"); ``sign = -1`` reads
the opposite, the wrench the sensor exerts on the tool (MuJoCo's ``force``/``torque``
sensors on a site of the tool body read this way, checked in ``tests/test_sensor_model.py``).
A static tool is in equilibrium
under the sensor's wrench, its weight and the surface's reaction ``-omega_c``, so the tool
exerts on the sensor its weight minus ``omega_c`` (both moved to ``p_s``, ``S`` axes)::

    G(m, c)   = [m g_s; c x m g_s]                                   (the weight)
    X omega_c = [R_s' F; R_s' (T + (p_e - p_s) x F)]                 (omega_c at p_s, S axes)
    r         = sign (G - X omega_c) + b                             (eqn S.1, the reading)
    omega_c   = X^-1 (G - sign (r - b)):                             (eqn S.2, compensation)
        F = R_s u_F,  T = R_s u_T - (p_e - p_s) x F,   u = G - sign (r - b)

``b`` (6,) is the bias (N, N m, ``S`` axes). Pressing a table (normal ``+z``) with 10 N and
no tool, a sensor whose axes are the world's and ``sign = +1`` reads ``f_z = +10 N``: the
table pushes the tool up into the sensor.

A wrong ``sign`` or ``offset`` in the model used for compensation turns a push into a pull
(a flipped sign: ``omega_c`` becomes ``-omega_c + 2 X^-1 G``) or rotates it; the
:class:`~motionforce.sensor.SensorSimulator` simulates both faults, and
:func:`~motionforce.sensor.calibrate` reports a flipped sign as a negative mass and a wrong
frame as a large residual.

Not modelled: the tool's inertial wrench (``-m a_c`` and ``-I alpha - omega x I omega``),
which a moving tool adds to the reading: 0.4 N for 1 kg on a 0.1 m circle at 0.2 m/s.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import ROBOT_HINT, FloatArray, as_array, as_real, as_vector, require_instance
from ..errors import FrameNotFoundError, SensorError
from ..robot import Robot, RobotState

__all__ = ["ForceTorqueSensor", "SensorPose", "Tool"]


@dataclass(frozen=True, eq=False)
class Tool:
    """The rigid tool carried by the sensor (what :func:`calibrate` identifies).

    Attributes:
        mass: kg, ``>= 0``.
        com: centre of mass, m, (3,), in the sensor frame ``S``.

    Compared by identity (``eq=False``: its ``com`` is an array).

    Raises:
        SensorError: a negative or non-finite mass, a ``com`` not of 3 finite numbers.
    """

    mass: float = 0.0
    com: FloatArray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        mass = as_real(
            self.mass,
            "Tool mass",
            error=SensorError,
            expected="(kg, >= 0)",
            hint="Pass the tool's mass in kg, e.g. Tool(mass=0.5, com=(0, 0, 0.05)).",
        )
        if mass < 0.0:
            raise SensorError(
                f"Tool mass must be >= 0 kg, got {mass!r}. Pass the tool's mass in kg, e.g. "
                "Tool(mass=0.5, com=(0, 0, 0.05)); a negative identified mass means a flipped "
                "sensor sign."
            )
        com = as_vector(
            self.com,
            3,
            "Tool com",
            error=SensorError,
            hint="Pass the centre of mass in the sensor frame in m, e.g. com=(0, 0, 0.05).",
        ).copy()
        com.flags.writeable = False
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "com", com)

    @property
    def first_moment(self) -> FloatArray:
        """``m c``, kg m, (3,), sensor frame."""
        return self.mass * self.com


class SensorPose(NamedTuple):
    """Where the sensor and the contact point are at one configuration (a record computed
    once by :meth:`ForceTorqueSensor.pose`, then read by :meth:`~ForceTorqueSensor.reading`
    and :meth:`~ForceTorqueSensor.wrench`).

    Fields:

    - ``rotation``: ``R_s``, world from sensor frame, (3, 3).
    - ``origin``: ``p_s``, sensor origin, world, m, (3,).
    - ``ee_origin``: ``p_e``, end-effector (contact point) origin, world, m, (3,).
    - ``gravity``: ``g_s = R_s' g``, gravity in sensor axes, m/s^2, (3,).
    - ``mounting``: the frame id and offset it was computed for (checked on use).
    """

    rotation: FloatArray
    origin: FloatArray
    ee_origin: FloatArray
    gravity: FloatArray
    mounting: tuple[float, ...]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` of two 3-vectors (``numpy.cross`` costs ~10x more on 3-vectors)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _check_rotation(R: FloatArray, name: str) -> None:
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise SensorError(
            f"{name} must be a rotation matrix (R' R = I, det R = +1), got {R.tolist()}. Build "
            "it with pinocchio.utils.rpyToMatrix(roll, pitch, yaw) or pass a pinocchio.SE3."
        )


def _as_offset(offset: Any, name: str) -> pin.SE3:
    """A mounting offset (``pinocchio.SE3`` or a 3x3 rotation) as a checked ``SE3``."""
    if offset is None:
        return pin.SE3.Identity()
    if isinstance(offset, pin.SE3):
        _check_rotation(np.array(offset.rotation), name)
        return pin.SE3(offset)
    R = as_array(
        offset,
        (3, 3),
        name,
        error=SensorError,
        hint="Pass a pinocchio.SE3 (rotation and translation) or a 3x3 rotation matrix.",
    )
    _check_rotation(R, name)
    return pin.SE3(R, np.zeros(3))


class ForceTorqueSensor:
    """A six-axis force/torque sensor on a frame of ``robot`` (see the module docstring).

    Immutable: :meth:`replace` (or :func:`calibrate`) gives a sensor with other parameters.

    Args:
        robot: the arm; its ``ee_frame`` is the contact point of ``omega_c``, its model's
            gravity the tool's gravity (read once, here).
        frame: the URDF frame the sensor sits on (a link or joint name, e.g. the flange).
        tool: the tool it carries (default: none).
        bias: the reading with no load, (6,), N and N m, sensor axes (default zeros).
        sign: ``+1`` (reads the wrench the tool exerts on it) or ``-1`` (the opposite).
        offset: the sensor frame relative to ``frame``, a ``pinocchio.SE3`` or a 3x3
            rotation (default identity).

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the robot (closest names listed).
        SensorError: a bad bias, sign, offset or tool.
    """

    def __init__(
        self,
        robot: Robot,
        frame: str,
        *,
        tool: Tool | None = None,
        bias: npt.ArrayLike | None = None,
        sign: int = 1,
        offset: pin.SE3 | npt.ArrayLike | None = None,
    ) -> None:
        require_instance(robot, Robot, "robot", error=SensorError, hint=ROBOT_HINT)
        model = robot.model
        if not isinstance(frame, str) or not model.existFrame(frame):
            names = [f.name for f in model.frames]
            close = difflib.get_close_matches(str(frame), names, n=5, cutoff=0.3) or names[-5:]
            raise FrameNotFoundError(
                f"sensor frame {frame!r} is not a frame of {robot.name!r}; closest frame "
                f"names: {close}. Pass the frame the sensor is bolted "
                "to (e.g. the flange)."
            )
        if tool is None:
            tool = Tool()
        elif not isinstance(tool, Tool):
            raise SensorError(
                f"tool must be a motionforce.sensor.Tool, got {type(tool).__name__}; build it "
                "with Tool(mass=..., com=(x, y, z))."
            )
        if isinstance(sign, (bool, np.bool_)) or sign not in (1, -1):
            raise SensorError(
                f"sign must be +1 (the sensor reads the wrench the tool exerts on it) or -1 (the "
                f"wrench it exerts on the tool), got {sign!r}. Pass sign=1 or sign=-1."
            )
        b = np.zeros(6) if bias is None else as_vector(bias, 6, "bias", error=SensorError).copy()
        b.flags.writeable = False
        self._robot = robot
        self._model = model
        self._frame = frame
        self._tool = tool
        self._bias = b
        self._sign = int(sign)
        self._offset = _as_offset(offset, "offset")
        fid = int(model.getFrameId(frame))
        f = model.frames[fid]
        self._joint = int(f.parentJoint)
        self._local = f.placement * self._offset  # sensor frame in its parent joint's frame
        ee = model.frames[robot.ee_frame_id]
        self._ee_joint = int(ee.parentJoint)
        self._ee_local = np.array(ee.placement.translation)
        self._gravity = robot.gravity
        self._first_moment = tool.first_moment
        self._rows = robot.workspace_rows
        self._mounting = (float(fid), *np.array(self._offset.homogeneous).ravel()[:12].tolist())
        self._data = model.createData()

    # ------------------------------------------------------------------ properties
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def frame(self) -> str:
        """The URDF frame the sensor sits on."""
        return self._frame

    @property
    def tool(self) -> Tool:
        return self._tool

    @property
    def bias(self) -> FloatArray:
        """The bias (6,), N and N m, sensor axes (read-only)."""
        return self._bias

    @property
    def sign(self) -> int:
        return self._sign

    @property
    def offset(self) -> pin.SE3:
        """The sensor frame in ``frame`` (a copy)."""
        return pin.SE3(self._offset)

    @property
    def gravity(self) -> FloatArray:
        """World gravity the tool weighs under, m/s^2 (the robot model's at construction)."""
        return self._gravity.copy()

    @property
    def mounting(self) -> tuple[float, ...]:
        """The frame id and offset entries a :class:`SensorPose` records (to check it)."""
        return self._mounting

    def replace(
        self,
        *,
        tool: Tool | None = None,
        bias: npt.ArrayLike | None = None,
        sign: int | None = None,
        offset: pin.SE3 | npt.ArrayLike | None = None,
    ) -> ForceTorqueSensor:
        """A sensor on the same frame with the given parameters changed."""
        return ForceTorqueSensor(
            self._robot,
            self._frame,
            tool=self._tool if tool is None else tool,
            bias=self._bias if bias is None else bias,
            sign=self._sign if sign is None else sign,
            offset=self._offset if offset is None else offset,
        )

    # ------------------------------------------------------------------ pose
    def pose(self, state: RobotState | npt.ArrayLike) -> SensorPose:
        """The sensor's pose and the contact point at one configuration, computed once.

        Args:
            state: a :class:`~motionforce.RobotState` the caller has already updated (its
                joint placements are read, nothing is recomputed), or a configuration ``q``
                (nq,) (forward kinematics runs on the sensor's own ``pinocchio.Data``).

        Raises:
            ShapeError / NonFiniteError: a bad ``q``.
            SensorError: a state of another robot.
        """
        if isinstance(state, RobotState):
            if state.robot.model is not self._model:
                raise SensorError(
                    f"the state belongs to robot {state.robot.name!r}, not to the sensor's "
                    f"robot {self._robot.name!r}; pass a state of robot.create_state()."
                )
            state.q  # noqa: B018 - raises when the state was never updated
            data = state.data
        else:
            model = self._model
            q = as_vector(state, model.nq, "q", hint=f"The robot has nq={model.nq}.")
            data = self._data
            pin.forwardKinematics(model, data, q)
        oMs = data.oMi[self._joint] * self._local  # one SE3 product in Pinocchio
        R = oMs.rotation
        p = oMs.translation
        p_e = data.oMi[self._ee_joint].act(self._ee_local)
        return SensorPose(R, p, p_e, R.T @ self._gravity, self._mounting)

    def _check_pose(self, pose: Any) -> SensorPose:
        if not isinstance(pose, SensorPose):
            raise SensorError(
                f"pose must be a SensorPose, got {type(pose).__name__}; compute it with "
                "pose = sensor.pose(state) (or sensor.pose(q))."
            )
        if pose.mounting != self._mounting:
            raise SensorError(
                "this SensorPose was computed for a sensor on another frame or with another "
                f"mounting offset than {self._frame!r}; compute it with this sensor's pose()."
            )
        return pose

    # ------------------------------------------------------------------ the two directions
    def _weight(self, pose: SensorPose) -> FloatArray:
        """``G = [m g_s; (m c) x g_s]`` (6,), the tool's weight on the sensor."""
        g = pose.gravity
        out = np.empty(6)
        out[:3] = self._tool.mass * g
        out[3:] = _cross(self._first_moment, g)
        return out

    def reading(self, pose: SensorPose, omega_c: npt.ArrayLike | None = None) -> FloatArray:
        """What the sensor reads (eqn S.1) for a static tool pressing with ``omega_c``.

        Args:
            pose: from :meth:`pose`.
            omega_c: the wrench the end-effector exerts on the surface, (6,) or the robot's
                workspace components (k,), ``LOCAL_WORLD_ALIGNED``; ``None`` for no contact.

        Returns:
            the reading ``[f; t]`` (6,), N and N m, sensor axes, about the sensor origin.
        """
        pose = self._check_pose(pose)
        out = self._weight(pose)
        if omega_c is not None:
            w = self._as_wrench(omega_c)
            F = w[:3]
            moved = np.empty((2, 3))  # omega_c moved to p_s, world axes, one row per part
            moved[0] = F
            moved[1] = w[3:] + _cross(pose.ee_origin - pose.origin, F)
            out -= (moved @ pose.rotation).ravel()  # rows R_s' x
        if self._sign < 0:
            out *= -1.0
        out += self._bias
        return out

    def wrench(self, pose: SensorPose, reading: npt.ArrayLike) -> FloatArray:
        """``omega_c`` from a reading (eqn S.2): bias and tool weight removed, moved to the
        end-effector origin, world axes, the package's sign.

        Args:
            pose: from :meth:`pose` at the configuration of the reading.
            reading: ``[f; t]`` (6,), N and N m, sensor axes.

        Returns:
            ``omega_c`` (6,), the wrench the end-effector exerts ON the surface at its frame
            origin, ``LOCAL_WORLD_ALIGNED``; the controller takes its workspace rows,
            ``w[robot.workspace_rows]``.
        """
        pose = self._check_pose(pose)
        r = as_vector(reading, 6, "reading", error=SensorError, hint="A reading is [f; t].")
        u = self._weight(pose)
        u -= float(self._sign) * (r - self._bias)
        out = (u.reshape(2, 3) @ pose.rotation.T).ravel()  # rows R_s u_F, R_s u_T
        out[3:] -= _cross(pose.ee_origin - pose.origin, out[:3])
        return out

    def _as_wrench(self, omega_c: npt.ArrayLike) -> FloatArray:
        rows = self._rows
        if len(rows) < 6 and np.shape(omega_c) == (len(rows),):
            w = np.zeros(6)
            w[rows] = as_vector(omega_c, len(rows), "omega_c", error=SensorError)
            return w
        return as_vector(
            omega_c,
            6,
            "omega_c",
            error=SensorError,
            hint=f"Pass the 6 components [F; T] or the {len(rows)} workspace components.",
        )

    def __repr__(self) -> str:
        return (
            f"ForceTorqueSensor({self._robot.name!r}, frame={self._frame!r}, "
            f"tool=Tool(mass={self._tool.mass:.6g}, com={self._tool.com.tolist()}), "
            f"sign={self._sign:+d})"
        )
