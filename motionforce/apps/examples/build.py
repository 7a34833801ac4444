"""Build the worked examples: the robot, the surface, the task reference (a path on the
surface, a time scaling and an orientation rule) and the force reference of each.

Each ``build_NAME`` returns a :class:`Scenario`; :mod:`motionforce.apps.examples.measure`
runs and measures it. The
6-joint arm of ``custom_surface`` is the URDF file ``motionforce/data/spatial_6dof.urdf``
(:func:`spatial_arm_urdf`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib.resources import files
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from ..._validation import FloatArray
from ...constraints import FlatFaceOnPlane, FunctionConstraint, Moving, Oscillation, Plane, Sphere
from ...constraints.base import Constraint
from ...errors import ScenarioError
from ...gains import Gains
from ...paths import Path, circle_on_plane, latitude_circle, raster_on_plane
from ...plants.contact import ContactSettings, HeightField, ToolFace, ToolSphere
from ...references import ConstraintForce
from ...robot import Robot
from ...task_space import TaskReference
from ...timing import QuinticScaling, TimeScaling, TrapezoidalScaling

__all__ = [
    "MUJOCO_TOOL_RADIUS",
    "PANDA_LOCKED_JOINTS",
    "SPATIAL_ARM_POSTURE",
    "UR5_POSTURE",
    "MujocoSettings",
    "Scenario",
    "build_custom_surface",
    "build_panda_moving_plane",
    "build_panda_polish_table",
    "build_ur5_flat_face",
    "build_ur5_sphere_latitude",
    "figure_eight_on_plane",
    "sine_floor",
    "sine_floor_height",
    "spatial_arm_urdf",
    "trapezoidal_for_speed",
]


def spatial_arm_urdf() -> str:
    """The URDF text of the 6-joint spatial arm ``spatial_6dof`` (packaged data file).

    A base yaw, shoulder and elbow pitches (upper arm 0.4 m, forearm 0.35 m) and a
    roll-pitch-roll wrist; the end-effector frame ``tool`` is 0.05 m past the flange with
    its z axis along the last roll axis (the tool axis). Masses in kg, inertias in kg m^2
    about the centres of mass, limits in rad, rad/s and N m. All angles zero: the arm
    points straight up.
    """
    return (files("motionforce") / "data" / "spatial_6dof.urdf").read_text(encoding="utf-8")


#: The Panda's finger joints, locked so that the arm has 7 joints.
PANDA_LOCKED_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
#: A comfortable UR5 posture (rad): elbow up, tool axis (``tool0`` z) pointing down. The
#: UR5's SRDF reference (all zeros, arm stretched horizontally) is at the elbow singularity.
UR5_POSTURE = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)

#: A comfortable posture of :func:`spatial_arm_urdf` (rad): upper arm 0.3 rad forward,
#: forearm 1.9 rad from the vertical, the wrist pitched so that the tool points down
#: (``0.3 + 1.6 + 1.2416 = pi``); the tool is then at about (0.497, 0, 0.423) m.
SPATIAL_ARM_POSTURE = (0.0, 0.3, 1.6, 0.0, math.pi - 1.9, 0.0)


#: Radius of the default MuJoCo tool sphere, m (:class:`MujocoSettings`).
MUJOCO_TOOL_RADIUS = 0.015

#: The contact of the moving plane on MuJoCo: solimp's ``dmin`` 0.95 instead of 0.99
#: (measured: a stiffer contact loses the tool for one step at a time there).
_SOFTER_CONTACT = ContactSettings(solimp=(0.95, 0.99, 0.001, 0.5, 2.0))
#: The contact of the curved surfaces (the ball, the sine floor): ``dmin`` 0.9, ``dmax``
#: 0.95. Measured over the whole latitude circle: 215 steps without contact with the
#: default, 52 with ``0.95 0.99``, none with this one.
_CURVED_CONTACT = ContactSettings(solimp=(0.9, 0.95, 0.001, 0.5, 2.0))


@dataclass(frozen=True)
class MujocoSettings:
    """How an example's tool and surface are modelled on MuJoCo (``--plant mujoco``).

    The arguments of :func:`motionforce.plants.mujoco.run_on_mujoco` that depend on the
    example; the control period comes from :class:`~.measure.ScenarioOptions`.

    Attributes:
        tool: the tool geometry at the end-effector frame: a sphere of
            :data:`MUJOCO_TOOL_RADIUS` (default) or a flat face (the flat-face example).
        contact: the MuJoCo contact (default :class:`ContactSettings()
            <motionforce.plants.contact.ContactSettings>`, the stiffest clean setting).
        heightfield: the height field of a ``FunctionConstraint`` surface (the sine floor).
    """

    tool: ToolSphere | ToolFace = field(default_factory=lambda: ToolSphere(MUJOCO_TOOL_RADIUS))
    contact: ContactSettings = field(default_factory=ContactSettings)
    heightfield: HeightField | None = None

    def plant_options(self) -> dict[str, Any]:
        """The keyword arguments of :func:`~motionforce.plants.mujoco.run_on_mujoco`."""
        options: dict[str, Any] = {"tool": self.tool, "contact": self.contact}
        if self.heightfield is not None:
            options["heightfield"] = self.heightfield
        return options

    def describe(self) -> str:
        """One line for the run's table: the tool, the contact and the surface model."""
        t = self.tool
        if isinstance(t, ToolSphere):
            tool = f"tool sphere r = {t.radius * 1e3:g} mm"
        else:
            tool = (
                f"tool face {2e3 * t.half_width:g} x {2e3 * t.half_length:g} mm"
                f" (depth {2e3 * t.half_depth:g} mm)"
            )
        c = self.contact
        text = (
            f"{tool}, solref {' '.join(f'{x:g}' for x in c.solref)}, "
            f"solimp {' '.join(f'{x:g}' for x in c.solimp[:3])}, friction {c.friction:g}"
        )
        if self.heightfield is not None:
            text += f", height field at {self.heightfield.spacing * 1e3:g} mm"
        return text


