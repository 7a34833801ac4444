"""The task-space examples: paths on surfaces under the motion/force controller (eqn 4.24).

One code path for ``examples/*.py`` and ``motionforce example NAME``: each example has a
builder (``build_NAME``) that sets up the robot, the surface, the task reference
(:class:`~motionforce.task_space.TaskReference`: a path on the surface, a time scaling and
an orientation rule turned into ``q_D(t)``) and the force reference; a function ``NAME``
that builds and runs it; :func:`run_scenario` simulates and measures; :func:`run_and_report`
also prints the table and writes the files. The examples:

* ``panda_polish_table``: the Panda (fingers locked) polishes a table: a circle of radius
  0.1 m at 0.2 m/s cruise speed (trapezoidal scaling), tool axis along the normal, 10 N.
* ``ur5_sphere_latitude``: the UR5 traces a latitude circle (30 deg from the top) on a
  ball of radius 0.3 m at 0.2 m/s with 15 N, tool axis towards the centre.
* ``panda_moving_plane``: the Panda polishes a plane that oscillates 2 cm at 0.5 Hz along
  its normal (eqn 3.1', the moving-surface terms of eqn 16'); the circle is given in the
  plane's own frame, 10 N.
* ``ur5_flat_face``: the UR5 presses a flat tool face on a plane
  (:class:`~motionforce.constraints.FlatFaceOnPlane`, ``m = 3``: the normal distance and
  two tilts) along a figure eight (or a raster), with 15 N and zero tilt moments.
* ``custom_surface``: a user-written surface, the sine-wave floor
  ``z = z0 + a sin(k x)`` as a :class:`~motionforce.constraints.FunctionConstraint` (with
  analytic derivatives, or numerical ones), on a 6-joint arm written as literal URDF XML
  (:data:`SPATIAL_ARM_URDF`), 10 N, quintic time scaling.

Every run starts at the reference's initial configuration, optionally with an initial
joint error (``initial_error`` rad on every independent coordinate ``q1``; the dependent
ones are solved on the surface). The figures (:class:`TrackingFigures`) are measured after
the transient: from the end of the force ramp or the time at which the LTI error law
(eqn 4.20) predicts ``max |e| <= settle_tolerance``, whichever is later. Quantities:

* position error ``|p - p_D|`` (m), ``p`` the end-effector origin, ``p_D`` the path point
  (world frame; for a moving surface ``p_D = M_s(t) p(s(t))``);
* orientation error: the angle (rad) of ``R_D' R``, ``R_D`` the end-effector rotation at
  ``q_D(t)`` (the reference's pose, spin about the tool axis included);
* force error ``|f_D - f|`` (N) and moment error (N m) of ``Pi_f omega_cD - omega_c``
  (the wrench ON the surface, :mod:`motionforce.conventions`);
* the pressing force ``-n . f`` (N) along the unit normal of the first surface row.

In continuous mode (RK4, force loop solved exactly) the motion error follows eqn 4.20
(:attr:`TrackingFigures.lti_deviation`) and the force error vanishes; in sampled mode
(controller at ``control_period``, wrench measured at the sample instant, i.e. one period
late, zero-order hold) both are small but non-zero.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any, Literal, TextIO

import numpy as np
import pinocchio as pin

from ._validation import FloatArray
from .constraints import FlatFaceOnPlane, FunctionConstraint, Moving, Oscillation, Plane, Sphere
from .constraints.base import Constraint
from .controller import MotionForceController
from .errors import InvalidReferenceError, ScenarioError
from .filters import LowPassWrenchFilter
from .gains import Gains
from .lti import lti_error_solution
from .paths import Path, circle_on_plane, latitude_circle, raster_on_plane
from .references import ConstraintForce
from .robot import Robot
from .simulation import SimulationLog, Simulator
from .task_space import TaskReference
from .timing import QuinticScaling, TimeScaling, TrapezoidalScaling

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "EXAMPLES",
    "PANDA_LOCKED_JOINTS",
    "SPATIAL_ARM_POSTURE",
    "SPATIAL_ARM_URDF",
    "UR5_POSTURE",
    "Example",
    "Scenario",
    "ScenarioOptions",
    "ScenarioResult",
    "TrackingFigures",
    "add_arguments",
    "build_custom_surface",
    "build_panda_moving_plane",
    "build_panda_polish_table",
    "build_ur5_flat_face",
    "build_ur5_sphere_latitude",
    "custom_surface",
    "figures",
    "figure_eight_on_plane",
    "format_figures",
    "measure",
    "options_from_args",
    "panda_moving_plane",
    "panda_polish_table",
    "run_and_report",
    "run_example",
    "run_scenario",
    "show",
    "sine_floor",
    "trapezoidal_for_speed",
    "ur5_flat_face",
    "ur5_sphere_latitude",
    "write_outputs",
]

Mode = Literal["continuous", "sampled"]
_MODES: tuple[Mode, ...] = ("continuous", "sampled")

#: The Panda's finger joints, locked so that the arm has 7 joints.
PANDA_LOCKED_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
#: A comfortable UR5 posture (rad): elbow up, tool axis (``tool0`` z) pointing down. The
#: UR5's SRDF reference (all zeros, arm stretched horizontally) is at the elbow singularity.
UR5_POSTURE = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)

#: Files written by :func:`write_outputs` (besides the PNGs of :func:`figures`).
CSV_NAME = "trajectory.csv"
FIGURES_NAME = "figures.json"

#: A 6-joint spatial arm written as literal URDF XML, the way a user would: a base yaw,
#: shoulder and elbow pitches (upper arm 0.4 m, forearm 0.35 m), and a roll-pitch-roll
#: wrist; the end-effector frame ``tool`` is 0.05 m past the flange with its z axis along
#: the last roll axis (the tool axis). Masses in kg, inertias in kg m^2 about the centres
#: of mass, limits in rad, rad/s and N m. All angles zero: the arm points straight up.
SPATIAL_ARM_URDF = """<?xml version="1.0"?>
<robot name="spatial_6dof">
  <link name="base_link"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0 0 0.2"/><mass value="3.0"/>
      <inertia ixx="0.04" iyy="0.04" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link3">
    <inertial><origin xyz="0 0 0.175"/><mass value="2.0"/>
      <inertia ixx="0.0205" iyy="0.0205" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link4">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.8"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link5">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.6"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.0008" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link6">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.2"/>
      <inertia ixx="0.0005" iyy="0.0005" izz="0.0003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.0002" iyy="0.0002" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="150"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="150"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" velocity="3.0" effort="150"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="40"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" velocity="3.0" effort="40"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="40"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/><child link="tool"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
