"""Rigid motions of the surface frame: Oscillation, Rotation, FunctionMotion."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from motionforce.constraints import FunctionMotion, Oscillation, RigidMotion, Rotation
from motionforce.errors import ConstraintError, ConstraintOutputError

# Central differences in time, independent of the package: step 1e-5 s for the velocity
# (truncation ~1e-10 w^3, round-off ~1e-11), 1e-4 s for the acceleration (~1e-9, ~1e-8).
DT1, DT2 = 1e-5, 1e-4


def _fd_velocity(motion: RigidMotion, t: float) -> np.ndarray:
    plus, minus = motion.placement(t + DT1), motion.placement(t - DT1)
    v = (plus.translation - minus.translation) / (2 * DT1)
    Rdot = (plus.rotation - minus.rotation) / (2 * DT1)
    W = Rdot @ motion.placement(t).rotation.T
    return np.concatenate([v, [W[2, 1], W[0, 2], W[1, 0]]])


def _fd_acceleration(motion: RigidMotion, t: float) -> np.ndarray:
    plus, minus = motion.velocity(t + DT2), motion.velocity(t - DT2)
    return (plus - minus) / (2 * DT2)


def _motions() -> list[RigidMotion]:
    return [
        Oscillation((0.0, 0.0, 2.0), 0.05, 2.0),
        Oscillation((1.0, 1.0, 0.0), -0.1, 3.0, phase=0.4),
        Rotation((0.0, 0.0, 1.0), (0.2, -0.1, 0.0), 1.5),
        Rotation((1.0, 2.0, -1.0), (0.5, 0.5, 0.5), -0.7),
    ]


def test_oscillation_placement_is_sinusoidal_translation() -> None:
    osc = Oscillation((0.0, 0.0, 1.0), 0.05, 2.0)
    M = osc.placement(0.3)
    np.testing.assert_allclose(M.translation, [0.0, 0.0, 0.05 * np.sin(0.6)], rtol=1e-15)
    np.testing.assert_array_equal(M.rotation, np.eye(3))


def test_oscillation_direction_is_normalised() -> None:
    osc = Oscillation((3.0, 4.0, 0.0), 1.0, 1.0, phase=np.pi / 2)
    np.testing.assert_allclose(osc.placement(0.0).translation, [0.6, 0.8, 0.0], rtol=1e-15)


def test_rotation_keeps_the_axis_points_fixed() -> None:
    rot = Rotation((0.0, 1.0, 1.0), (0.3, 0.2, -0.1), 2.0)
    point_on_axis = np.array([0.3, 0.2, -0.1]) + 0.7 * np.array([0.0, 1.0, 1.0])
    np.testing.assert_allclose(rot.placement(1.3).act(point_on_axis), point_on_axis, atol=1e-15)


def test_rotation_is_identity_at_time_zero() -> None:
    M = Rotation((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), 3.0).placement(0.0)
    assert M.isApprox(pin.SE3.Identity(), 1e-15)


def test_rotation_angle_grows_at_rate() -> None:
    M = Rotation((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.5).placement(2.0)
    np.testing.assert_allclose(pin.log3(M.rotation), [0.0, 0.0, 1.0], atol=1e-15)


@pytest.mark.parametrize("index", range(4))
def test_velocity_matches_finite_differences(index: int) -> None:
    motion = _motions()[index]
    for t in (0.0, 0.37, 2.1):
        np.testing.assert_allclose(motion.velocity(t), _fd_velocity(motion, t), atol=1e-8)


@pytest.mark.parametrize("index", range(4))
def test_acceleration_matches_finite_differences(index: int) -> None:
    motion = _motions()[index]
    for t in (0.0, 0.37, 2.1):
        np.testing.assert_allclose(motion.acceleration(t), _fd_acceleration(motion, t), atol=1e-7)


@pytest.mark.parametrize("index", range(4))
def test_state_matches_separate_methods(index: int) -> None:
    motion = _motions()[index]
    M, v, a = motion.state(0.8)
    assert M.isApprox(motion.placement(0.8), 1e-15)
    np.testing.assert_allclose(v, motion.velocity(0.8), rtol=0, atol=1e-15)
    np.testing.assert_allclose(a, motion.acceleration(0.8), rtol=0, atol=1e-15)


def _wobble(t: float) -> pin.SE3:
    """A motion with known derivatives: rotation about z by 0.5 sin 2t, translation 0.1 sin 2t."""
    return pin.SE3(
        pin.exp3(np.array([0.0, 0.0, 0.5 * np.sin(2 * t)])),
        np.array([0.1 * np.sin(2 * t), 1.0, 0.3 * np.cos(2 * t)]),
    )


def _wobble_velocity(t: float) -> np.ndarray:
    return np.array([0.2 * np.cos(2 * t), 0.0, -0.6 * np.sin(2 * t), 0.0, 0.0, np.cos(2 * t)])


def _wobble_acceleration(t: float) -> np.ndarray:
    return np.array(
        [-0.4 * np.sin(2 * t), 0.0, -1.2 * np.cos(2 * t), 0.0, 0.0, -2.0 * np.sin(2 * t)]
    )


@pytest.mark.parametrize("t", [0.0, 0.41, 1.7])
def test_function_motion_velocity_reaches_stated_accuracy(t: float) -> None:
    np.testing.assert_allclose(FunctionMotion(_wobble).velocity(t), _wobble_velocity(t), atol=1e-11)


@pytest.mark.parametrize("t", [0.0, 0.41, 1.7])
def test_function_motion_acceleration_reaches_stated_accuracy(t: float) -> None:
    np.testing.assert_allclose(
        FunctionMotion(_wobble).acceleration(t), _wobble_acceleration(t), atol=1e-9
    )


def test_function_motion_differentiates_a_given_velocity() -> None:
    motion = FunctionMotion(_wobble, velocity_fn=_wobble_velocity)
    np.testing.assert_allclose(motion.acceleration(0.6), _wobble_acceleration(0.6), atol=1e-11)


def test_function_motion_uses_given_derivatives() -> None:
    motion = FunctionMotion(_wobble, lambda t: np.arange(6.0), lambda t: np.ones(6))
    _, v, a = motion.state(0.2)
    np.testing.assert_array_equal(v, np.arange(6.0))
    np.testing.assert_array_equal(a, np.ones(6))


def test_function_motion_state_matches_separate_methods() -> None:
    motion = FunctionMotion(_wobble)
    _, v, a = motion.state(0.9)
    np.testing.assert_allclose(v, motion.velocity(0.9), rtol=0, atol=1e-15)
    np.testing.assert_allclose(a, motion.acceleration(0.9), rtol=0, atol=1e-15)


def test_function_motion_rejects_non_se3_output() -> None:
    motion = FunctionMotion(lambda t: np.eye(4))
    with pytest.raises(
        ConstraintOutputError,
        match=r"placement_fn returned ndarray at t=0.5, expected a pinocchio.SE3",
    ):
        motion.placement(0.5)


def test_function_motion_rejects_wrong_velocity_shape() -> None:
    motion = FunctionMotion(_wobble, velocity_fn=lambda t: np.zeros(3))
    with pytest.raises(
        ConstraintOutputError,
        match=r"velocity_fn returned an array of shape \(3,\) at t=0.0, expected shape \(6,\)",
    ):
        motion.velocity(0.0)


def test_function_motion_rejects_non_callable() -> None:
    with pytest.raises(ConstraintError, match="placement_fn must be a callable of t"):
        FunctionMotion(pin.SE3.Identity())  # type: ignore[arg-type]


def test_oscillation_rejects_zero_direction() -> None:
    with pytest.raises(ConstraintError, match="Oscillation direction must be a non-zero vector"):
        Oscillation((0.0, 0.0, 0.0), 0.1, 1.0)


def test_rotation_rejects_zero_axis() -> None:
    with pytest.raises(ConstraintError, match="Rotation axis must be a non-zero vector"):
        Rotation((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0)


def test_function_motion_rejects_bad_step() -> None:
    with pytest.raises(ConstraintError, match=r"FunctionMotion step must be > 0.*got -0.001"):
        FunctionMotion(_wobble, step=-1e-3)
