"""motionforce.sensor.calibration: least-squares identification of the bias and the tool.

References: the exact parameters from noiseless readings of the forward model (whose
readings are checked against hand-computed cases and Pinocchio in test_sensor_model.py);
the statistics of linear least squares (with the balanced six-pose set the bias error is
the noise / sqrt(N) per component); the issue's figures over a seeded set of noisy runs.

The issue's pose set (Panda, sensor on the flange ``panda_link8``): gravity along +z, +x,
-y, -x, +y and -z of the sensor frame (the reference posture, the flange horizontal at two
wrist angles on both sides, the flange up). Noise per sample: 0.05 N on each force axis,
0.0025 N m on each torque axis (0.05 N at a 5 cm lever arm); each pose's reading is the
mean of a 0.1 s dwell at 1 kHz (100 samples).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce.errors import CalibrationError
from motionforce.sensor import ForceTorqueSensor, SensorSimulator, Tool, calibrate

PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
TOOL = Tool(mass=1.2, com=(0.003, -0.002, 0.045))
BIAS = np.array([2.0, -1.5, 3.0, 0.05, -0.08, 0.02])
NOISE = (0.05, 0.0025)  # N, N m per sample
DWELL = 100  # samples at 1 kHz per pose


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand_tcp", locked_joints=PANDA_FINGERS)


def six_poses(robot: mf.Robot) -> list[np.ndarray]:
    """Gravity along +z, +x, -y, -x, +y, -z of the flange frame (q_ref: the flange down)."""
    poses = []
    for changes in (
        {},
        {5: 0.0, 6: 0.0},
        {5: 0.0, 6: math.pi / 2},
        {5: math.pi, 6: 0.0},
        {5: math.pi, 6: math.pi / 2},
        {1: -0.79, 3: -0.73, 5: 3.08},
    ):
        q = robot.q_ref
        for i, value in changes.items():
            q[i] = value
        poses.append(q)
    return poses


def dwell_readings(sim: SensorSimulator, poses: list[np.ndarray]) -> np.ndarray:
    """The mean reading over a dwell at each pose, read at 1 kHz (the user's loop)."""
    out = np.empty((len(poses), 6))
    t = 0.0
    for i, q in enumerate(poses):
        acc = np.zeros(6)
        for _ in range(DWELL):
            acc += sim.read(t, q, None)
            t += 1e-3
        out[i] = acc / DWELL
    return out


def test_the_six_poses_put_gravity_along_the_six_sensor_axes(panda: mf.Robot) -> None:
    sensor = ForceTorqueSensor(panda, "panda_link8")
    g = np.array([sensor.pose(q).gravity for q in six_poses(panda)]) / 9.81
    axes = [[0, 0, 1], [1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 1, 0], [0, 0, -1]]
    np.testing.assert_allclose(g, axes, atol=3e-3)


def test_noiseless_readings_give_the_exact_parameters(panda: mf.Robot) -> None:
    true = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS)
    poses = six_poses(panda)
    readings = [true.reading(true.pose(q)) for q in poses]
    cal = calibrate(ForceTorqueSensor(panda, "panda_link8"), poses, readings)
    assert cal.tool.mass == pytest.approx(TOOL.mass, rel=1e-12)
    np.testing.assert_allclose(cal.tool.com, TOOL.com, atol=1e-13)
    np.testing.assert_allclose(cal.bias, BIAS, atol=1e-12)
    assert cal.residual_force < 1e-12 and cal.residual_torque < 1e-12
    assert cal.condition_force < 1.01 and cal.condition_torque < 1.01
    assert cal.poses == 6 and cal.sensor.tool == cal.tool


def test_three_random_poses_and_a_minus_one_sign_are_enough(panda: mf.Robot) -> None:
    rng = np.random.default_rng(4)
    true = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS, sign=-1)
    poses = [panda.random_configuration(rng) for _ in range(3)]
    readings = [true.reading(true.pose(q)) for q in poses]
    cal = calibrate(true.replace(tool=Tool(), bias=np.zeros(6)), poses, readings)
    assert cal.tool.mass == pytest.approx(TOOL.mass, rel=1e-9)
    np.testing.assert_allclose(cal.tool.com, TOOL.com, atol=1e-9)
    np.testing.assert_allclose(cal.bias, BIAS, atol=1e-9)


def test_the_issue_figures_hold_over_twenty_seeded_calibrations(panda: mf.Robot) -> None:
    true = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS)
    blank = ForceTorqueSensor(panda, "panda_link8")
    poses = six_poses(panda)
    worst = np.zeros(3)
    for seed in range(20):
        sim = SensorSimulator(true, rate=1000.0, noise=NOISE, seed=seed)
        cal = calibrate(blank, poses, dwell_readings(sim, poses))
        errors = (
            np.abs(cal.bias[:3] - BIAS[:3]).max(),  # N
            abs(cal.tool.mass - TOOL.mass) / TOOL.mass,
            np.linalg.norm(cal.tool.com - TOOL.com),  # m
        )
        worst = np.maximum(worst, errors)
    # the issue's bounds: 0.02 N, 2 %, 2 mm; measured 0.0057 N, 0.034 %, 0.04 mm
    assert worst[0] < 0.01 and worst[1] < 0.002 and worst[2] < 2e-4