</robot>
"""
#: A comfortable posture of :data:`SPATIAL_ARM_URDF` (rad): upper arm 0.3 rad forward,
#: forearm 1.9 rad from the vertical, the wrist pitched so that the tool points down
#: (``0.3 + 1.6 + 1.2416 = pi``); the tool is then at about (0.497, 0, 0.423) m.
SPATIAL_ARM_POSTURE = (0.0, 0.3, 1.6, 0.0, math.pi - 1.9, 0.0)


# ---------------------------------------------------------------------- data classes
@dataclass(frozen=True)
class ScenarioOptions:
    """How to run an example (the same for every example).

    Attributes:
        mode: ``"continuous"`` (RK4 at ``dt``, the force loop solved exactly) or
            ``"sampled"`` (controller every ``control_period`` with the wrench measured at
            the sample instant, zero-order hold, ``substeps`` plant RK4 steps per period).
        t_final: simulated time, s; default the path's duration. On a moving surface it
            may not exceed the duration (the reference is not defined after it).
        dt: RK4 step of the continuous mode, s.
        control_period: controller period of the sampled mode, s.
        substeps: plant RK4 steps per control period (sampled mode).
        wrench_filter: sampled mode only: filter the measured wrench with
            :meth:`LowPassWrenchFilter.deadbeat(K_F) <motionforce.LowPassWrenchFilter.deadbeat>`
            (it cancels the sampled force loop's pole ``-K_F``).
        initial_error: initial joint error ``e(0) = q1D(0) - q1(0)`` on every independent
            coordinate, rad (0: start exactly on the reference).
        settle_tolerance: the transient ends when the LTI law predicts ``max |e| <=`` this
            (rad) for the rest of the run (and not before the force ramp has ended).
    """

    mode: Mode = "continuous"
    t_final: float | None = None
    dt: float = 1e-3
    control_period: float = 1e-3
    substeps: int = 4
    wrench_filter: bool = False
    initial_error: float = 1e-3
    settle_tolerance: float = 1e-7

    def __post_init__(self) -> None:
        if self.mode not in _MODES:
            raise ScenarioError(f"mode must be 'continuous' or 'sampled', got {self.mode!r}.")
        if self.t_final is not None and not (math.isfinite(self.t_final) and self.t_final > 0.0):
            raise ScenarioError(f"t_final must be > 0 s, got {self.t_final!r}.")
        for name in ("dt", "control_period", "settle_tolerance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ScenarioError(f"{name} must be > 0, got {value!r}.")
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ScenarioError(f"substeps must be a positive integer, got {self.substeps!r}.")
        if not (math.isfinite(self.initial_error) and abs(self.initial_error) < 0.5):
            raise ScenarioError(
                f"initial_error must be a small angle (|e0| < 0.5 rad), got {self.initial_error!r}."
            )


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


@dataclass(frozen=True)
class TrackingFigures:
    """The figures of one run, measured after the transient (window ``t >= transient_end``).

    Attributes:
        transient_end: start of the measurement window, s.
        samples: number of logged instants in the window (0: the run ended before it;
            the window figures are then NaN).
        position_rms, position_max: ``|p - p_D|``, m.
        orientation_rms, orientation_max: angle of ``R_D' R``, rad.
        force_rms, force_max: ``|f_D - f|`` (force part of ``Pi_f omega_cD - omega_c``), N.
        moment_rms, moment_max: moment part of the same, N m (0 without rotational rows).
        normal_force_mean: mean pressing force ``-n . f`` in the window, N.
        lti_deviation: ``max |e - e_LTI|`` over the run up to the first re-partition (rad):
            how far the motion error is from the LTI law of eqn 4.20.
        lti_window: the time span that deviation covers, s.
        saturation_count: logged instants with a saturated joint torque (whole run).
    """

    transient_end: float
    samples: int
    position_rms: float
    position_max: float
    orientation_rms: float
    orientation_max: float
    force_rms: float
    force_max: float
    moment_rms: float
    moment_max: float
    normal_force_mean: float
    lti_deviation: float
    lti_window: float
    saturation_count: int


@dataclass
class ScenarioResult:
    """One simulated example: the log, the error time series and the figures.

    Attributes:
        scenario: the set-up.
        options: how it was run.
        log: the simulation log.
        position_error: ``|p - p_D|`` per logged instant (N,), m.
        orientation_error: angle of ``R_D' R`` per logged instant (N,), rad.
        force_error: force part of the wrench error (N,), N.
        moment_error: moment part of the wrench error (N,), N m.
        normal_force: pressing force ``-n . f`` (N,), N.
        desired_position: ``p_D(t)`` (N, 3), m, world frame.
        lti_e: the LTI solution of eqn 4.20 for every ``q1`` coordinate (N, l), rad.
        figures: the figures after the transient.
        runtime: wall time of the simulation, s.
        metadata: ``t_final`` (simulated time, s) and ``steps`` (logged steps).
    """

    scenario: Scenario
    options: ScenarioOptions
    log: SimulationLog
    position_error: FloatArray
    orientation_error: FloatArray
    force_error: FloatArray
    moment_error: FloatArray
    normal_force: FloatArray
    desired_position: FloatArray
    lti_e: FloatArray
    figures: TrackingFigures
    runtime: float
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.scenario.name


# ---------------------------------------------------------------------- building blocks
def trapezoidal_for_speed(length: float, speed: float, accel_fraction: float = 0.25) -> TimeScaling:
    """A trapezoidal scaling that runs a path of ``length`` (m) at cruise ``speed`` (m/s).

    The cruise speed of :class:`~motionforce.timing.TrapezoidalScaling` is
    ``1 / (T - t_a)`` in ``s`` per second, so ``T = length / (speed (1 - accel_fraction))``
    for an arc-length parametrised path.
    """
    if not (length > 0 and speed > 0):
        raise ScenarioError(f"length and speed must be > 0, got {length!r} m, {speed!r} m/s.")
    return TrapezoidalScaling(length / (speed * (1.0 - accel_fraction)), accel_fraction)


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
    a, k, zc = float(amplitude), float(wavenumber), float(z0)

    def h(placement: pin.SE3, t: float) -> FloatArray:
        p = placement.translation
        return np.array([p[2] - zc - a * math.sin(k * p[0])])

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
        raise ScenarioError(f"path must be 'figure_eight' or 'raster', got {path!r}.")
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

    The robot is :data:`SPATIAL_ARM_URDF` (literal URDF XML), the surface
    :func:`sine_floor` ``z = z0 + a sin(k x)`` with ``z0`` such that the tool point of
    :data:`SPATIAL_ARM_POSTURE` lies on it. The path is a circle of ``radius`` m in
    ``x-y`` lifted onto the floor, ``p(s) = (cx + r cos 2 pi s, cy + r sin 2 pi s,
    z0 + a sin(k x))``, starting at the tool point, in ``duration`` s (quintic scaling),
    tool axis along the floor's inward normal (it tilts with the slope, up to
    ``atan(a k)`` = 17 deg by default).

    Gains: :meth:`Gains.from_poles` with a triple pole at ``poles`` (1/s) for the error
    law of eqn 4.20 and force gain ``kf`` (eqn 4.22).
    """
    robot = Robot.from_urdf(SPATIAL_ARM_URDF, "tool")
    p = _home_position(robot, SPATIAL_ARM_POSTURE)
    a, k = float(amplitude), float(wavenumber)
    z0 = float(p[2] - a * math.sin(k * p[0]))
    floor = sine_floor(z0, a, k, numerical=numerical_derivatives)
    cx, cy = float(p[0] - radius), float(p[1])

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
    )


