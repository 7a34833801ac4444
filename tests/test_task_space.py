"""TaskReference: a path on a surface turned into a consistent joint reference q_D(t).

Checked independently of the package where possible (Pinocchio forward kinematics in the
test, the path and the scaling evaluated here):

* ``sample(t).v`` and ``.a`` are the derivatives of ``sample(t).q`` (central differences);
* ``q_D(t)`` puts the end-effector ON the surface (``|h| <= 1e-9``) and AT the path point;
* the orientation rules ("normal": tool axis antiparallel to the outward normal; "fixed":
  the start orientation kept);
* task-space velocity and acceleration match the path's on both sides of the trapezoidal
  scaling's breakpoints (one-sided stencils, no smearing across the jump of ``s''``);
* paths that leave the surface, the workspace or the joint limits are rejected, and the
  message says when, where and which joint.

Finite-difference budget for ``q_D`` (step ``D = 1e-5`` s, evaluated at the middle of the
IK grid intervals so that ``t +- D`` stay inside one quintic piece): the truncation of a
central difference is ``D^2 |f'''| / 6``. For the Panda reference below, ``|q'''| <= 50``
rad/s^3 and ``|q''''| <= 500`` rad/s^4 (asserted in the test), so ``v`` is matched to
``D^2 50 / 6 = 8.3e-10`` and ``a`` to ``8.3e-9``, plus round-off ``eps |q| / D ~ 1e-10``:
``TOL_V = 2e-9`` rad/s and ``TOL_A = 2e-8`` rad/s^2.
"""

from __future__ import annotations

import math
import pickle
import re

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce.apps.examples import SPATIAL_ARM_POSTURE, UR5_POSTURE, spatial_arm_urdf
from motionforce.constraints import Plane, Sphere
from motionforce.errors import InvalidReferenceError
from motionforce.paths import circle_on_plane, latitude_circle
from motionforce.task_space import TaskReference
from motionforce.timing import QuinticScaling, TrapezoidalScaling

D = 1e-5
TOL_V = 2e-9
TOL_A = 2e-8
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
RADIUS = 0.1


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )


@pytest.fixture(scope="module")
def home(panda: mf.Robot) -> np.ndarray:
    return np.asarray(panda.state_at(panda.q_ref).position)


@pytest.fixture(scope="module")
def trapezoid() -> TrapezoidalScaling:
    return TrapezoidalScaling(2.0, 0.25)


@pytest.fixture(scope="module")
def circle_ref(panda: mf.Robot, home: np.ndarray, trapezoid: TrapezoidalScaling) -> TaskReference:
    """The Panda's hand on a circle of radius 0.1 m on the table, trapezoidal in 2 s."""
    plane = Plane(home, (0.0, 0.0, 1.0))
    path = circle_on_plane(home - np.array([RADIUS, 0.0, 0.0]), (0.0, 0.0, 1.0), RADIUS)
    return TaskReference(panda, plane, path, trapezoid, orientation="normal")


def _fk(robot: mf.Robot, q: np.ndarray) -> pin.SE3:
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    return pin.SE3(pin.updateFramePlacement(model, data, robot.ee_frame_id))


def _circle_point(home: np.ndarray, s: float) -> np.ndarray:
    th = 2 * math.pi * s
    return home - np.array([RADIUS, 0.0, 0.0]) + RADIUS * np.array([math.cos(th), math.sin(th), 0])


def _midpoints(ref: TaskReference) -> np.ndarray:
    t = ref.nodes[0]
    return np.asarray(0.5 * (t[1:] + t[:-1]))


# ---------------------------------------------------------------------- derivatives
def test_velocity_and_acceleration_are_derivatives_of_q(
    panda: mf.Robot, circle_ref: TaskReference
) -> None:
    model = panda.model
    worst_v = worst_a = worst_3 = worst_4 = 0.0
    for t in _midpoints(circle_ref)[::2]:
        s0, sp, sm = circle_ref.sample(t), circle_ref.sample(t + D), circle_ref.sample(t - D)
        v_fd = pin.difference(model, sm.q, sp.q) / (2 * D)
        a_fd = (sp.v - sm.v) / (2 * D)
        worst_v = max(worst_v, float(np.max(np.abs(v_fd - s0.v))))
        worst_a = max(worst_a, float(np.max(np.abs(a_fd - s0.a))))
        worst_3 = max(worst_3, float(np.max(np.abs(sp.a - sm.a))) / (2 * D))
        worst_4 = max(worst_4, float(np.max(np.abs(sp.a - 2 * s0.a + sm.a))) / D**2)
    assert worst_3 <= 50.0 and worst_4 <= 500.0  # the budget's assumptions
    assert worst_v <= TOL_V, worst_v
    assert worst_a <= TOL_A, worst_a