@dataclass
class Scenario:
    """Everything an example sets up before simulating.

    Attributes:
        name: the example's name (a key of :data:`EXAMPLES`).
        title: one line describing the task.
        robot: the arm (controller model and plant).
        constraint: the contact surface ``h(chi, t) = 0``.
        reference: the joint reference from the task-space path.
        force: the desired wrench (normal force in N, tilt moments in N m).
        gains: the controller gains (eqn 4.24).
        normal_force: the desired pressing force after the ramp, N.
        build_time: wall time of building the reference (inverse kinematics), s.
        ramp_time: duration of the force ramp from 0 (``ConstraintForce(ramp_time=...)``),
            s; the figures are measured after it.
        plot_plane: the two world axes of :func:`figures`' path plot.
        mujoco: how the tool and the surface are modelled on MuJoCo.
    """

    name: str
    title: str
    robot: Robot
    constraint: Constraint
    reference: TaskReference
    force: ConstraintForce
    gains: Gains
    normal_force: float
    build_time: float
    ramp_time: float
    plot_plane: tuple[str, str] = ("x", "y")
    mujoco: MujocoSettings = field(default_factory=MujocoSettings)


# ---------------------------------------------------------------------- building blocks
def trapezoidal_for_speed(length: float, speed: float, accel_fraction: float = 0.25) -> TimeScaling:
    """A trapezoidal scaling that runs a path of ``length`` (m) at cruise ``speed`` (m/s).

    The cruise speed of :class:`~motionforce.timing.TrapezoidalScaling` is
    ``1 / (T - t_a)`` in ``s`` per second, so ``T = length / (speed (1 - accel_fraction))``
    for an arc-length parametrised path.
    """
    if not (length > 0 and speed > 0):
        raise ScenarioError(
            f"length and speed must be > 0, got {length!r} m and {speed!r} m/s; pass the "
            "path's arc length and a cruise speed such as 0.2 m/s."
        )
    return TrapezoidalScaling(length / (speed * (1.0 - accel_fraction)), accel_fraction)


def sine_floor_height(
    z0: float, amplitude: float, wavenumber: float
) -> Callable[[FloatArray, FloatArray], FloatArray]:
    """The height ``z = z0 + a sin(k x)`` (m) of :func:`sine_floor` as ``height(x, y)``.

    It broadcasts over numpy arrays (the form a
    :class:`~motionforce.plants.contact.HeightField` samples) and takes floats (the form
    :func:`sine_floor`'s ``h`` evaluates): the one definition of the floor.
    """
    a, k, zc = float(amplitude), float(wavenumber), float(z0)

    def height(x: FloatArray, y: FloatArray) -> FloatArray:
        return zc + a * np.sin(k * np.asarray(x)) + 0.0 * np.asarray(y)

    return height