# ---------------------------------------------------------------------- simulate & measure
def _initial_state(
    scenario: Scenario, controller: MotionForceController, error: float
) -> tuple[FloatArray, FloatArray]:
    """``(q0, v0)`` on the surface: the reference's start, ``q1`` offset by ``-error``.

    Every joint is moved by ``-error`` rad, then the dependent joints are solved back onto
    the surface (Newton, eqn 3.4'), so ``e(0) = error`` on every ``q1`` coordinate; the
    velocity is the reference's, corrected to be admissible (``A v + h_t = 0``).
    """
    ref, robot = scenario.reference, scenario.robot
    t0 = ref.t0
    start = ref.sample(t0)
    man = controller.manifold
    if man is None:  # pragma: no cover - every example is constrained
        raise ScenarioError("the example has no constraint")
    q = np.asarray(pin.integrate(robot.model, start.q, np.full(robot.nv, -error)), dtype=float)
    q = man.solve(q, t0)
    q, v = man.project(q, t0, start.v)
    return q, v


def _gain_triplets(gains: Gains, n: int) -> list[tuple[float, float, float]]:
    """``(kp, kd, ki)`` of each of the ``n`` independent coordinates."""

    def pick(arr: FloatArray, j: int) -> float:
        return float(arr[j if arr.size > 1 else 0])

    return [(pick(gains.kp, j), pick(gains.kd, j), pick(gains.ki, j)) for j in range(n)]


