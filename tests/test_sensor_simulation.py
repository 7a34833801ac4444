"""motionforce.sensor.simulation: sampling, hold, delay, noise and faults of a sampled sensor.

References: the forward model's reading (checked against hand-computed cases in
test_sensor_model.py) at the instants the sensor samples, with a truth that changes at every
loop period (a ramp), so that each held or delayed value identifies the sample it came from.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from test_sensor_model import ONE_JOINT  # the one-joint arm with a flange and a tool tip

import motionforce as mf
from motionforce.errors import SensorError
from motionforce.sensor import ForceTorqueSensor, SensorSimulator, Tool

T = 1e-3  # loop period, s
BIAS = np.array([0.5, -0.5, 1.0, 0.01, 0.02, -0.03])


@pytest.fixture(scope="module")
def sensor() -> ForceTorqueSensor:
    robot = mf.Robot.from_urdf(ONE_JOINT, "tip")
    return ForceTorqueSensor(robot, "flange", tool=Tool(0.5, (0, 0, 0.04)), bias=BIAS)


def press(k: int) -> np.ndarray:
    """The true omega_c at loop period k: a ramp of the pressing force, 1 N per period."""
    return np.array([0.0, 0.0, -float(k), 0.0, 0.0, 0.0])


def run(sim: SensorSimulator, n: int, q: float = 0.3) -> np.ndarray:
    return np.array([sim.read(k * T, [q], press(k)) for k in range(n)])


def truth(sensor: ForceTorqueSensor, k: int, q: float = 0.3) -> np.ndarray:
    return sensor.reading(sensor.pose([q]), press(k))


def test_without_rate_delay_or_noise_the_output_is_the_static_reading(
    sensor: ForceTorqueSensor,
) -> None:
    out = run(SensorSimulator(sensor), 5)
    np.testing.assert_array_equal(out, [truth(sensor, k) for k in range(5)])


def test_a_slower_sensor_holds_each_sample_until_the_next(sensor: ForceTorqueSensor) -> None:
    sim = SensorSimulator(sensor, rate=250.0)  # a sample every 4 loop periods
    out = run(sim, 12)
    expected = [truth(sensor, 4 * (k // 4)) for k in range(12)]
    np.testing.assert_array_equal(out, expected)
    assert sim.samples == 3


def test_a_delay_outputs_the_sample_taken_that_many_samples_earlier(
    sensor: ForceTorqueSensor,
) -> None:
    out = run(SensorSimulator(sensor, rate=500.0, delay=2), 12)  # samples at k = 0, 2, 4...
    # sample j is taken at k = 2 j; output after sample j is sample j - 2 (sample 0 before)
    expected = [truth(sensor, 2 * max(k // 2 - 2, 0)) for k in range(12)]
    np.testing.assert_array_equal(out, expected)


def test_a_sensor_faster_than_the_loop_delays_by_its_own_samples(
    sensor: ForceTorqueSensor,
) -> None:
    sim = SensorSimulator(sensor, rate=2000.0, delay=2)  # 2 samples = 1 loop period
    out = run(sim, 6)
    np.testing.assert_array_equal(out[1:], [truth(sensor, k - 1) for k in range(1, 6)])
    assert sim.samples == 11


def test_noise_is_seeded_unbiased_and_of_the_given_std_per_axis(
    sensor: ForceTorqueSensor,
) -> None:
    std = np.array([0.05, 0.1, 0.2, 0.001, 0.002, 0.004])
    a = np.array([SensorSimulator(sensor, noise=std, seed=7).read(0.0, [0.3], None)])
    b = np.array([SensorSimulator(sensor, noise=std, seed=7).read(0.0, [0.3], None)])
    np.testing.assert_array_equal(a, b)
    sim = SensorSimulator(sensor, noise=std, seed=8)
    clean = sensor.reading(sensor.pose([0.3]))
    out = np.array([sim.read(k * T, [0.3], None) for k in range(4000)]) - clean
    np.testing.assert_allclose(out.std(axis=0), std, rtol=0.05)
    assert np.all(np.abs(out.mean(axis=0)) < 4 * std / math.sqrt(4000))
    np.testing.assert_allclose(
        SensorSimulator(sensor, noise=(0.05, 0.002)).noise, [0.05] * 3 + [0.002] * 3
    )


def test_a_flipped_sign_fault_reads_the_opposite_load(sensor: ForceTorqueSensor) -> None:
    sim = SensorSimulator(sensor, flip_sign=True)
    w = press(10)
    reading = sim.read(0.0, [0.3], w)
    np.testing.assert_allclose(reading - BIAS, -(sensor.reading(sensor.pose([0.3]), w) - BIAS))
    # the nominal model compensates it into -omega_c + 2 X^-1 G: F_z = +10 N (a pull) plus
    # twice the tool's weight (-4.905 N along z)
    seen = sensor.wrench(sensor.pose([0.3]), reading)
    assert seen[2] == pytest.approx(10.0 - 2 * 0.5 * 9.81, rel=1e-12)
    assert "flipped sign" in repr(sim)


def test_a_frame_error_fault_reads_in_the_rotated_frame(sensor: ForceTorqueSensor) -> None:
    rz = pin.utils.rpyToMatrix(0.0, 0.0, math.pi / 2)
    sim = SensorSimulator(sensor, frame_error=rz)
    w = np.array([2.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    reading = sim.read(0.0, [0.3], w) - BIAS
    nominal = sensor.reading(sensor.pose([0.3]), w) - BIAS
    # the true frame is turned +90 deg about z: its x is the nominal y, its y the nominal -x
    np.testing.assert_allclose(reading[:3], [nominal[1], -nominal[0], nominal[2]], atol=1e-12)
    np.testing.assert_allclose(reading[3:], [nominal[4], -nominal[3], nominal[5]], atol=1e-12)
    assert "frame error" in repr(sim)


def test_reset_restarts_the_clock_and_the_delay_line(sensor: ForceTorqueSensor) -> None:
    sim = SensorSimulator(sensor, rate=1000.0, delay=3)
    run(sim, 10)
    sim.reset()
    np.testing.assert_array_equal(sim.read(0.0, [0.3], press(7)), truth(sensor, 7))
    assert sim.samples == 1


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"rate": 0.0}, ["rate", "> 0", "rate=1000"]),
        ({"rate": "fast"}, ["rate", "'fast'"]),
        ({"delay": -1}, ["delay", ">= 0", "-1"]),
        ({"delay": 1.5}, ["delay", "1.5", "integer"]),
        ({"noise": (0.05, -0.1)}, ["noise", "-0.1", ">= 0"]),
        ({"noise": [0.1, 0.1, 0.1]}, ["noise", "(6,)", "(force_std, torque_std)"]),
        ({"seed": "a"}, ["seed", "'a'", "seed=0"]),
        ({"flip_sign": "yes"}, ["flip_sign", "'yes'"]),
        ({"frame_error": np.eye(2)}, ["frame_error", "(3, 3)"]),
    ],
)
def test_bad_simulator_arguments_are_rejected(
    sensor: ForceTorqueSensor, kwargs: dict, words: list
) -> None:
    with pytest.raises(SensorError) as err:
        SensorSimulator(sensor, **kwargs)
    for word in words:
        assert word in str(err.value)


def test_time_going_back_or_a_bad_sensor_is_rejected(sensor: ForceTorqueSensor) -> None:
    sim = SensorSimulator(sensor)
    sim.read(1.0, [0.3], None)
    with pytest.raises(SensorError, match=r"t=0.5 s is before the previous read at t=1.0 s"):
        sim.read(0.5, [0.3], None)
    with pytest.raises(SensorError, match="t must be a real number"):
        sim.read("now", [0.3], None)  # type: ignore[arg-type]
    with pytest.raises(SensorError, match="ForceTorqueSensor, got NoneType"):
        SensorSimulator(None)  # type: ignore[arg-type]