def sine_floor(
    z0: float, amplitude: float, wavenumber: float, *, numerical: bool = False
) -> FunctionConstraint:
    """The floor ``z = z0 + a sin(k x)`` (m) as a user-defined constraint, tool above it.

    ``h(p) = p_z - z0 - a sin(k p_x)`` (m), positive above the floor (free space), with
    the analytic terms (derivatives along the ``LOCAL_WORLD_ALIGNED`` twist
    ``[pdot; omega]``, :mod:`motionforce.constraints.base`):

    * ``G = [-a k cos(k x), 0, 1, 0, 0, 0]``;
    * drift ``= d^2/ds^2 h(p + s pdot) = a k^2 sin(k x) pdot_x^2`` (rotations do not move
      the origin); ``h_t = 0`` (stationary).

    Args:
        z0: mean height, m.
        amplitude: ``a``, m.
        wavenumber: ``k``, rad/m.
        numerical: leave ``G`` and the drift to FunctionConstraint's finite differences
            (5-point stencils, accurate to ~1e-12 and ~1e-8 here) instead.
    """
    a, k = float(amplitude), float(wavenumber)
    height = sine_floor_height(z0, a, k)

    def h(placement: pin.SE3, t: float) -> FloatArray:
        p = placement.translation
        return np.array([p[2] - float(height(p[0], p[1]))])

    def jacobian(placement: pin.SE3, t: float) -> FloatArray:
        G = np.zeros((1, 6))
        G[0, 0] = -a * k * math.cos(k * placement.translation[0])
        G[0, 2] = 1.0
        return G

    def drift(placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return np.array([a * k * k * math.sin(k * placement.translation[0]) * twist[0] ** 2])

    if numerical:
        return FunctionConstraint(h, 1, stationary=True, name="sine_floor")
    return FunctionConstraint(
        h, 1, jacobian=jacobian, drift=drift, stationary=True, name="sine_floor"
    )


def _gains(poles: float, kf: float) -> Gains:
    return Gains.from_poles([poles] * 3, kf=kf)


def _panda() -> Robot:
    return Robot.from_example("panda", "panda_hand", locked_joints=list(PANDA_LOCKED_JOINTS))


def _home_position(robot: Robot, q: Sequence[float] | FloatArray) -> FloatArray:
    return np.asarray(robot.state_at(np.asarray(q, dtype=float)).position, dtype=float)


def _reference(
    robot: Robot,
    constraint: Constraint,
    path: Path,
    scaling: TimeScaling,
    posture: Sequence[float] | FloatArray | None = None,
) -> tuple[TaskReference, float]:
    start = time.perf_counter()
    ref = TaskReference(robot, constraint, path, scaling, orientation="normal", posture=posture)
    return ref, time.perf_counter() - start


# ---------------------------------------------------------------------- the examples
def build_panda_polish_table(
    *,
    radius: float = 0.1,
    speed: float = 0.2,
    force: float = 10.0,
    ramp_time: float = 0.1,
    poles: float = -20.0,
    kf: float = 0.5,
) -> Scenario:
    """The Panda polishing a table: a circle on a horizontal plane, 10 N.

    The plane ``z = z_ref`` passes through the hand's origin at the Panda's reference
    posture (``robot.q_ref``, hand pointing down), normal ``+z``; the circle (``radius`` m,
    counter-clockwise seen from above) starts there, at ``speed`` m/s cruise
    (:func:`trapezoidal_for_speed`), hand z axis along the inward normal
    (orientation ``"normal"``); the pressing force ramps to ``force`` N in ``ramp_time`` s.

    Gains: :meth:`Gains.from_poles` with a triple pole at ``poles`` (1/s) for the error
    law of eqn 4.20 and force gain ``kf`` (eqn 4.22).
    """
    robot = _panda()
    p = _home_position(robot, robot.q_ref)
    plane = Plane(point=p, normal=(0.0, 0.0, 1.0))
    path = circle_on_plane(p - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
    scaling = trapezoidal_for_speed(2.0 * math.pi * radius, speed)
    ref, build = _reference(robot, plane, path, scaling)
    return Scenario(
        name="panda_polish_table",
        title=f"Panda polishing a table: circle r = {radius} m at {speed} m/s, {force} N",
        robot=robot,
        constraint=plane,
        reference=ref,
        force=ConstraintForce(force, ramp_time=ramp_time),
        gains=_gains(poles, kf),
        normal_force=force,
        build_time=build,
        ramp_time=ramp_time,
    )


def build_ur5_sphere_latitude(
    *,
    sphere_radius: float = 0.3,
    polar_angle: float = math.pi / 6,
    speed: float = 0.2,
    force: float = 15.0,
    ramp_time: float = 0.1,
    poles: float = -20.0,
    kf: float = 0.5,
) -> Scenario:
    """The UR5 tracing a latitude circle on a ball (outside), 15 N.

    The ball (``sphere_radius`` m, axis ``+z``) is placed so that the latitude circle at
    ``polar_angle`` rad from its top starts at the tool point of :data:`UR5_POSTURE`, on
    the ball's ``+y`` side; the circle (radius ``sphere_radius sin(polar_angle)``) runs at
    ``speed`` m/s cruise with ``tool0``'s z axis towards the centre.

    Gains: :meth:`Gains.from_poles` with a triple pole at ``poles`` (1/s) for the error
    law of eqn 4.20 and force gain ``kf`` (eqn 4.22).
    """
    robot = Robot.from_example("ur5", "tool0")
    p = _home_position(robot, UR5_POSTURE)
    start_angle = math.pi / 2
    n0 = np.array(
        [
            math.sin(polar_angle) * math.cos(start_angle),
            math.sin(polar_angle) * math.sin(start_angle),
            math.cos(polar_angle),
        ]
    )
    center = p - sphere_radius * n0
    sphere = Sphere(center, sphere_radius, side="outside")
    path = latitude_circle(center.tolist(), sphere_radius, polar_angle, start_angle=start_angle)
    length = 2.0 * math.pi * sphere_radius * math.sin(polar_angle)
    ref, build = _reference(
        robot, sphere, path, trapezoidal_for_speed(length, speed), posture=UR5_POSTURE
    )
    return Scenario(
        name="ur5_sphere_latitude",
        title=(
            f"UR5 on a ball r = {sphere_radius} m: latitude {math.degrees(polar_angle):.0f} deg "
            f"at {speed} m/s, {force} N"
        ),
        robot=robot,
        constraint=sphere,
        reference=ref,
        force=ConstraintForce(force, ramp_time=ramp_time),
        gains=_gains(poles, kf),
        normal_force=force,
        build_time=build,
        ramp_time=ramp_time,
        mujoco=MujocoSettings(contact=_CURVED_CONTACT),
    )


def build_panda_moving_plane(
    *,
    amplitude: float = 0.02,
    frequency: float = 0.5,
    radius: float = 0.1,
    speed: float = 0.2,
    force: float = 10.0,
    ramp_time: float = 0.1,
    poles: float = -20.0,
    kf: float = 0.5,
) -> Scenario:
    """The Panda polishing a plane that oscillates along its normal (eqns 3.1', 16').

    ``Moving(Plane(p_ref, +z), Oscillation(+z, amplitude, 2 pi frequency))``: the plane
    through the hand's reference position moves as ``amplitude sin(2 pi frequency t)``
    (m) along z. The circle (``radius`` m at ``speed`` m/s cruise) is given in the plane's
    own frame, so in the world it rides up and down with the plane.

    Gains: :meth:`Gains.from_poles` with a triple pole at ``poles`` (1/s) for the error
    law of eqn 4.20 and force gain ``kf`` (eqn 4.22).
    """
    robot = _panda()
    p = _home_position(robot, robot.q_ref)
    motion = Oscillation((0.0, 0.0, 1.0), amplitude, 2.0 * math.pi * frequency)
    surface = Moving(Plane(point=p, normal=(0.0, 0.0, 1.0)), motion)
    path = circle_on_plane(p - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
    scaling = trapezoidal_for_speed(2.0 * math.pi * radius, speed)
    ref, build = _reference(robot, surface, path, scaling)
    return Scenario(
        name="panda_moving_plane",
        title=(
            f"Panda on a plane oscillating {amplitude * 100:g} cm at {frequency:g} Hz: circle "
            f"r = {radius} m at {speed} m/s, {force} N"
        ),
        robot=robot,
        constraint=surface,
        reference=ref,
        force=ConstraintForce(force, ramp_time=ramp_time),
        gains=_gains(poles, kf),
        normal_force=force,
        build_time=build,
        ramp_time=ramp_time,
        plot_plane=("x", "z"),
        mujoco=MujocoSettings(contact=_SOFTER_CONTACT),
    )


def figure_eight_on_plane(
    start: Sequence[float] | FloatArray,
    u_axis: Sequence[float] | FloatArray,
    v_axis: Sequence[float] | FloatArray,
    width: float,
) -> Path:
    """A smooth figure eight (lemniscate of Gerono) through ``start`` in the plane spanned
    by the orthonormal ``u_axis``, ``v_axis`` (world frame).

    ``p(s) = start + (width / 2) (sin(2 pi s) u + sin(4 pi s) / 2 v)``: ``width`` m along
    ``u``, ``width / 2`` m along ``v``, one loop on each side of ``start``, back at
    ``start`` for ``s = 1``. Infinitely smooth (no curvature jump, unlike a raster), so a
    C2 time scaling gives a C2 reference.
    """
    p0 = np.asarray(start, dtype=float)
    u = np.asarray(u_axis, dtype=float)
    v = np.asarray(v_axis, dtype=float)
    half = 0.5 * float(width)

    def fn(s: float) -> FloatArray:
        a = 2.0 * math.pi * s
        return p0 + half * (math.sin(a) * u + 0.5 * math.sin(2.0 * a) * v)

    return Path(fn, name=f"figure eight {width} m")


def build_ur5_flat_face(
    *,
    path: Literal["figure_eight", "raster"] = "figure_eight",
    width: float = 0.2,
    duration: float = 6.0,
    length: float = 0.15,
    spacing: float = 0.05,
    lines: int = 3,
    speed: float = 0.15,
    force: float = 15.0,
    ramp_time: float = 0.1,
    poles: float = -20.0,
    kf: float = 0.5,
) -> Scenario:
    """The UR5 wiping a table with a flat tool face, 15 N and zero tilt moments.

    :class:`~motionforce.constraints.FlatFaceOnPlane` (``m = 3``: the normal distance and
    the two tilts of ``tool0``'s z axis away from ``-z``) through the tool point of
    :data:`UR5_POSTURE`. The desired wrench is ``ConstraintForce([force, 0, 0])``: ``force``
    N into the table and zero moments about the tilt axes, so the face presses evenly.

    Paths: ``"figure_eight"`` (default), :func:`figure_eight_on_plane` of ``width`` m in
    ``duration`` s (quintic scaling): smooth, so in continuous mode the motion error follows
    eqn 4.20 to round-off. ``"raster"``: ``lines`` strokes of ``length`` m along ``+x``,
    ``spacing`` m apart, with half-circle U-turns, at ``speed`` m/s cruise (trapezoidal).
    The raster's curvature jumps where strokes meet turns, so its reference is only C1
    there; a fixed-step RK4 step straddling such a jump leaves an ``O(dt)`` velocity error
    that the error dynamics then damp (a few micrometres at 1 ms for the defaults).

    Gains: :meth:`Gains.from_poles` with a triple pole at ``poles`` (1/s) for the error
    law of eqn 4.20 and force gain ``kf`` (eqn 4.22).
    """
    robot = Robot.from_example("ur5", "tool0")
    p = _home_position(robot, UR5_POSTURE)
    face = FlatFaceOnPlane(point=p, normal=(0.0, 0.0, 1.0), tool_axis=(0.0, 0.0, 1.0))
    if path == "figure_eight":
        route = figure_eight_on_plane(p, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), width)
        scaling: TimeScaling = QuinticScaling(duration)
        what = f"figure eight {width} m in {duration:g} s"
    elif path == "raster":
        route = raster_on_plane(
            p.tolist(), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), length, spacing, lines
        )
        total = lines * length + (lines - 1) * math.pi * spacing / 2.0
        scaling = trapezoidal_for_speed(total, speed)
        what = f"raster {lines} x {length} m at {speed} m/s"
    else:
        raise ScenarioError(
            f"path must be 'figure_eight' or 'raster', got {path!r}; pass one of those."
        )
    ref, build = _reference(robot, face, route, scaling, posture=UR5_POSTURE)
    return Scenario(
        name="ur5_flat_face",
        title=f"UR5 flat face on a table: {what}, {force} N, zero tilt moments",
        robot=robot,
        constraint=face,
        reference=ref,
        force=ConstraintForce([force, 0.0, 0.0], ramp_time=ramp_time),
        gains=_gains(poles, kf),
        normal_force=force,
        build_time=build,
        ramp_time=ramp_time,
        mujoco=MujocoSettings(tool=ToolFace(0.02, 0.02, 0.005)),
    )


def build_custom_surface(
    *,
    amplitude: float = 0.02,
    wavenumber: float = 15.0,
    radius: float = 0.08,
    duration: float = 4.0,
    force: float = 10.0,
    ramp_time: float = 0.1,
    numerical_derivatives: bool = False,
    poles: float = -20.0,
    kf: float = 0.5,
) -> Scenario:
    """A user-written surface and a user-written robot: the sine floor under a 6-joint arm.

    The robot is :func:`spatial_arm_urdf` (a URDF file of the package), the surface
    :func:`sine_floor` ``z = z0 + a sin(k x)`` with ``z0`` such that the tool point of
    :data:`SPATIAL_ARM_POSTURE` lies on it. The path is a circle of ``radius`` m in
    ``x-y`` lifted onto the floor, ``p(s) = (cx + r cos 2 pi s, cy + r sin 2 pi s,
    z0 + a sin(k x))``, starting at the tool point, in ``duration`` s (quintic scaling),
    tool axis along the floor's inward normal (it tilts with the slope, up to
    ``atan(a k)`` = 17 deg by default). On MuJoCo the floor is a height field of
    :func:`sine_floor_height` (the same function as the constraint's) on a 0.5 mm grid.

    Gains: :meth:`Gains.from_poles` with a triple pole at ``poles`` (1/s) for the error
    law of eqn 4.20 and force gain ``kf`` (eqn 4.22).
    """
    robot = Robot.from_urdf(spatial_arm_urdf(), "tool")
    p = _home_position(robot, SPATIAL_ARM_POSTURE)
    a, k = float(amplitude), float(wavenumber)
    z0 = float(p[2] - a * math.sin(k * p[0]))
    floor = sine_floor(z0, a, k, numerical=numerical_derivatives)
    height = sine_floor_height(z0, a, k)
    cx, cy = float(p[0] - radius), float(p[1])
    # MuJoCo: a height field of the same floor over the circle's square and a margin, on a
    # 0.5 mm grid (a 1 mm grid of triangles loses the tool for 2 steps early in the ramp
    # and doubles the position error)
    margin = radius / 2.0
    x_range = (cx - radius - margin, cx + radius + margin)
    y_range = (cy - radius - margin, cy + radius + margin)

    def lifted_circle(s: float) -> FloatArray:
        x = cx + radius * math.cos(2.0 * math.pi * s)
        y = cy + radius * math.sin(2.0 * math.pi * s)
        return np.array([x, y, z0 + a * math.sin(k * x)])

    path = Path(lifted_circle, name=f"circle r={radius} m on the sine floor")
    ref, build = _reference(
        robot, floor, path, QuinticScaling(duration), posture=SPATIAL_ARM_POSTURE
    )
    kind = "numerical" if numerical_derivatives else "analytic"
    return Scenario(
        name="custom_surface",
        title=(
            f"6-joint URDF arm on the floor z = z0 + {a} sin({k} x) ({kind} derivatives): "
            f"circle r = {radius} m in {duration} s, {force} N"
        ),
        robot=robot,
        constraint=floor,
        reference=ref,
        force=ConstraintForce(force, ramp_time=ramp_time),
        gains=_gains(poles, kf),
        normal_force=force,
        build_time=build,
        ramp_time=ramp_time,
        plot_plane=("x", "y"),
        mujoco=MujocoSettings(
            contact=_CURVED_CONTACT, heightfield=HeightField(height, x_range, y_range, 5e-4)
        ),
    )