def _settle_time(
    gains: Gains, e0: FloatArray, ed0: FloatArray, t: FloatArray, tolerance: float
) -> tuple[float, FloatArray]:
    """The LTI law of eqn 4.20 from ``(e0, ed0)``: when it settles, and ``e_LTI`` at ``t``.

    Returns:
        ``(t_settle, e_lti)``: the first time after which the law predicts
        ``max |e| <= tolerance`` for good (it may lie after ``t[-1]``), and its solution at
        the logged times ``t`` (N, l).
    """
    triplets = _gain_triplets(gains, e0.size)
    lti = np.zeros((t.size, e0.size))
    for j, (kp, kd, ki) in enumerate(triplets):
        lti[:, j] = lti_error_solution(kp, kd, ki, float(e0[j]), float(ed0[j]), t - t[0]).e
    if not np.any(np.abs(e0) > tolerance) and not np.any(ed0):
        return float(t[0]), lti
    # the slowest decay rate of s^3 + kd s^2 + kp s + ki (s^2 + kd s + kp for a PD), for a
    # horizon long enough to see the law settle
    rate = min(
        float(-np.max(np.roots([1.0, kd, kp, ki] if ki > 0 else [1.0, kd, kp]).real))
        for kp, kd, ki in triplets
    )
    step = float(t[1] - t[0]) if t.size > 1 else 1e-3
    horizon = float(t[-1] - t[0]) + 50.0 / max(rate, 1e-3)
    grid = np.asarray(step * np.arange(math.ceil(horizon / step) + 1), dtype=float)
    worst = np.zeros(grid.size)
    for j, (kp, kd, ki) in enumerate(triplets):
        e = lti_error_solution(kp, kd, ki, float(e0[j]), float(ed0[j]), grid).e
        worst = np.maximum(worst, np.abs(e))
    above = np.nonzero(worst > tolerance)[0]
    if above.size == 0:
        return float(t[0]), lti
    return float(t[0] + grid[min(int(above[-1]) + 1, grid.size - 1)]), lti


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def _max(x: FloatArray) -> float:
    return float(np.max(x)) if x.size else math.nan


