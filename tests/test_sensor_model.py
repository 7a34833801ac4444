"""motionforce.sensor.model: the reading of a static tool and its compensation into omega_c.

References: hand-computed readings of a one-joint arm whose sensor frame is known exactly
(q = 0: the world's axes; q = pi/2: rotated 90 deg about x), Pinocchio's own wrench action
(``SE3.act`` / ``actInv`` on ``pinocchio.Force``) on the Panda at random poses, and
MuJoCo's force/torque sensors (another engine's statics) on a tool body at those poses.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce.errors import FrameNotFoundError, SensorError
from motionforce.sensor import ForceTorqueSensor, SensorPose, Tool

# one revolute joint about x at 0.5 m; the flange 0.3 m above it; the tool tip (the
# end-effector, where omega_c acts) 0.1 m below the flange and 0.05 m along x
ONE_JOINT = """<robot name="one_joint">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><origin xyz="0 0 0.15"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="flange"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.5"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="flange_joint" type="fixed"><parent link="arm"/><child link="flange"/>
    <origin xyz="0 0 0.3"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="flange"/><child link="tip"/>
    <origin xyz="0.05 0 -0.1"/></joint>
</robot>"""
PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
TOOL = Tool(mass=2.0, com=(0.01, 0.02, 0.05))
BIAS = np.array([0.3, -0.2, 0.1, 0.01, -0.02, 0.03])


@pytest.fixture(scope="module")
def arm() -> mf.Robot:
    return mf.Robot.from_urdf(ONE_JOINT, "tip")


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand_tcp", locked_joints=PANDA_FINGERS)


def test_tool_weight_at_world_axes_is_the_hand_computed_reading(arm: mf.Robot) -> None:
    sensor = ForceTorqueSensor(arm, "flange", tool=TOOL)
    reading = sensor.reading(sensor.pose([0.0]))
    # f = m g = (0, 0, -19.62) N; t = c x f = (0.02 * -19.62, -0.01 * -19.62, 0)
    np.testing.assert_allclose(reading, [0, 0, -19.62, -0.3924, 0.1962, 0], atol=1e-12)


def test_tool_weight_after_a_quarter_turn_about_x_is_the_hand_computed_reading(
    arm: mf.Robot,
) -> None:
    sensor = ForceTorqueSensor(arm, "flange", tool=TOOL)
    reading = sensor.reading(sensor.pose([math.pi / 2]))
    # R = Rx(90): gravity in sensor axes (0, -9.81, 0); t = c x (0, -19.62, 0)
    np.testing.assert_allclose(reading, [0, -19.62, 0, 0.981, 0, -0.1962], atol=1e-12)


def test_pressing_a_table_reads_the_reaction_and_its_moment(arm: mf.Robot) -> None:
    sensor = ForceTorqueSensor(arm, "flange")
    omega_c = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])  # the tip pushes the table down
    reading = sensor.reading(sensor.pose([0.0]), omega_c)
    # the table pushes the tool up: f = (0, 0, 10); t = (0.05, 0, -0.1) x (0, 0, 10)
    np.testing.assert_allclose(reading, [0, 0, 10, 0, -0.5, 0], atol=1e-12)


def test_sign_minus_one_negates_the_load_and_keeps_the_bias(arm: mf.Robot) -> None:
    plus = ForceTorqueSensor(arm, "flange", tool=TOOL, bias=BIAS)
    minus = plus.replace(sign=-1)
    w = np.array([1.0, -2.0, -10.0, 0.1, 0.2, -0.3])
    pose = plus.pose([0.4])
    np.testing.assert_allclose(minus.reading(pose, w) - BIAS, -(plus.reading(pose, w) - BIAS))


def test_a_mounting_offset_rotates_the_reading_into_the_sensor_axes(arm: mf.Robot) -> None:
    rz = pin.utils.rpyToMatrix(0.0, 0.0, math.pi / 2)  # sensor x = world y
    sensor = ForceTorqueSensor(arm, "flange", offset=rz)
    omega_c = np.array([3.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # tip pushes +x: table pushes -x
    reading = sensor.reading(sensor.pose([0.0]), omega_c)
    # f_world = (-3, 0, 0) -> sensor axes (0, 3, 0); t_world = (0.05, 0, -0.1) x (-3, 0, 0)
    # = (0, 0.3, 0) -> sensor axes (0.3, 0, 0)
    np.testing.assert_allclose(reading, [0, 3, 0, 0.3, 0, 0], atol=1e-12)


def test_the_reading_matches_pinocchios_wrench_action_on_the_panda(panda: mf.Robot) -> None:
    rng = np.random.default_rng(1)
    sensor = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS)
    for _ in range(5):
        q = panda.random_configuration(rng)
        w = rng.normal(size=6) * [10, 10, 10, 1, 1, 1]
        pose = sensor.pose(q)
        data = panda.model.createData()
        pin.framesForwardKinematics(panda.model, data, q)
        oMs = data.oMf[panda.model.getFrameId("panda_link8")]
        oMe = pin.SE3(np.eye(3), data.oMf[panda.ee_frame_id].translation)  # LWA frame
        oMc = pin.SE3(np.eye(3), oMs.act(TOOL.com))
        surface_on_tool = oMs.actInv(oMe.act(pin.Force(-w[:3], -w[3:])))
        weight = oMs.actInv(oMc.act(pin.Force(TOOL.mass * panda.gravity, np.zeros(3))))
        expected = (surface_on_tool + weight).vector + BIAS
        np.testing.assert_allclose(sensor.reading(pose, w), expected, atol=1e-12)


def test_the_reading_matches_mujocos_force_torque_sensor(panda: mf.Robot) -> None:
    """MuJoCo's ``force``/``torque`` sensors on a site of the tool body read the wrench its
    parent (the sensor) exerts on the tool: ``sign=-1`` here."""
    mujoco = pytest.importorskip("mujoco")
    sensor = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, sign=-1)
    rng = np.random.default_rng(1)

    def num(values: np.ndarray) -> str:
        return " ".join(f"{x:.17g}" for x in values)

    for _ in range(3):
        q = panda.random_configuration(rng)
        w = rng.normal(size=6) * [10, 10, 10, 1, 1, 1]
        pose = sensor.pose(q)
        quat = pin.Quaternion(pose.rotation)
        xml = f"""<mujoco><option gravity="{num(panda.gravity)}"/><worldbody>
          <body name="flange" pos="{num(pose.origin)}"
                quat="{num(np.array([quat.w, quat.x, quat.y, quat.z]))}">
            <body name="tool"><site name="s"/>
              <inertial pos="{num(TOOL.com)}" mass="{TOOL.mass}" diaginertia="0.01 0.01 0.01"/>
            </body></body></worldbody>
          <sensor><force site="s"/><torque site="s"/></sensor></mujoco>"""
        model = mujoco.MjModel.from_xml_string(xml)
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        force = -w[:3]  # the surface's reaction on the tool, applied at the tool tip
        data.xfrc_applied[2, :3] = force
        data.xfrc_applied[2, 3:] = -w[3:] + np.cross(pose.ee_origin - data.xipos[2], force)
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.sensordata, sensor.reading(pose, w), atol=1e-12)


def test_compensation_recovers_omega_c_exactly_without_noise(panda: mf.Robot) -> None:
    rng = np.random.default_rng(2)
    sensor = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS, sign=-1)
    for _ in range(5):
        pose = sensor.pose(panda.random_configuration(rng))
        w = rng.normal(size=6) * [10, 10, 10, 1, 1, 1]
        np.testing.assert_allclose(sensor.wrench(pose, sensor.reading(pose, w)), w, atol=1e-12)


def test_compensating_a_flipped_sensor_turns_a_push_into_a_pull(arm: mf.Robot) -> None:
    nominal = ForceTorqueSensor(arm, "flange", bias=BIAS)
    flipped = nominal.replace(sign=-1)
    pose = nominal.pose([0.0])
    push = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    seen = nominal.wrench(pose, flipped.reading(pose, push))
    np.testing.assert_allclose(seen, -push, atol=1e-12)  # no tool: X^-1 G = 0


def test_a_pose_from_an_updated_state_equals_the_pose_from_q(panda: mf.Robot) -> None:
    sensor = ForceTorqueSensor(panda, "panda_link8")
    q = panda.random_configuration(np.random.default_rng(3))
    state = panda.state_at(q)
    a, b = sensor.pose(state), sensor.pose(q)
    for x, y in zip(a[:4], b[:4], strict=True):
        np.testing.assert_allclose(x, y, atol=1e-14)
    np.testing.assert_allclose(a.ee_origin, state.position, atol=1e-14)


def test_workspace_components_are_zero_filled() -> None:
    planar = mf.Robot.from_urdf(mf.planar_arm_urdf(), "ee", workspace="xy", gravity=(0, -9.81, 0))
    frame = planar.model.frames[planar.ee_frame_id].name
    sensor = ForceTorqueSensor(planar, frame)
    pose = sensor.pose(planar.q_ref)
    np.testing.assert_array_equal(
        sensor.reading(pose, [1.0, 2.0]), sensor.reading(pose, [1.0, 2.0, 0, 0, 0, 0])
    )


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"mass": -1.0}, ["-1.0", ">= 0 kg", "Tool(mass="]),
        ({"mass": float("nan")}, ["nan", "Tool mass"]),
        ({"mass": "1"}, ["'1'", "Tool mass"]),
        ({"com": (0.0, 0.1)}, ["Tool com", "(3,)", "sensor frame"]),
    ],
)
def test_bad_tools_are_rejected_with_the_value_and_a_fix(kwargs: dict, words: list) -> None:
    with pytest.raises(SensorError) as err:
        Tool(**kwargs)
    for word in words:
        assert word in str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"sign": 2}, ["sign", "2", "sign=-1"]),
        ({"sign": True}, ["sign", "True"]),
        ({"bias": [1.0, 2.0]}, ["bias", "(6,)"]),
        ({"bias": [0, 0, 0, 0, 0, float("inf")]}, ["bias", "inf"]),
        ({"offset": np.ones((3, 3))}, ["offset", "rotation matrix", "rpyToMatrix"]),
        ({"offset": np.diag([1.0, 1.0, -1.0])}, ["offset", "det R = +1"]),
        ({"tool": 1.5}, ["tool", "float", "Tool(mass="]),
    ],
)
def test_bad_sensor_arguments_are_rejected(arm: mf.Robot, kwargs: dict, words: list) -> None:
    with pytest.raises(SensorError) as err:
        ForceTorqueSensor(arm, "flange", **kwargs)
    for word in words:
        assert word in str(err.value)


def test_an_unknown_frame_names_the_closest_frames(arm: mf.Robot) -> None:
    with pytest.raises(FrameNotFoundError, match=r"'flang'.*'flange'"):
        ForceTorqueSensor(arm, "flang")
    with pytest.raises(SensorError, match=r"Robot\.from_urdf"):
        ForceTorqueSensor("arm", "flange")  # type: ignore[arg-type]


def test_bad_poses_readings_and_wrenches_are_rejected(arm: mf.Robot, panda: mf.Robot) -> None:
    sensor = ForceTorqueSensor(arm, "flange")
    pose = sensor.pose([0.0])
    other = sensor.replace(offset=pin.utils.rpyToMatrix(0.0, 0.0, 0.1))
    with pytest.raises(SensorError, match="another frame or with another mounting"):
        other.wrench(pose, np.zeros(6))
    with pytest.raises(SensorError, match="SensorPose, got ndarray"):
        sensor.reading(np.zeros(6))  # type: ignore[arg-type]
    with pytest.raises(SensorError, match=r"reading must have shape \(6,\)"):
        sensor.wrench(pose, np.zeros(3))
    with pytest.raises(SensorError, match="omega_c"):
        sensor.reading(pose, [1.0, 2.0])
    with pytest.raises(SensorError, match="not to the sensor's robot 'one_joint'"):
        sensor.pose(panda.state_at(panda.q_ref))
    with pytest.raises(mf.MotionForceError, match="q"):
        sensor.pose([0.0, 1.0])
    assert isinstance(pose, SensorPose)