def test_sampling_at_a_node_returns_the_node_ik_solution(
    panda: mf.Robot, circle_ref: TaskReference
) -> None:
    """At the grid nodes the interpolant takes the IK solution: its FK is the path point
    exactly (checked by pinocchio here), and the velocity is the task velocity."""
    t_nodes = circle_ref.nodes[0]
    for t in t_nodes[1:-1:37]:
        sample = circle_ref.sample(float(t))
        np.testing.assert_allclose(
            _fk(panda, sample.q).translation,
            circle_ref.desired_position(float(t)),
            rtol=0,
            atol=1e-11,
        )
        # task velocity: J6 qd_D equals the path's time derivative (central differences)
        model = panda.model
        data = model.createData()
        J = pin.computeFrameJacobian(
            model, data, sample.q, panda.ee_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        p_dot = (
            circle_ref.desired_position(float(t) + 1e-6)
            - circle_ref.desired_position(float(t) - 1e-6)
        ) / 2e-6
        np.testing.assert_allclose(J[:3] @ sample.v, p_dot, rtol=0, atol=1e-7)


def test_reference_is_on_the_surface_and_on_the_path(
    panda: mf.Robot, home: np.ndarray, circle_ref: TaskReference, trapezoid: TrapezoidalScaling
) -> None:
    plane = Plane(home, (0.0, 0.0, 1.0))
    for t in np.linspace(0.0, 2.0, 157):
        M = _fk(panda, circle_ref.sample(float(t)).q)
        assert abs(float(plane.value(M)[0])) <= 1e-9
        expected = _circle_point(home, trapezoid(float(t))[0])
        assert np.linalg.norm(M.translation - expected) <= 1e-9, t
    # at rest before and after the path
    assert np.all(circle_ref.sample(-1.0).v == 0.0)
    np.testing.assert_allclose(_fk(panda, circle_ref.sample(5.0).q).translation, home, atol=1e-9)


def test_normal_orientation_points_the_tool_into_the_plane(
    panda: mf.Robot, circle_ref: TaskReference
) -> None:
    for t in np.linspace(0.0, 2.0, 41):
        axis = _fk(panda, circle_ref.sample(float(t)).q).rotation[:, 2]  # hand z, tool axis
        assert float(axis @ np.array([0.0, 0.0, 1.0])) <= -1.0 + 1e-12


def test_normal_orientation_follows_a_curved_surface() -> None:
    """UR5 on a quarter latitude circle of a ball: tool0's z axis points at the centre."""
    ur5 = mf.Robot.from_example("ur5", "tool0")
    p = np.asarray(ur5.state_at(np.array(UR5_POSTURE)).position)
    th, R = math.pi / 6, 0.3
    n0 = np.array([0.0, math.sin(th), math.cos(th)])
    centre = p - R * n0
    sphere = Sphere(centre, R)
    path = latitude_circle(centre.tolist(), R, th, start_angle=math.pi / 2, turns=0.25)
    ref = TaskReference(ur5, sphere, path, QuinticScaling(1.0), posture=UR5_POSTURE)
    for t in np.linspace(0.0, 1.0, 41):
        M = _fk(ur5, ref.sample(float(t)).q)
        assert abs(float(sphere.value(M)[0])) <= 1e-9
        outward = (M.translation - centre) / np.linalg.norm(M.translation - centre)
        axis = M.rotation[:, 2]
        assert np.linalg.norm(np.cross(axis, outward)) <= 1e-9 and float(axis @ outward) < 0


def test_fixed_orientation_keeps_the_start_orientation(panda: mf.Robot, home: np.ndarray) -> None:
    plane = Plane(home, (0.0, 0.0, 1.0))
    path = circle_on_plane(home - np.array([0.05, 0.0, 0.0]), (0.0, 0.0, 1.0), 0.05)
    ref = TaskReference(panda, plane, path, QuinticScaling(1.0), orientation="fixed")
    R0 = _fk(panda, panda.q_ref).rotation  # the posture's (q_start's) orientation
    for t in np.linspace(0.0, 1.0, 41):
        M = _fk(panda, ref.sample(float(t)).q)
        assert np.linalg.norm(pin.log3(R0.T @ M.rotation)) <= 1e-9
        assert abs(float(plane.value(M)[0])) <= 1e-9


# ---------------------------------------------------------------------- breakpoints
def test_task_space_derivatives_are_consistent_on_both_sides_of_each_breakpoint(
    panda: mf.Robot, home: np.ndarray, circle_ref: TaskReference, trapezoid: TrapezoidalScaling
) -> None:
    """``J v_D`` and ``J a_D + Jdot v_D`` equal ``dp/dt`` and ``d2p/dt2`` of the path on each
    side of the breakpoints, where ``s''`` (hence ``a_D``) jumps; a stencil straddling the
    jump would smear it (an error of half the jump, 0.42 m/s^2 here)."""
    model, data, fid = panda.model, panda.model.createData(), panda.ee_frame_id
    nodes = circle_ref.nodes[0]
    for tb in trapezoid.breakpoints:
        assert np.min(np.abs(nodes - tb)) <= 1e-12  # the breakpoint is a grid node
        sides = []
        for t in (tb - 0.0025, tb - 1e-9, tb + 1e-9, tb + 0.0025):
            smp = circle_ref.sample(t)
            pin.forwardKinematics(model, data, smp.q, smp.v, smp.a)
            pin.updateFramePlacement(model, data, fid)
            vel = pin.getFrameVelocity(model, data, fid, LWA).linear
            acc = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear
            s, sd, sdd = trapezoid(t)
            th = 2 * math.pi * s
            dp = 2 * math.pi * RADIUS * np.array([-math.sin(th), math.cos(th), 0.0])
            ddp = -((2 * math.pi) ** 2) * RADIUS * np.array([math.cos(th), math.sin(th), 0.0])
            assert np.max(np.abs(vel - dp * sd)) <= 1e-8, t
            assert np.max(np.abs(acc - (ddp * sd**2 + dp * sdd))) <= 1e-5, t
            sides.append(smp)
        left, right = sides[1], sides[2]
        # C1 across the breakpoint up to the one-sided 7-point stencils' error: each side's
        # node velocity is an O(h^6) estimate of the same derivative (measured ~8e-7 rad/s
        # apart, in the task's null space: the task velocity above agrees to 1e-8 m/s)
        assert np.max(np.abs(left.v - right.v)) <= 2e-6
        assert np.max(np.abs(left.a - right.a)) > 0.1  # and the acceleration jumps
        # joint-space finite differences inside each side's first interval
        for t in (tb - 0.0025, tb + 0.0025):
            s0, sp, sm = circle_ref.sample(t), circle_ref.sample(t + D), circle_ref.sample(t - D)
            assert np.max(np.abs(pin.difference(model, sm.q, sp.q) / (2 * D) - s0.v)) <= TOL_V
            assert np.max(np.abs((sp.v - sm.v) / (2 * D) - s0.a)) <= TOL_A


# ---------------------------------------------------------------------- rejected paths
def _where(message: str) -> tuple[float, np.ndarray]:
    """The time and the point an error message reports."""
    t = re.search(r"at t = ([-0-9.e+]+) s", message)
    point = re.search(r"point \[([^\]]+)\]", message)
    assert t is not None and point is not None, message
    return float(t.group(1)), np.array([float(x) for x in point.group(1).split(",")])


def test_a_path_off_the_surface_is_rejected_with_time_and_point(
    panda: mf.Robot, home: np.ndarray
) -> None:
    plane = Plane(home, (0.0, 0.0, 1.0))
    high = home + np.array([-RADIUS, 0.0, 0.01])  # 1 cm above the table
    path = circle_on_plane(high, (0.0, 0.0, 1.0), RADIUS)
    with pytest.raises(InvalidReferenceError, match="leaves the surface") as info:
        TaskReference(panda, plane, path, QuinticScaling(1.0))
    message = str(info.value)
    t, point = _where(message)
    assert t == 0.0
    np.testing.assert_allclose(point, path(0.0), atol=1e-6)
    assert "|h| = 0.01" in message


def test_a_path_out_of_reach_is_rejected_with_time_and_point(
    panda: mf.Robot, home: np.ndarray
) -> None:
    plane = Plane(home, (0.0, 0.0, 1.0))
    far = home + np.array([3.0, 0.0, 0.0])  # on the table, 3 m away
    path = circle_on_plane(far, (0.0, 0.0, 1.0), RADIUS)
    with pytest.raises(InvalidReferenceError, match="leaves the workspace") as info:
        TaskReference(panda, plane, path, QuinticScaling(1.0))
    t, point = _where(str(info.value))
    assert t == 0.0
    np.testing.assert_allclose(point, path(0.0), atol=1e-6)


def test_a_path_crossing_a_joint_limit_is_rejected_with_the_joint() -> None:
    """The 6-joint arm with its base yaw limited to +-0.05 rad: a circle of radius 8 cm
    around the tool needs a yaw of up to ~0.19 rad."""
    urdf = spatial_arm_urdf().replace('lower="-2.9" upper="2.9"', 'lower="-0.05" upper="0.05"', 1)
    arm = mf.Robot.from_urdf(urdf, "tool")
    assert arm.model.upperPositionLimit[0] == pytest.approx(0.05)
    p = np.asarray(arm.state_at(np.array(SPATIAL_ARM_POSTURE)).position)
    plane = Plane(p, (0.0, 0.0, 1.0))
    path = circle_on_plane(p - np.array([0.08, 0.0, 0.0]), (0.0, 0.0, 1.0), 0.08)
    scaling = QuinticScaling(1.0)
    with pytest.raises(InvalidReferenceError, match="position limit of joint 'joint1'") as info:
        TaskReference(arm, plane, path, scaling, posture=SPATIAL_ARM_POSTURE)
    message = str(info.value)
    t = float(re.search(r"at t = ([-0-9.e+]+) s", message).group(1))  # type: ignore[union-attr]
    q = float(re.search(r"\(q = ([-0-9.e+]+),", message).group(1))  # type: ignore[union-attr]
    assert 0.0 < t < 1.0 and abs(q) > 0.05
    where = re.search(r"near the point \[([^\]]+)\]", message)
    assert where is not None
    point = np.array([float(x) for x in where.group(1).split(",")])
    np.testing.assert_allclose(point, path(scaling(t)[0]), atol=2e-3)  # 4 decimals, t rounded


def test_planar_workspace_reference_follows_the_path() -> None:
    """A planar arm (workspace "xyrz"): the task rows are the workspace's (x, y, rz), so the
    3-DOF arm on a line of the plane has a square task; FK of q_D(t) is on the path with the
    start orientation."""
    robot = mf.Robot.from_urdf(mf.planar_arm_urdf(3, 0.4), "ee", workspace="xyrz")
    q0 = np.array([0.3, 1.2, 0.8])
    model = robot.model
    data = model.createData()
    fid = robot.ee_frame_id
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacement(model, data, fid)
    p0 = np.array(data.oMf[fid].translation)
    R0 = np.array(data.oMf[fid].rotation)

    def line(s: float) -> np.ndarray:
        return p0 + np.array([-0.1 * s, 0.0, 0.0])

    ref = TaskReference(
        robot, Plane(p0, (0.0, 1.0, 0.0)), line, 1.0, orientation="fixed", q_start=q0, posture=q0
    )
    for t in np.linspace(0.0, 1.0, 23):
        q = ref.sample(float(t)).q
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        np.testing.assert_allclose(
            data.oMf[fid].translation, ref.desired_position(float(t)), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(data.oMf[fid].rotation, R0, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------- pickling
def test_a_task_reference_pickles_to_the_same_samples(circle_ref: TaskReference) -> None:
    """A reference (and a controller built on it) goes to process-pool workers: the copy
    samples the same ``q_D``, ``qd_D``, ``qdd_D`` at every time, inside and past the path."""
    copy = pickle.loads(pickle.dumps(circle_ref))
    t0, T = circle_ref.t0, circle_ref.duration
    for t in np.linspace(t0 - 0.1, t0 + T + 0.1, 97):
        a, b = circle_ref.sample(float(t)), copy.sample(float(t))
        np.testing.assert_array_equal(np.concatenate([b.q, b.v, b.a]),
                                      np.concatenate([a.q, a.v, a.a]))  # fmt: skip