def measure(
    scenario: Scenario, log: SimulationLog, options: ScenarioOptions
) -> tuple[TrackingFigures, dict[str, FloatArray]]:
    """The error time series of a run and its :class:`TrackingFigures`.

    Returns:
        ``(figures, series)`` with series ``position_error``, ``orientation_error``,
        ``force_error``, ``moment_error``, ``normal_force``, ``desired_position`` and
        ``lti_e`` (see :class:`ScenarioResult`).
    """
    robot, ref, c = scenario.robot, scenario.reference, scenario.constraint
    model, data, fid = robot.model, robot.model.createData(), robot.ee_frame_id
    n = log.t.size
    pos_err = np.zeros(n)
    ori_err = np.zeros(n)
    pressing = np.zeros(n)
    p_des = np.zeros((n, 3))
    surface_row = next((i for i, u in enumerate(c.unilateral) if u), 0)
    ws = log.workspace
    lin = [j for j, a in enumerate(ws) if not a.startswith("r")]
    ang = [j for j, a in enumerate(ws) if a.startswith("r")]
    for i in range(n):
        t = float(log.t[i])
        pin.forwardKinematics(model, data, ref.sample(t).q)
        pin.updateFramePlacement(model, data, fid)
        R_des = np.array(data.oMf[fid].rotation)
        pin.forwardKinematics(model, data, log.q[i])
        pin.updateFramePlacement(model, data, fid)
        M = pin.SE3(data.oMf[fid])
        p_des[i] = ref.desired_position(t)
        pos_err[i] = float(np.linalg.norm(M.translation - p_des[i]))
        ori_err[i] = float(np.linalg.norm(pin.log3(R_des.T @ M.rotation)))
        g = np.asarray(c.jacobian(M, t), dtype=float)[surface_row, :3]
        normal = g / np.linalg.norm(g)
        force = np.zeros(3)
        for j in lin:
            force["xyz".index(ws[j])] = log.wrench[i, j]
        pressing[i] = -float(normal @ force)
    ferr = log.force_error
    f_err = np.linalg.norm(ferr[:, lin], axis=1) if lin else np.zeros(n)
    m_err = np.linalg.norm(ferr[:, ang], axis=1) if ang else np.zeros(n)
    # LTI law (eqn 4.20) from the logged initial error, up to the first re-partition
    dep = log.dependent
    changed = np.nonzero(np.any(dep != dep[0], axis=1))[0]
    stop = int(changed[0]) if changed.size else n
    settle, lti = _settle_time(
        scenario.gains, log.e[0], log.e_dot[0], log.t, options.settle_tolerance
    )
    lti_dev = float(np.max(np.abs(log.e[:stop] - lti[:stop]))) if stop else math.nan
    start = max(settle, scenario.ramp_time + float(log.t[0]))
    window = log.t >= start - 1e-12
    figures = TrackingFigures(
        transient_end=start,
        samples=int(np.count_nonzero(window)),
        position_rms=_rms(pos_err[window]),
        position_max=_max(pos_err[window]),
        orientation_rms=_rms(ori_err[window]),
        orientation_max=_max(ori_err[window]),
        force_rms=_rms(f_err[window]),
        force_max=_max(f_err[window]),
        moment_rms=_rms(m_err[window]),
        moment_max=_max(m_err[window]),
        normal_force_mean=float(np.mean(pressing[window])) if np.any(window) else math.nan,
        lti_deviation=lti_dev,
        lti_window=float(log.t[stop - 1] - log.t[0]) if stop else 0.0,
        saturation_count=log.saturation_count,
    )
    series = {
        "position_error": pos_err,
        "orientation_error": ori_err,
        "force_error": f_err,
        "moment_error": m_err,
        "normal_force": pressing,
        "desired_position": p_des,
        "lti_e": lti,
    }
    return figures, series


def run_scenario(scenario: Scenario, options: ScenarioOptions | None = None) -> ScenarioResult:
    """Simulate an example with the given options and measure it.

    Raises:
        InvalidReferenceError: ``t_final`` past the end of the path on a moving surface.
        ContactLostError, SimulationError: from the simulation.
    """
    opts = options or ScenarioOptions()
    ref = scenario.reference
    t0 = ref.t0
    end = t0 + ref.duration
    t_final = end if opts.t_final is None else t0 + opts.t_final
    sampled = opts.mode == "sampled"
    if not scenario.constraint.is_stationary:
        if t_final > end + 1e-12:
            raise InvalidReferenceError(
                f"t_final = {t_final - t0:g} s is past the end of the path ({ref.duration:g} s) "
                "on a moving surface, where the reference is not defined; use a shorter t_final."
            )
        # the simulator runs round((t_final - t0) / step) whole steps: stay inside the window
        step = opts.control_period if sampled else opts.dt
        t_final = t0 + step * math.floor((t_final - t0) / step + 1e-9)
    kf = float(np.max(scenario.gains.kf))
    controller = MotionForceController(
        scenario.robot,
        scenario.constraint,
        ref,
        scenario.force,
        scenario.gains,
        wrench_filter=LowPassWrenchFilter.deadbeat(kf)
        if (sampled and opts.wrench_filter)
        else None,
        control_period=opts.control_period if sampled else None,
    )
    q0, v0 = _initial_state(scenario, controller, opts.initial_error)
    sim = Simulator(
        controller,
        mode=opts.mode,
        dt=opts.dt,
        control_period=opts.control_period,
        substeps=opts.substeps,
    )
    start = time.perf_counter()
    log = sim.run(q0, v0, t_final, t0=t0)
    runtime = time.perf_counter() - start
    figs, series = measure(scenario, log, opts)
    return ScenarioResult(
        scenario=scenario,
        options=opts,
        log=log,
        position_error=series["position_error"],
        orientation_error=series["orientation_error"],
        force_error=series["force_error"],
        moment_error=series["moment_error"],
        normal_force=series["normal_force"],
        desired_position=series["desired_position"],
        lti_e=series["lti_e"],
        figures=figs,
        runtime=runtime,
        metadata={"t_final": t_final - t0, "steps": int(log.t.size - 1)},
    )


