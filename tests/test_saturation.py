"""motionforce.saturation: the motion scale of the torque rule and the velocity governor.

Checked against independent facts: a dense search for the scale (the closed form's
answer), the UR5 URDF's effort and velocity limits along a simulated 0.4 rad step, and the
governor's defining bound (the velocity reached in one velocity-loop time constant).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest

from motionforce import (
    ConstraintForce,
    ConstraintManifold,
    FixedJoint,
    Gains,
    MotionForceController,
    Robot,
    Simulator,
)
from motionforce.constraints import Plane
from motionforce.errors import TorqueLimitError
from motionforce.saturation import motion_scale

UR5_Q = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.2])


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_example("ur5", "tool0")


def _step(ur5: Robot, **kw: Any) -> tuple[MotionForceController, np.ndarray]:
    """The issue-13 case: a 0.4 rad step of every joint on a plane, poles -60, 10 N."""
    p = np.asarray(ur5.state_at(UR5_Q).position, dtype=float)
    plane = Plane(p, (0.0, 0.0, 1.0))
    man = ConstraintManifold(ur5, plane)
    q0 = man.project(UR5_Q, 0.0)[0]
    target = man.project(q0 + 0.4, 0.0)[0]
    ctrl = MotionForceController(
        ur5, plane, FixedJoint(target), ConstraintForce(10.0),
        Gains.from_poles([-60.0] * 3, force="robust"), **kw,
    )  # fmt: skip
    return ctrl, q0


def test_motion_scale_is_the_largest_fitting_scale() -> None:
    rng = np.random.default_rng(13)
    grid = np.linspace(0.0, 1.0, 100001)
    for _ in range(40):
        L = rng.uniform(1.0, 5.0, 4)
        kept = rng.uniform(-0.9, 0.9, 4) * L
        scaled = rng.normal(0.0, 10.0, 4)
        s, clipped = motion_scale(kept, scaled, L)
        fit = np.all(np.abs(kept[:, None] + grid[None, :] * scaled[:, None]) <= L[:, None], 0)
        assert not clipped
        assert s == pytest.approx(float(grid[fit].max()), abs=1e-5)  # the dense search


def test_motion_scale_reports_a_row_whose_kept_part_does_not_fit() -> None:
    s, clipped = motion_scale(np.array([3.0, 0.0]), np.array([1.0, 4.0]), np.array([2.0, 2.0]))
    assert clipped
    assert s == pytest.approx(0.5)  # the largest scale of the row that still fits


@pytest.mark.parametrize(
    ("limits", "word"),
    [("fast", "'fast'"), ([1.0, 2.0], "6 numbers"), (np.full(6, 0.0), "> 0")],
)
def test_bad_velocity_limits_raise_naming_the_value(ur5: Robot, limits: Any, word: str) -> None:
    with pytest.raises(TorqueLimitError, match=word):
        _step(ur5, velocity_limits=limits)


def test_governed_command_reaches_at_most_the_limit_in_one_time_constant(ur5: Robot) -> None:
    ctrl, q0 = _step(ur5, velocity_limits="urdf")
    V = np.array(ur5.model.velocityLimit)
    v = 0.5 * V * np.sign(np.arange(6) - 2.5)  # moving, inside the limits
    man = ctrl.manifold
    assert man is not None
    q, v = man.project(q0, 0.0, v)
    out = ctrl.evaluate(0.0, q, v)
    ms = out.manifold
    assert ms is not None
    assert out.velocity_scale < 1.0  # a 0.4 rad error asks for ~24 rad/s
    kd = float(ctrl.gains.kd[0])
    # the joint velocity the command reaches in 1 / K_D: v + J_g u / K_D
    ahead = v + (out.qdd_command - ms.accel_drift) / kd
    assert np.max(np.abs(ahead) / V) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_array_equal(out.integral_rate, np.zeros(6))  # no windup


def test_far_velocity_limits_leave_the_law_unchanged(ur5: Robot) -> None:
    free, q0 = _step(ur5)
    far, _ = _step(ur5, velocity_limits=np.full(6, 1e4))
    v = np.full(6, 0.1)
    a, b = free.evaluate(0.0, q0, v), far.evaluate(0.0, q0, v)
    assert b.velocity_scale == 1.0
    np.testing.assert_allclose(b.tau_free, a.tau_free, rtol=0, atol=1e-12)


def test_a_governed_step_stays_within_the_urdf_effort_and_velocity_limits(ur5: Robot) -> None:
    """The issue-13 step on the Simulator (1 kHz): with velocity_limits='urdf' the joints
    stay within the URDF's velocityLimit (without it they pass it), the torque within
    effortLimit, and the force does not overshoot by 50%."""
    V, E = np.array(ur5.model.velocityLimit), np.array(ur5.model.effortLimit)
    peak = {}
    for vlim in (None, "urdf"):
        ctrl, q0 = _step(ur5, torque_limits="urdf", velocity_limits=vlim)
        sim = Simulator(ctrl, mode="sampled", control_period=1e-3, substeps=2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            log = sim.run(q0, np.zeros(6), 0.2)
        peak[vlim] = float(np.max(np.abs(log.v) / V))
        assert np.all(np.abs(log.tau) <= E + 1e-9)
        assert log.saturation_count > 5
    assert peak[None] > 1.5  # torque limits alone: far past the velocity limits
    assert peak["urdf"] <= 1.0 + 2e-3  # the governor: at most the limit (one step's lag)
    assert np.max(-log.wrench[:, 2]) <= 15.0


def test_the_governor_bounds_free_motion_too(ur5: Robot) -> None:
    """Without a constraint (computed torque, Remark 4.1) the joints are the coordinates."""
    V = np.array(ur5.model.velocityLimit)
    ctrl = MotionForceController(
        ur5, None, FixedJoint(UR5_Q + 0.4), None, Gains.from_poles([-60.0] * 3),
        velocity_limits="urdf",
    )  # fmt: skip
    v = np.full(6, 0.5)
    out = ctrl.evaluate(0.0, UR5_Q, v)
    assert out.velocity_scale < 1.0
    ahead = v + out.qdd_command / float(ctrl.gains.kd[0])
    assert np.max(np.abs(ahead) / V) == pytest.approx(1.0, abs=1e-9)