def test_the_bias_error_is_the_noise_over_sqrt_n_with_single_readings(panda: mf.Robot) -> None:
    """Least squares on the balanced set: std(b_F) = sigma / sqrt(6) (0.0204 N for 0.05 N)."""
    true = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS)
    blank = ForceTorqueSensor(panda, "panda_link8")
    poses = six_poses(panda)
    clean = np.array([true.reading(true.pose(q)) for q in poses])
    rng = np.random.default_rng(5)
    std = np.repeat(NOISE, 3)
    errors = np.array(
        [
            calibrate(blank, poses, clean + std * rng.standard_normal((6, 6))).bias - BIAS
            for _ in range(600)
        ]
    )
    measured = errors.std(axis=0)
    np.testing.assert_allclose(measured, std / math.sqrt(6), rtol=0.12)
    cal = calibrate(blank, poses, clean + std * rng.standard_normal((6, 6)))
    np.testing.assert_allclose(cal.bias_std, std / math.sqrt(6), rtol=0.6)  # from residuals


def test_poses_that_only_turn_about_the_vertical_raise_naming_mass_and_force_bias(
    panda: mf.Robot,
) -> None:
    sensor = ForceTorqueSensor(panda, "panda_link8", tool=TOOL)
    poses = []
    for angle in (0.0, 0.5, 1.0, -0.5, -1.0, 1.5):  # joint 1 and joint 7: vertical axes
        q = panda.q_ref
        q[0], q[6] = angle, q[6] - angle
        poses.append(q)
    readings = [sensor.reading(sensor.pose(q)) for q in poses]
    with pytest.raises(CalibrationError) as err:
        calibrate(sensor, poses, readings)
    text = str(err.value)
    for words in ("tool mass and the force bias", "same direction", "two different horizontal"):
        assert words in text


def test_gravity_on_one_line_raises_naming_the_unseen_centre_of_mass_direction(
    panda: mf.Robot,
) -> None:
    sensor = ForceTorqueSensor(panda, "panda_link8", tool=TOOL)
    down, _, _, _, _, up = six_poses(panda)
    poses = [down, up, down.copy(), up.copy()]
    readings = [sensor.reading(sensor.pose(q)) for q in poses]
    with pytest.raises(CalibrationError, match=r"centre of mass along the sensor-frame direction"):
        calibrate(sensor, poses, readings)


def test_a_flipped_sign_is_reported_as_a_negative_mass(panda: mf.Robot) -> None:
    true = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS, sign=-1)
    poses = six_poses(panda)
    readings = [true.reading(true.pose(q)) for q in poses]
    with pytest.raises(CalibrationError, match=r"-1\.2 kg.*negative.*sign=-1"):
        calibrate(true.replace(sign=1), poses, readings)


def test_a_wrong_sensor_frame_shows_as_a_large_residual(panda: mf.Robot) -> None:
    turned = pin.utils.rpyToMatrix(0.0, 0.0, math.radians(30.0))
    true = ForceTorqueSensor(panda, "panda_link8", tool=TOOL, bias=BIAS, offset=turned)
    poses = six_poses(panda)
    readings = [true.reading(true.pose(q)) for q in poses]
    cal = calibrate(ForceTorqueSensor(panda, "panda_link8"), poses, readings)
    # 30 deg about z moves the horizontal readings by 2 sin(15 deg) m g = 6.1 N: far above noise
    assert cal.residual_force > 1.0


def test_a_sensor_without_a_tool_gets_its_bias_and_no_centre_of_mass(panda: mf.Robot) -> None:
    true = ForceTorqueSensor(panda, "panda_link8", bias=BIAS)
    poses = six_poses(panda)
    rng = np.random.default_rng(6)
    clean = np.array([true.reading(true.pose(q)) for q in poses])
    cal = calibrate(true, poses, clean + 1e-3 * rng.standard_normal((6, 6)))
    assert cal.tool.mass < 1e-3
    np.testing.assert_array_equal(cal.tool.com, np.zeros(3))
    np.testing.assert_allclose(cal.bias, BIAS, atol=3e-3)


def test_bad_calibration_inputs_are_rejected(panda: mf.Robot) -> None:
    sensor = ForceTorqueSensor(panda, "panda_link8")
    poses = six_poses(panda)
    ok = np.zeros((6, 6))
    with pytest.raises(CalibrationError, match="at least 3 static poses, got 2"):
        calibrate(sensor, poses[:2], ok[:2])
    with pytest.raises(CalibrationError, match=r"readings must have shape \(6, 6\)"):
        calibrate(sensor, poses, np.zeros((5, 6)))
    with pytest.raises(CalibrationError, match="poses must be a sequence"):
        calibrate(sensor, 3, ok)  # type: ignore[arg-type]
    with pytest.raises(CalibrationError, match=r"poses\[1\] is a RobotState"):
        state = panda.state_at(poses[0])
        calibrate(sensor, [poses[0], state, poses[2]], ok[:3])  # type: ignore[list-item]
    with pytest.raises(CalibrationError, match=r"poses\[0\] is not a configuration"):
        calibrate(sensor, [[0.0, 1.0], poses[1], poses[2]], ok[:3])
    with pytest.raises(CalibrationError, match="ForceTorqueSensor, got str"):
        calibrate("sensor", poses, ok)  # type: ignore[arg-type]
    with pytest.raises(CalibrationError, match="max_condition"):
        calibrate(sensor, poses, ok, max_condition=-1.0)
    other = sensor.replace(offset=pin.utils.rpyToMatrix(0.1, 0.0, 0.0))
    with pytest.raises(CalibrationError, match=r"poses\[0\] is a SensorPose of a sensor"):
        calibrate(sensor, [other.pose(q) for q in poses], ok)