def panda_polish_table(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_panda_polish_table` with ``options``."""
    return run_scenario(build_panda_polish_table(), options)


def ur5_sphere_latitude(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_ur5_sphere_latitude` with ``options``."""
    return run_scenario(build_ur5_sphere_latitude(), options)


def panda_moving_plane(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_panda_moving_plane` with ``options``."""
    return run_scenario(build_panda_moving_plane(), options)


def ur5_flat_face(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_ur5_flat_face` with ``options``."""
    return run_scenario(build_ur5_flat_face(), options)


def custom_surface(options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run :func:`build_custom_surface` with ``options``."""
    return run_scenario(build_custom_surface(), options)


@dataclass(frozen=True)
class Example:
    """A registered example: its builder, its run function and a one-line summary."""

    build: Callable[[], Scenario]
    run: Callable[[ScenarioOptions | None], ScenarioResult]
    summary: str


#: The examples by name (the names of ``examples/NAME.py`` and ``motionforce example NAME``).
EXAMPLES: dict[str, Example] = {
    "panda_polish_table": Example(
        build_panda_polish_table,
        panda_polish_table,
        "Panda polishing a table: circle at 0.2 m/s, 10 N",
    ),
    "ur5_sphere_latitude": Example(
        build_ur5_sphere_latitude,
        ur5_sphere_latitude,
        "UR5 tracing a latitude circle on a ball r = 0.3 m, 15 N",
    ),
    "panda_moving_plane": Example(
        build_panda_moving_plane,
        panda_moving_plane,
        "Panda on a plane oscillating 2 cm at 0.5 Hz, 10 N (eqn 16')",
    ),
    "ur5_flat_face": Example(
        build_ur5_flat_face,
        ur5_flat_face,
        "UR5 flat tool face on a table (m = 3): 15 N, zero tilt moments",
    ),
    "custom_surface": Example(
        build_custom_surface,
        custom_surface,
        "user FunctionConstraint sine floor under a URDF-literal 6-joint arm, 10 N",
    ),
}


def run_example(name: str, options: ScenarioOptions | None = None) -> ScenarioResult:
    """Build and run the example ``name`` (a key of :data:`EXAMPLES`).

    Raises:
        ScenarioError: an unknown name (the message lists the known ones).
    """
    if name not in EXAMPLES:
        raise ScenarioError(f"unknown example {name!r}; choose from {sorted(EXAMPLES)}.")
    return EXAMPLES[name].run(options)


# ---------------------------------------------------------------------- reporting
def _fmt(value: float, unit: str, spec: str = ".3g") -> str:
    if isinstance(value, float) and math.isnan(value):
        return "n/a"
    return f"{format(value, spec)} {unit}".rstrip()


def format_figures(result: ScenarioResult) -> str:
    """The table printed after a run: the set-up, then the figures after the transient."""
    f, o, s = result.figures, result.options, result.scenario
    mode: str = o.mode
    if o.mode == "sampled":
        mode += f" at {1.0 / o.control_period:g} Hz" + (
            ", deadbeat wrench filter" if o.wrench_filter else ", no wrench filter"
        )
    else:
        mode += f" (RK4, dt = {o.dt:g} s)"
    rows = [
        ["example", s.name],
        ["task", s.title],
        ["robot", f"{s.robot.name} (nv = {s.robot.nv}, m = {s.constraint.dim})"],
        ["mode", mode],
        ["simulated", f"{result.metadata.get('t_final', math.nan):g} s in {result.runtime:.2f} s"],
        ["reference built in", f"{s.build_time:.2f} s"],
        ["initial error", f"{o.initial_error:g} rad on each q1"],
        ["transient ends", f"{f.transient_end:.3g} s ({f.samples} samples after)"],
        ["position error", f"RMS {_fmt(f.position_rms, 'm')}, max {_fmt(f.position_max, 'm')}"],
        [
            "orientation error",
            f"RMS {_fmt(f.orientation_rms, 'rad')}, max {_fmt(f.orientation_max, 'rad')}",
        ],
        ["force error", f"RMS {_fmt(f.force_rms, 'N')}, max {_fmt(f.force_max, 'N')}"],
    ]
    if s.constraint.dim > 1 or any(a.startswith("r") for a in result.log.workspace):
        rows.append(
            ["moment error", f"RMS {_fmt(f.moment_rms, 'N m')}, max {_fmt(f.moment_max, 'N m')}"]
        )
    rows += [
        [
            "pressing force",
            f"mean {_fmt(f.normal_force_mean, 'N', '.6g')} (desired {s.normal_force:g} N)",
        ],
        ["|e - e_LTI| (eqn 4.20)", f"max {_fmt(f.lti_deviation, 'rad')} over {f.lti_window:.3g} s"],
        ["torque saturation", f"{f.saturation_count} instants"],
    ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {k.ljust(width)}  {v}" for k, v in rows)


def figures(
    result: ScenarioResult, new_figure: Callable[[], Figure] | None = None
) -> dict[str, Figure]:
    """The plots of a run, keyed by file name: tracking errors, forces, path.

    * ``tracking.png``: position error (m) and orientation error (rad), log scale, with
      the end of the transient marked;
    * ``forces.png``: :func:`motionforce.plots.plot_forces` (wrench against ``omega_cD``);
    * ``path.png``: :func:`motionforce.plots.plot_path`, the end-effector path with the
      desired one.

    Args:
        result: the run.
        new_figure: a factory of empty figures (e.g. ``matplotlib.pyplot.figure`` to show
            them); default standalone Agg figures.
    """
    from matplotlib.figure import Figure as _Figure

    from . import plots as mfplots

    def fig() -> Figure | None:
        return None if new_figure is None else new_figure()

    t = result.log.t
    tracking = fig()
    if tracking is None:
        tracking = _Figure(figsize=(8.0, 5.5), layout="constrained")
    else:
        tracking.clear()
    ax_p, ax_o = tracking.subplots(2, 1, sharex=True)
    floor = mfplots.LOG_FLOOR
    ax_p.semilogy(t, np.maximum(result.position_error, floor), label="|p - p_D|")
    ax_p.set_ylabel("position error (m)")
    ax_o.semilogy(t, np.maximum(result.orientation_error, floor), color="C1", label="angle(R_D' R)")
    ax_o.set_ylabel("orientation error (rad)")
    ax_o.set_xlabel("t (s)")
    for ax in (ax_p, ax_o):
        ax.axvline(result.figures.transient_end, color="k", ls=":", label="end of transient")
        ax.legend(loc="best")
        ax.grid(True, which="both", alpha=0.3)
    tracking.suptitle(f"{result.name}: task-space tracking ({result.options.mode})")
    plane = result.scenario.plot_plane
    axes = "xyz"
    desired = result.desired_position[:, [axes.index(plane[0]), axes.index(plane[1])]]
    return {
        "tracking.png": tracking,
        "forces.png": mfplots.plot_forces(
            result.log, fig=fig(), title=f"{result.name}: contact wrench ON the surface"
        ),
        "path.png": mfplots.plot_path(
            result.log,
            plane=plane,
            surface=desired,
            surface_label="desired path p_D(t)",
            fig=fig(),
            title=f"{result.name}: end-effector path",
        ),
    }


def _json_ready(value: Any) -> Any:
    if isinstance(value, float):
        return None if math.isnan(value) else value
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def write_outputs(
    result: ScenarioResult, out_dir: str | FilePath, *, plots: bool = True
) -> dict[str, FilePath]:
    """Write ``trajectory.csv`` (:meth:`SimulationLog.to_csv`), ``figures.json`` (the
    figures, options and run times) and, if ``plots``, the PNGs of :func:`figures`.

    Returns:
        ``{file name: path}`` of everything written.
    """
    out = FilePath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, FilePath] = {}
    result.log.to_csv(out / CSV_NAME)
    written[CSV_NAME] = out / CSV_NAME
    payload = {
        "example": result.name,
        "title": result.scenario.title,
        "options": dataclasses.asdict(result.options),
        "figures": dataclasses.asdict(result.figures),
        "runtime_s": result.runtime,
        "reference_build_s": result.scenario.build_time,
        **result.metadata,
    }
    (out / FIGURES_NAME).write_text(
        json.dumps(_json_ready(payload), indent=2, allow_nan=False) + "\n"
    )
    written[FIGURES_NAME] = out / FIGURES_NAME
    if plots:
        for name, fig in figures(result).items():
            fig.savefig(out / name, dpi=120)
            written[name] = out / name
    return written


def run_and_report(
    example: str | Scenario,
    options: ScenarioOptions | None = None,
    out_dir: str | FilePath | None = None,
    *,
    plots: bool = True,
    stream: TextIO | None = None,
) -> ScenarioResult:
    """Run an example, print its table and, with ``out_dir``, write the files.

    The single code path of ``examples/NAME.py`` and ``motionforce example NAME``.

    Args:
        example: a name of :data:`EXAMPLES` (built with its defaults) or a built
            :class:`Scenario` (e.g. ``build_custom_surface(numerical_derivatives=True)``).
        options: how to run it.
        out_dir: write ``trajectory.csv``, ``figures.json`` and the PNGs there.
        plots: with ``out_dir``, write the PNGs.
        stream: where to print (default stdout).
    """
    out = sys.stdout if stream is None else stream
    if isinstance(example, Scenario):
        result = run_scenario(example, options)
    else:
        result = run_example(example, options)
    print(format_figures(result), file=out)
    if out_dir is not None:
        written = write_outputs(result, out_dir, plots=plots)
        print(f"\nwrote {', '.join(written)} to {FilePath(out_dir)}", file=out)
    return result


# ---------------------------------------------------------------------- command-line options
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options shared by the example scripts and ``motionforce example``:
    ``--mode``, ``--t-final``, ``--out``, ``--no-plots``, ``--wrench-filter``,
    ``--initial-error``, ``--dt``, ``--control-period``, ``--substeps``."""
    d = ScenarioOptions()
    parser.add_argument(
        "--mode",
        choices=_MODES,
        default=d.mode,
        help="continuous (RK4, force loop exact) or sampled (controller at --control-period, "
        "wrench measured one period late, zero-order hold)",
    )
    parser.add_argument(
        "--t-final",
        type=float,
        metavar="S",
        default=None,
        help="simulated time in s (default: the path's duration)",
    )
    parser.add_argument(
        "--out", metavar="DIR", default=None, help="write trajectory.csv, figures.json, PNGs here"
    )
    parser.add_argument("--no-plots", action="store_true", help="with --out: no PNG plots")
    parser.add_argument(
        "--wrench-filter",
        action="store_true",
        help="sampled mode: dead-beat low-pass on the measured wrench (alpha = 1/(1+K_F))",
    )
    parser.add_argument(
        "--initial-error",
        type=float,
        metavar="RAD",
        default=d.initial_error,
        help=f"initial joint error on every q1 coordinate (default {d.initial_error:g} rad)",
    )
    parser.add_argument(
        "--dt", type=float, metavar="S", default=d.dt, help=f"RK4 step (default {d.dt:g} s)"
    )
    parser.add_argument(
        "--control-period",
        type=float,
        metavar="S",
        default=d.control_period,
        help=f"controller period, sampled mode (default {d.control_period:g} s)",
    )
    parser.add_argument(
        "--substeps",
        type=int,
        default=d.substeps,
        help=f"plant RK4 steps per control period (default {d.substeps})",
    )


def options_from_args(args: argparse.Namespace) -> ScenarioOptions:
    """The :class:`ScenarioOptions` of parsed :func:`add_arguments` options."""
    return ScenarioOptions(
        mode=args.mode,
        t_final=args.t_final,
        dt=args.dt,
        control_period=args.control_period,
        substeps=args.substeps,
        wrench_filter=args.wrench_filter,
        initial_error=args.initial_error,
    )


def show(result: ScenarioResult) -> None:
    """Open the plots of :func:`figures` in matplotlib windows (blocks until closed)."""
    import matplotlib.pyplot as plt

    figures(result, new_figure=lambda: plt.figure(figsize=(8, 6), layout="constrained"))
    plt.show()


def script_parser(name: str) -> argparse.ArgumentParser:
    """The argument parser of ``examples/<name>.py``: :func:`add_arguments` plus
    ``--no-show`` (headless: no plot windows). Scripts may add their own options."""
    parser = argparse.ArgumentParser(description=EXAMPLES[name].summary)
    add_arguments(parser)
    parser.add_argument(
        "--no-show", action="store_true", help="headless: do not open the plot windows"
    )
    return parser


def run_script(example: str | Scenario, args: argparse.Namespace) -> int:
    """Run an example script's parsed options: run, print the figures, write ``--out``,
    and show the plots unless ``--no-show``. Returns the exit code (0)."""
    result = run_and_report(example, options_from_args(args), args.out, plots=not args.no_plots)
    if not args.no_show:
        show(result)
    return 0
