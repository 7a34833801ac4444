"""Tests of :class:`motionforce.MotionForceController` (eqn 4.24, with 16' for moving surfaces).

Every expected torque is assembled here from plain Pinocchio (``crba``,
``nonLinearEffects``, ``computeFrameJacobian`` in ``LOCAL_WORLD_ALIGNED``,
``getFrameClassicalAcceleration``, ``rnea``) and from manifold terms derived by hand:

* the paper's planar arm on the circle ``x^2 + y^2 = l^2`` (Section 5, docs/method.md 5.5):
  ``q2 = -2 pi / 3``, ``J_g = [1 0]'``, ``Jdot_g = 0``, force subspace = the radial line;
* a UR5 on a plane oscillating along its unit normal ``n``,
  ``h = n . (p - p0) - a sin(w t)``: ``A = n' J_lin``, ``h_t = -a w cos(w t)``,
  ``gamma = n . (Jdot_lin qd) + a w^2 sin(w t)``, so ``J_g = [I; -A2^-1 A1]`` and the
  acceleration drift is ``[0; -A2^-1 gamma]`` (eqns 3.5', 3.7'', 16').

Sign conventions: :mod:`motionforce.conventions` (wrench ON the surface) and
:mod:`motionforce.constraints.base` (normals into free space).
"""

from __future__ import annotations

import functools
import pickle
import warnings
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from motionforce import (
    ConstraintForce,
    ConstraintManifold,
    FixedJoint,
    ForceReferenceWarning,
    Gains,
    JointFunction,
    LowPassWrenchFilter,
    MotionForceController,
    Robot,
    SampledForceLoopWarning,
    Simulator,
    WrenchFunction,
    planar_arm_urdf,
)
from motionforce._compiled import compiled_step_module
from motionforce.constraints import Circle, Moving, Oscillation, Plane
from motionforce.errors import (
    GainError,
    InvalidReferenceError,
    NonFiniteError,
    ShapeError,
    TorqueLimitError,
)
from motionforce.friction import MeasuredFriction

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
Q2_ON_CIRCLE = -2.0 * np.pi / 3.0  # docs/method.md 5.5: |p| = l for l = 1
ALPHA = 5.0  # the paper's force amplitude (Section 5)
UR5_Q = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.2])  # a comfortable, non-singular pose
AMP, OMEGA = 0.05, 2.0  # surface oscillation a sin(w t)
# Torques are sums of O(10) products of O(1..10) terms: 1e-10 N m leaves ~1e3 ulps.
TAU_ATOL = 1e-10


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def planar() -> Robot:
    return Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xy", gravity=(0, -9.81, 0))


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_example("ur5", "tool0")


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.from_example("panda", "panda_hand", locked_joints=PANDA_FINGERS)


def _constant_ref(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> JointFunction:
    return JointFunction(lambda t: (q, v, a), q.size, v.size)


def _paper_force(M: pin.SE3, t: float) -> np.ndarray:
    x, y = M.translation[:2]
    return ALPHA * (1.0 + y * y) * np.array([x, y])  # l = 1: radial, outward


# ---------------------------------------------------------------------- free motion
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_free_motion_torque_is_rnea_of_the_computed_torque_acceleration(
    name: str, seed: int, request: pytest.FixtureRequest
) -> None:
    robot: Robot = request.getfixturevalue(name)
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(seed)
    n = robot.nv
    q = robot.random_configuration(rng)
    v = rng.uniform(-1.5, 1.5, n)
    q_d = q + rng.uniform(-0.3, 0.3, n)  # revolute joints: e = q_D - q
    v_d, a_d = rng.uniform(-1, 1, n), rng.uniform(-2, 2, n)
    Z = rng.uniform(-0.2, 0.2, n)
    gains = Gains.from_poles([[-3 - i, -4 - i, -5 - 0.5 * i] for i in range(n)])
    ctrl = MotionForceController(robot, None, _constant_ref(q_d, v_d, a_d), None, gains)
    ctrl.integral_state = Z
    qdd = a_d + gains.kp * (q_d - q) + gains.kd * (v_d - v) + gains.ki * Z
    expected = pin.rnea(model, data, q, v, qdd)
    np.testing.assert_allclose(ctrl.compute(0.2, q, v), expected, rtol=0, atol=TAU_ATOL)


# ---------------------------------------------------------------------- planar arm, eqn 24
#: the plain measured compensation J_E' Pi_m omega_c of the closed forms below (the default
#: MeasuredFriction() drops the measured moments and low-passes its constraint-force part:
#: tests/test_friction.py checks it)
PLAIN = MeasuredFriction("all", force_cutoff=None)


def _planar_case(planar: Robot, seed: int, kf: float = 0.7) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    q = np.array([rng.uniform(0.2, 1.8), Q2_ON_CIRCLE])
    v = np.array([rng.uniform(-1, 1), 0.0])  # admissible: qd2 = 0 on the circle
    q_d = np.array([q[0] + rng.uniform(-0.2, 0.2), rng.uniform(-3, 3)])  # q2 part is unused
    v_d = np.array([rng.uniform(-1, 1), rng.uniform(-5, 5)])
    a_d = np.array([rng.uniform(-2, 2), rng.uniform(-5, 5)])
    gains = Gains(kp=40.0, kd=11.0, ki=60.0, kf=kf)
    ref = _constant_ref(q_d, v_d, a_d)
    ctrl = MotionForceController(
        planar, Circle(radius=1.0), ref, WrenchFunction(_paper_force), gains, friction=PLAIN
    )
    return {"q": q, "v": v, "q_d": q_d, "v_d": v_d, "a_d": a_d, "gains": gains, "ctrl": ctrl}


def _planar_eqn24(
    planar: Robot, case: dict[str, Any], z: float, w: np.ndarray, measured: bool = True
) -> np.ndarray:
    """tau = D J_g u + H + D Jdot_g qd1 + J_E' {w_D + K_F (w_D - Pi_f w)} (docs/method.md 4.24)
    + J_E' Pi_m w (friction="measured", docs/real-contacts.md)."""
    model, data, fid = planar.model, planar.model.createData(), planar.ee_frame_id
    q, v, g = case["q"], case["v"], case["gains"]
    D = pin.crba(model, data, q)
    D = np.triu(D) + np.triu(D, 1).T
    H = pin.nonLinearEffects(model, data, q, v)
    J_E = pin.computeFrameJacobian(model, data, q, fid, LWA)[:2]
    pin.updateFramePlacement(model, data, fid)
    p = data.oMf[fid].translation[:2]
    n = p / np.linalg.norm(p)
    x, y = p
    w_d = ALPHA * (1.0 + y * y) * np.array([x, y])
    u = (
        case["a_d"][0]
        + g.kp[0] * (case["q_d"][0] - q[0])
        + g.kd[0] * (case["v_d"][0] - v[0])
        + g.ki[0] * z
    )
    J_g = np.array([1.0, 0.0])
    kf = g.kf[0]
    tangential = w - n * (n @ w) if measured else np.zeros(2)
    return D @ J_g * u + H + J_E.T @ (w_d + kf * (w_d - n * (n @ w)) + tangential)


@pytest.mark.parametrize("seed", range(4))
def test_planar_torque_equals_eqn_24_assembled_from_pinocchio(planar: Robot, seed: int) -> None:
    case = _planar_case(planar, seed)
    rng = np.random.default_rng(100 + seed)
    z = rng.uniform(-0.3, 0.3)
    w = rng.uniform(-20, 20, 2)
    ctrl = case["ctrl"]
    ctrl.integral_state = [z, rng.uniform(-1, 1)]  # Z[q2] is not an integral of e: unused
    tau = ctrl.compute(0.0, case["q"], case["v"], w)
    np.testing.assert_allclose(tau, _planar_eqn24(planar, case, z, w), rtol=0, atol=TAU_ATOL)


def test_motion_error_is_measured_in_the_independent_coordinate(planar: Robot) -> None:
    case = _planar_case(planar, 7)
    out = case["ctrl"].evaluate(0.0, case["q"], case["v"])
    np.testing.assert_allclose(
        [out.e[0], out.e_dot[0]],
        [case["q_d"][0] - case["q"][0], case["v_d"][0] - case["v"][0]],
        rtol=0,
        atol=1e-15,
    )


def test_desired_wrench_outside_the_force_subspace_is_projected_with_a_warning(
    planar: Robot,
) -> None:
    case = _planar_case(planar, 3)
    q = case["q"]
    c, s = np.cos(q[0]) + np.cos(q[0] + q[1]), np.sin(q[0]) + np.sin(q[0] + q[1])
    n, tangent = np.array([c, s]), np.array([-s, c])  # |p| = 1 on the circle
    force = WrenchFunction(lambda M, t: 6.0 * n + 2.5 * tangent)
    ctrl = MotionForceController(
        planar,
        Circle(radius=1.0),
        _constant_ref(q, case["v"], np.zeros(2)),
        force,
        case["gains"],
    )
    with pytest.warns(ForceReferenceWarning, match="projected onto the force subspace"):
        out = ctrl.evaluate(0.0, q, case["v"])
    np.testing.assert_allclose(out.wrench_desired, 6.0 * n, rtol=0, atol=1e-12)


def test_radial_desired_wrench_is_used_without_a_warning(planar: Robot) -> None:
    case = _planar_case(planar, 4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = case["ctrl"].evaluate(0.0, case["q"], case["v"])
    np.testing.assert_allclose(out.wrench_desired, out.wrench_desired_raw, rtol=0, atol=1e-14)


# ---------------------------------------------------------------------- integral state
def _e_at(case: dict[str, Any], q1: float) -> float:
    return float(case["q_d"][0] - q1)


def _integral_run(
    planar: Robot,
) -> tuple[dict[str, Any], list[np.ndarray], list[list[float]], float]:
    case = _planar_case(planar, 5)
    rng = np.random.default_rng(55)
    ctrl = case["ctrl"]
    times = 0.1 + np.cumsum(rng.uniform(1e-4, 5e-3, 12))
    q1s = rng.uniform(0.3, 1.5, times.size)
    zs, expected = [], []
    total = 0.0
    for k, (t, q1) in enumerate(zip(times, q1s, strict=True)):
        if k > 0:
            total += _e_at(case, q1s[k - 1]) * (t - times[k - 1])  # forward Euler
        ctrl.compute(t, [q1, Q2_ON_CIRCLE], case["v"], np.zeros(2))
        zs.append(ctrl.integral_state)
        expected.append([total, 0.0])  # J_g = [1 0]': the q2 row does not integrate
    case["q"] = np.array([q1s[-1], Q2_ON_CIRCLE])
    return case, zs, expected, float(times[-1])


def test_integral_advances_by_forward_euler_with_the_previous_error(planar: Robot) -> None:
    _, zs, expected, _ = _integral_run(planar)
    np.testing.assert_allclose(zs, expected, rtol=0, atol=1e-15)


def test_torque_uses_the_advanced_integral(planar: Robot) -> None:
    case, zs, _, t_last = _integral_run(planar)
    w = np.array([3.0, -1.0])
    ctrl = case["ctrl"]
    tau = ctrl.compute(t_last, case["q"], case["v"], w)  # dt = 0: integral unchanged
    np.testing.assert_allclose(
        tau, _planar_eqn24(planar, case, zs[-1][0], w), rtol=0, atol=TAU_ATOL
    )


def test_reset_zeros_the_integral_and_forgets_the_time(planar: Robot) -> None:
    case, zs, _, _ = _integral_run(planar)
    assert abs(zs[-1][0]) > 1e-4  # the run did integrate something
    ctrl = case["ctrl"]
    ctrl.reset()
    np.testing.assert_allclose(ctrl.integral_state, [0.0, 0.0], rtol=0, atol=0)
    w = np.array([1.0, 2.0])
    tau = ctrl.compute(0.0, case["q"], case["v"], w)  # earlier time: allowed after reset
    np.testing.assert_allclose(tau, _planar_eqn24(planar, case, 0.0, w), rtol=0, atol=TAU_ATOL)


def test_time_going_backwards_raises(planar: Robot) -> None:
    case = _planar_case(planar, 6)
    ctrl = case["ctrl"]
    ctrl.compute(1.0, case["q"], case["v"], np.zeros(2))
    with pytest.raises(InvalidReferenceError, match="time must not go back"):
        ctrl.compute(0.999, case["q"], case["v"], np.zeros(2))


# ---------------------------------------------------------------------- UR5, moving plane
def _ur5_case(ur5: Robot, seed: int, kf: float = 0.8, **options: Any) -> dict[str, Any]:
    """A UR5 state on a tilted plane oscillating along its normal, with q2 = joint 1."""
    options.setdefault("friction", PLAIN)
    model, data, fid = ur5.model, ur5.model.createData(), ur5.ee_frame_id
    rng = np.random.default_rng(seed)
    t = float(rng.uniform(0.0, 3.0))
    n = np.array([0.2, -0.3, 1.0]) + rng.uniform(-0.2, 0.2, 3)
    n /= np.linalg.norm(n)
    q = UR5_Q + rng.uniform(-0.15, 0.15, 6)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacement(model, data, fid)
    p = data.oMf[fid].translation.copy()
    p0 = p - AMP * np.sin(OMEGA * t) * n  # the plane passes through p at time t
    J = pin.computeFrameJacobian(model, data, q, fid, LWA)
    A = n @ J[:3]
    dep, ind = 1, [0, 2, 3, 4, 5]
    h_t = -AMP * OMEGA * np.cos(OMEGA * t)
    v = np.zeros(6)
    v[ind] = rng.uniform(-0.8, 0.8, 5)
    v[dep] = -(A[ind] @ v[ind] + h_t) / A[dep]  # A v + h_t = 0 (eqn 3.5')
    pin.forwardKinematics(model, data, q, v, np.zeros(6))
    drift = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear
    gamma = n @ drift + AMP * OMEGA**2 * np.sin(OMEGA * t)
    J_g = np.zeros((6, 5))
    J_g[ind, range(5)] = 1.0
    J_g[dep] = -A[ind] / A[dep]
    accel = np.zeros(6)
    accel[dep] = -gamma / A[dep]
    q_d = q + rng.uniform(-0.1, 0.1, 6)
    v_d, a_d = rng.uniform(-0.5, 0.5, 6), rng.uniform(-1, 1, 6)
    gains = Gains.from_poles([[-4 - i, -5, -6 + 0.3 * i] for i in range(5)], kf=kf)
    surface = Moving(Plane(p0, n), Oscillation(n, AMP, OMEGA))
    ctrl = MotionForceController(
        ur5,
        surface,
        _constant_ref(q_d, v_d, a_d),
        ConstraintForce(10.0),
        gains,
        partition=[dep],
        **options,
    )
    return {
        "t": t,
        "q": q,
        "v": v,
        "n": n,
        "ind": ind,
        "J_g": J_g,
        "accel": accel,
        "q_d": q_d,
        "v_d": v_d,
        "a_d": a_d,
        "gains": gains,
        "ctrl": ctrl,
        "surface": surface,
    }


def _ur5_eqn24(ur5: Robot, case: dict[str, Any], Z: np.ndarray, w: np.ndarray) -> np.ndarray:
    model, data, fid = ur5.model, ur5.model.createData(), ur5.ee_frame_id
    q, v, g, ind, n = case["q"], case["v"], case["gains"], case["ind"], case["n"]
    D = pin.crba(model, data, q)
    D = np.triu(D) + np.triu(D, 1).T
    H = pin.nonLinearEffects(model, data, q, v)
    J6 = pin.computeFrameJacobian(model, data, q, fid, LWA)
    u = (
        case["a_d"][ind]
        + g.kp * (case["q_d"][ind] - q[ind])
        + g.kd * (case["v_d"][ind] - v[ind])
        + g.ki * Z[ind]
    )
    Pi_f = np.zeros((6, 6))
    Pi_f[:3, :3] = np.outer(n, n)
    w_d = np.concatenate([-10.0 * n, np.zeros(3)])  # ConstraintForce(10): 10 N into the plane
    kf = g.kf[0]
    qdd = case["J_g"] @ u + case["accel"]
    # + J_E' Pi_m w: friction="measured" (docs/real-contacts.md), Pi_m = I - Pi_f
    return D @ qdd + H + J6.T @ (w_d + kf * (w_d - Pi_f @ w) + (np.eye(6) - Pi_f) @ w)


@pytest.mark.parametrize("seed", range(3))
def test_ur5_moving_plane_torque_equals_eqn_24_with_16_prime(ur5: Robot, seed: int) -> None:
    case = _ur5_case(ur5, seed)
    rng = np.random.default_rng(200 + seed)
    Z = rng.uniform(-0.1, 0.1, 6)
    w = rng.uniform(-15, 15, 6)
    ctrl = case["ctrl"]
    ctrl.integral_state = Z
    tau = ctrl.compute(case["t"], case["q"], case["v"], w)
    np.testing.assert_allclose(tau, _ur5_eqn24(ur5, case, Z, w), rtol=0, atol=TAU_ATOL)


def test_ur5_commanded_acceleration_uses_the_manifold_drift(ur5: Robot) -> None:
    case = _ur5_case(ur5, 9)
    out = case["ctrl"].evaluate(case["t"], case["q"], case["v"])
    np.testing.assert_allclose(
        out.qdd_command, case["J_g"] @ out.u + case["accel"], rtol=0, atol=1e-12
    )


@pytest.mark.parametrize("seed", range(3))
def test_torque_is_affine_in_the_measured_wrench(ur5: Robot, seed: int) -> None:
    case = _ur5_case(ur5, 20 + seed)
    ctrl = case["ctrl"]
    out = ctrl.evaluate(case["t"], case["q"], case["v"])
    for w in np.random.default_rng(seed).uniform(-30, 30, (4, 6)):
        ctrl.reset()
        tau = ctrl.compute(case["t"], case["q"], case["v"], w)
        np.testing.assert_allclose(tau, out.tau_free + out.wrench_gain @ w, rtol=0, atol=TAU_ATOL)


def test_without_friction_compensation_a_motion_subspace_wrench_does_not_change_the_torque(
    ur5: Robot,
) -> None:
    case = _ur5_case(ur5, 30, friction=None)  # the paper's law
    ctrl, n = case["ctrl"], case["n"]
    rng = np.random.default_rng(31)
    w0 = rng.uniform(-10, 10, 6)
    w_m = rng.uniform(-50, 50, 6)
    w_m[:3] -= n * (n @ w_m[:3])  # tangential force + any moment: motion subspace (eqn 4.6)
    tau0 = ctrl.compute(case["t"], case["q"], case["v"], w0)
    ctrl.reset()
    tau1 = ctrl.compute(case["t"], case["q"], case["v"], w0 + w_m)
    np.testing.assert_allclose(tau1, tau0, rtol=0, atol=TAU_ATOL)


def test_measured_friction_compensation_adds_j_transpose_of_the_tangential_wrench(
    ur5: Robot,
) -> None:
    case = _ur5_case(ur5, 30)  # friction="measured" (default)
    ctrl, n = case["ctrl"], case["n"]
    model, data = ur5.model, ur5.model.createData()
    J6 = pin.computeFrameJacobian(model, data, case["q"], ur5.ee_frame_id, LWA)
    rng = np.random.default_rng(31)
    w0 = rng.uniform(-10, 10, 6)
    w_m = rng.uniform(-50, 50, 6)
    w_m[:3] -= n * (n @ w_m[:3])  # friction force + any moment: the motion subspace
    tau0 = ctrl.compute(case["t"], case["q"], case["v"], w0)
    ctrl.reset()
    tau1 = ctrl.compute(case["t"], case["q"], case["v"], w0 + w_m)
    # D qdd + H = tau - J_E' omega_c: the reaction -J_E' w_m is cancelled exactly
    np.testing.assert_allclose(tau1 - tau0, J6.T @ w_m, rtol=0, atol=TAU_ATOL)


def test_measured_normal_force_changes_the_torque_by_minus_kf_j_transpose(ur5: Robot) -> None:
    case = _ur5_case(ur5, 32)
    ctrl, n = case["ctrl"], case["n"]
    model, data = ur5.model, ur5.model.createData()
    J6 = pin.computeFrameJacobian(model, data, case["q"], ur5.ee_frame_id, LWA)
    tau0 = ctrl.compute(case["t"], case["q"], case["v"], np.zeros(6))
    ctrl.reset()
    dw = np.concatenate([4.0 * n, np.zeros(3)])
    tau1 = ctrl.compute(case["t"], case["q"], case["v"], dw)
    np.testing.assert_allclose(tau1 - tau0, -case["gains"].kf[0] * J6.T @ dw, rtol=0, atol=1e-11)


# ---------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def ur5_ctrl(ur5: Robot) -> dict[str, Any]:
    return _ur5_case(ur5, 40)


def _args(case: dict[str, Any], **override: Any) -> tuple[Any, Any, Any]:
    q, v, w = case["q"].copy(), case["v"].copy(), np.zeros(6)
    return override.get("q", q), override.get("v", v), override.get("w", w)


@pytest.mark.parametrize(
    ("which", "bad", "match"),
    [
        ("q", np.zeros(5), r"q must have shape \(6,\)"),
        ("q", np.zeros((6, 1)), r"q must have shape \(6,\)"),
        ("v", np.zeros(7), r"v must have shape \(6,\)"),
        ("w", np.zeros(3), r"wrench must have shape \(6,\)"),
        ("w", "heavy", "wrench must be a real numeric vector"),
    ],
)
def test_wrong_shapes_raise_shape_error(
    ur5_ctrl: dict[str, Any], which: str, bad: Any, match: str
) -> None:
    ctrl = ur5_ctrl["ctrl"]
    ctrl.reset()
    q, v, w = _args(ur5_ctrl, **{which: bad})
    with pytest.raises(ShapeError, match=match):
        ctrl.compute(ur5_ctrl["t"], q, v, w)


@pytest.mark.parametrize("which", ["q", "v", "w"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_inputs_raise_instead_of_giving_a_nan_torque(
    ur5_ctrl: dict[str, Any], which: str, bad: float
) -> None:
    ctrl = ur5_ctrl["ctrl"]
    ctrl.reset()
    q, v, w = _args(ur5_ctrl)
    arr = {"q": q, "v": v, "w": w}[which]
    arr[2] = bad
    with pytest.raises(NonFiniteError, match="non-finite value"):
        ctrl.compute(ur5_ctrl["t"], q, v, w)


def test_non_finite_time_raises(ur5_ctrl: dict[str, Any]) -> None:
    ctrl = ur5_ctrl["ctrl"]
    ctrl.reset()
    q, v, w = _args(ur5_ctrl)
    with pytest.raises(NonFiniteError, match="t must be a finite number"):
        ctrl.compute(np.nan, q, v, w)


def test_a_rejected_call_leaves_the_integral_unchanged(planar: Robot) -> None:
    case = _planar_case(planar, 8)
    ctrl = case["ctrl"]
    ctrl.compute(0.0, case["q"], case["v"], np.zeros(2))
    with pytest.raises(NonFiniteError):
        ctrl.compute(1.0, [np.nan, Q2_ON_CIRCLE], case["v"], np.zeros(2))
    np.testing.assert_allclose(ctrl.integral_state, [0.0, 0.0], rtol=0, atol=0)


def test_missing_wrench_for_a_constrained_controller_raises(ur5_ctrl: dict[str, Any]) -> None:
    ctrl = ur5_ctrl["ctrl"]
    ctrl.reset()
    with pytest.raises(InvalidReferenceError, match="needs the measured wrench"):
        ctrl.compute(ur5_ctrl["t"], ur5_ctrl["q"], ur5_ctrl["v"])


def test_non_finite_force_reference_raises(ur5: Robot) -> None:
    case = _ur5_case(ur5, 41)
    bad = WrenchFunction(lambda M, t: np.full(6, np.nan))
    ctrl = MotionForceController(
        ur5,
        case["surface"],
        _constant_ref(case["q_d"], case["v_d"], case["a_d"]),
        bad,
        case["gains"],
    )
    with pytest.raises(
        InvalidReferenceError, match=r"the force reference's wrench at t = .* non-finite"
    ):
        ctrl.compute(case["t"], case["q"], case["v"], np.zeros(6))


def test_motion_reference_of_the_wrong_size_raises(ur5: Robot) -> None:
    case = _ur5_case(ur5, 42)
    ref = JointFunction(lambda t: (np.zeros(5), np.zeros(5), np.zeros(5)), 5)
    ctrl = MotionForceController(
        ur5, case["surface"], ref, ConstraintForce(10.0), case["gains"], partition=[1]
    )
    with pytest.raises(
        InvalidReferenceError,
        match=r"q_D at t = .* must have shape \(6,\), got shape \(5,\).*has nq = 6",
    ):
        ctrl.compute(case["t"], case["q"], case["v"], np.zeros(6))


@pytest.mark.parametrize(
    ("gains", "match"),
    [
        (Gains(kp=[1.0, 2.0, 3.0], kd=5.0), "kp has 3 entries but the controller has l = 5"),
        (Gains(kp=1.0, kd=np.ones(6)), "kd has 6 entries but the controller has l = 5"),
        (Gains(kp=1.0, kd=1.0, kf=[0.5, 0.5]), "kf has 2 entries but the workspace has k = 6"),
    ],
    ids=["kp", "kd", "kf"],
)
def test_gains_of_the_wrong_size_raise(ur5: Robot, gains: Gains, match: str) -> None:
    case = _ur5_case(ur5, 43)
    with pytest.raises(GainError, match=match):
        MotionForceController(
            ur5,
            case["surface"],
            _constant_ref(case["q_d"], case["v_d"], case["a_d"]),
            ConstraintForce(10.0),
            gains,
        )


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"gains": None}, GainError, "gains must be a motionforce.Gains"),
        ({"gains": (75.0, 15.0)}, GainError, "gains must be a motionforce.Gains"),
        ({"motion": np.zeros(6)}, InvalidReferenceError, "motion must be a MotionReference"),
        ({"force": np.zeros(6)}, InvalidReferenceError, "force must be a ForceReference"),
    ],
)
def test_wrong_argument_types_raise(
    ur5: Robot, kwargs: dict[str, Any], error: type[Exception], match: str
) -> None:
    args: dict[str, Any] = {
        "motion": _constant_ref(UR5_Q, np.zeros(6), np.zeros(6)),
        "force": ConstraintForce(5.0),
        "gains": Gains(kp=1.0, kd=2.0),
    }
    args.update(kwargs)
    with pytest.raises(error, match=match):
        MotionForceController(ur5, Plane((0, 0, 0.3), (0, 0, 1)), **args)


def test_gains_are_a_required_argument(ur5: Robot) -> None:
    ref = _constant_ref(UR5_Q, np.zeros(6), np.zeros(6))
    with pytest.raises(TypeError, match="gains"):
        MotionForceController(ur5, None, ref, None)  # type: ignore[call-arg]


# ---------------------------------------------------------------------- sampled-loop warning
def _planar_ctrl(planar: Robot, kf: float, **kw: Any) -> MotionForceController:
    q = np.array([1.0, Q2_ON_CIRCLE])
    return MotionForceController(
        planar,
        Circle(radius=1.0),
        _constant_ref(q, np.zeros(2), np.zeros(2)),
        WrenchFunction(_paper_force),
        Gains(kp=75.0, kd=15.0, ki=125.0, kf=kf),
        **kw,
    )


@pytest.mark.parametrize(("kf", "word"), [(1.5, "diverges"), (1.0, "does not decay")])
def test_sampled_loop_with_kf_at_least_one_warns(planar: Robot, kf: float, word: str) -> None:
    with pytest.warns(SampledForceLoopWarning, match=word):
        _planar_ctrl(planar, kf, control_period=1e-3)


@pytest.mark.parametrize(
    "kw",
    [
        {"control_period": 1e-3},
        {"control_period": 1e-3, "wrench_filter": LowPassWrenchFilter.deadbeat(1.5)},
        {"control_period": 1e-3, "wrench_filter": LowPassWrenchFilter(0.79)},
        {},
    ],
    ids=["kf-below-one", "deadbeat", "alpha-below-bound", "continuous"],
)
def test_stable_sampled_loops_do_not_warn(planar: Robot, kw: dict[str, Any]) -> None:
    kf = 0.9 if kw == {"control_period": 1e-3} else 1.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _planar_ctrl(planar, kf, **kw)


def test_free_motion_controller_does_not_warn_about_the_force_loop(ur5: Robot) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        MotionForceController(
            ur5,
            None,
            _constant_ref(UR5_Q, np.zeros(6), np.zeros(6)),
            None,
            Gains(kp=1.0, kd=2.0, kf=3.0),
            control_period=1e-3,
        )


@pytest.mark.parametrize(("kf", "alpha"), [(1.5, 1.0), (0.5, 1.0), (1.5, 0.4), (1.5, 0.6)])
def test_check_sampled_stability_returns_the_predicted_pole(
    planar: Robot, kf: float, alpha: float
) -> None:
    filt = None if alpha == 1.0 else LowPassWrenchFilter(alpha)
    ctrl = _planar_ctrl(planar, kf, wrench_filter=filt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampledForceLoopWarning)
        rec = ctrl.check_sampled_stability(1e-3)
    # docs/method.md (Remark 4.3): eps_k = -K_F eps_{k-1}; with the low-pass, 1 - alpha (1 + K_F)
    pole = 1.0 - alpha * (1.0 + kf)
    # the other pole is 0 (the filter state); at pole = 0 a double root, known to ~sqrt(eps)
    tol = 1e-7 if pole == 0.0 else 1e-12
    np.testing.assert_allclose(rec.spectral_radius, abs(pole), rtol=0, atol=tol)
    assert np.min(np.abs(rec.poles - pole)) < tol
    assert rec.stable == (abs(pole) < 1.0)


# ---------------------------------------------------------------------- construction checks
def _ur5_task(ur5: Robot, plane: Plane) -> Any:
    from motionforce import TaskReference

    p = ur5.state_at(UR5_Q).position
    path = lambda s: p + np.array([0.05 * s, 0.0, 0.0])  # noqa: E731
    return TaskReference(
        ur5, plane, path, 1.0, q_start=UR5_Q, posture=UR5_Q, orientation="fixed", grid_step=0.05
    )


def test_for_task_takes_the_robot_and_the_constraint_from_the_task(ur5: Robot) -> None:
    plane = Plane(ur5.state_at(UR5_Q).position, (0.0, 0.0, 1.0))
    task = _ur5_task(ur5, plane)
    gains = Gains(kp=100.0, kd=20.0, kf=0.5)
    ctrl = MotionForceController.for_task(task, ConstraintForce(10.0), gains)
    assert ctrl.robot is ur5 and ctrl.manifold is not None and ctrl.manifold.constraint is plane
    twin = MotionForceController(ur5, plane, task, ConstraintForce(10.0), gains)
    q, v, w = task.sample(0.3).q, np.zeros(6), np.array([0, 0, -10.0, 0, 0, 0])
    np.testing.assert_array_equal(ctrl.compute(0.3, q, v, w), twin.compute(0.3, q, v, w))


def test_a_task_on_another_constraint_is_rejected_naming_both(ur5: Robot) -> None:
    plane = Plane(ur5.state_at(UR5_Q).position, (0.0, 0.0, 1.0))
    other = Plane(ur5.state_at(UR5_Q).position, (0.0, 0.0, 1.0))  # equal, but another object
    task = _ur5_task(ur5, plane)
    with pytest.raises(InvalidReferenceError, match=r"TaskReference follows a path on Plane.*"):
        MotionForceController(ur5, other, task, ConstraintForce(10.0), Gains(kp=1.0, kd=2.0))
    with pytest.raises(InvalidReferenceError, match="for_task needs"):
        MotionForceController.for_task(plane, None, Gains(kp=1.0, kd=2.0))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("magnitudes", "match"),
    [
        ([10.0, 0.0], r"2 magnitudes \[10.0, 0.0\] but FlatFaceOnPlane has m = 3"),
        (10.0, r"rows \[1, 2\] are orientation rows"),
    ],
)
def test_constraint_force_is_checked_against_m_when_the_controller_is_built(
    ur5: Robot, magnitudes: Any, match: str
) -> None:
    from motionforce.constraints import FlatFaceOnPlane

    face = FlatFaceOnPlane(ur5.state_at(UR5_Q).position, (0.0, 0.0, 1.0), tool_axis=(0, 0, 1))
    ref = _constant_ref(UR5_Q, np.zeros(6), np.zeros(6))
    with pytest.raises(InvalidReferenceError, match=match):
        MotionForceController(ur5, face, ref, ConstraintForce(magnitudes), Gains(kp=1.0, kd=2.0))
    # one value per row is accepted
    MotionForceController(ur5, face, ref, ConstraintForce([10.0, 0, 0]), Gains(kp=1.0, kd=2.0))


@pytest.mark.parametrize("t", ["0.001", True, None, 1j])
def test_compute_rejects_a_time_that_is_not_a_real_number(ur5_ctrl: dict[str, Any], t: Any) -> None:
    ctrl = ur5_ctrl["ctrl"]
    ctrl.reset()
    q, v, w = _args(ur5_ctrl)
    with pytest.raises(ShapeError, match="t must be a real number"):
        ctrl.compute(t, q, v, w)
    ctrl.compute(ur5_ctrl["t"], q, v, w)  # True did not count as t = 1 s


def test_a_huge_finite_torque_is_not_reported_as_non_finite(ur5: Robot) -> None:
    """Entries whose sum overflows (> 1.8e308) are finite: compute() returns them."""
    q = UR5_Q.copy()
    st = ur5.state_at(q)
    row_sums = st.D @ np.ones(6)
    scale = 1.5e308 / float(np.max(np.abs(row_sums)))  # the largest |tau_i| is 1.5e308
    a_d = np.full(6, scale)  # free motion, e = 0: tau = D a_d + H
    ref = JointFunction(lambda t: (q, np.zeros(6), a_d), 6)
    ctrl = MotionForceController(ur5, None, ref, None, Gains(kp=1.0, kd=1.0))
    tau = ctrl.compute(0.0, q, np.zeros(6))
    np.testing.assert_allclose(tau, scale * row_sums + st.H, rtol=1e-12)
    assert float(np.sum(np.abs(tau / 1e300))) > 1.8e8  # the entries add past max float


# ---------------------------------------------------------------------- issue 13: torque limits
def _ur5_plane_ctrl(ur5: Robot, target: np.ndarray, gains: Gains, **kw: Any) -> Any:
    p = np.asarray(ur5.state_at(UR5_Q).position, dtype=float)
    return MotionForceController(
        ur5, Plane(p, (0.0, 0.0, 1.0)), FixedJoint(target), ConstraintForce(10.0), gains, **kw
    )


@pytest.mark.parametrize(
    ("limits", "word"),
    [("effort", "'effort'"), ([1.0, 2.0], "6 numbers"), (np.full(6, -1.0), "> 0"),
     (np.full(6, np.nan), "6 numbers")],
)  # fmt: skip
def test_bad_torque_limits_raise_naming_the_value(ur5: Robot, limits: Any, word: str) -> None:
    with pytest.raises(TorqueLimitError, match=word):
        _ur5_plane_ctrl(ur5, UR5_Q, Gains(1.0, 2.0), torque_limits=limits)


def test_urdf_torque_limits_are_the_models_effort_limits(ur5: Robot) -> None:
    ctrl = _ur5_plane_ctrl(ur5, UR5_Q, Gains(1.0, 2.0), torque_limits="urdf")
    out = ctrl.evaluate(0.0, UR5_Q, np.zeros(6))
    np.testing.assert_array_equal(out.limits, np.array(ur5.model.effortLimit))


def test_integrals_do_not_wind_up_while_saturated(ur5: Robot) -> None:
    target = UR5_Q + 0.3
    gains = Gains(kp=1e4, kd=200.0, ki=1e5, kf=0.2, kfi=50.0)
    free = _ur5_plane_ctrl(ur5, target, gains)
    lim = _ur5_plane_ctrl(ur5, target, gains, torque_limits=np.full(6, 5.0))
    w = np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0])
    for i in range(3):
        for c in (free, lim):
            c.compute(1e-3 * i, UR5_Q, np.zeros(6), w)
    assert lim.last_output.saturated
    assert np.all(np.abs(lim.compute(3e-3, UR5_Q, np.zeros(6), w)) <= 5.0 + 1e-9)
    # the free controller integrated three periods of error, the saturated one none
    assert np.max(np.abs(free.integral_state)) > 1e-4
    np.testing.assert_array_equal(lim.integral_state, np.zeros(6))
    np.testing.assert_array_equal(lim.force_integral_state, np.zeros(6))


def test_force_integral_is_clamped_to_kfi_limit(ur5: Robot) -> None:
    gains = Gains(kp=1.0, kd=2.0, kf=0.2, kfi=50.0, kfi_limit=2.0)
    ctrl = _ur5_plane_ctrl(ur5, UR5_Q, gains)
    w = np.zeros(6)  # no contact force: a 10 N error integrates at 500 N/s
    for i in range(20):
        ctrl.compute(1e-2 * i, UR5_Q, np.zeros(6), w)
    W = ctrl.force_integral_state
    assert np.max(np.abs(50.0 * W)) == pytest.approx(2.0, rel=1e-12)


def test_a_saturating_step_recovers_without_force_overshoot(ur5: Robot) -> None:
    """Issue 13 must-show: a 0.4 rad step with fast poles under the URDF's effort limits
    recovers and overshoots the force by less than 50% (the package's Simulator, 1 kHz)."""
    p = np.asarray(ur5.state_at(UR5_Q).position, dtype=float)
    plane = Plane(p, (0.0, 0.0, 1.0))
    man = ConstraintManifold(ur5, plane)
    q0 = man.project(UR5_Q, 0.0)[0]
    target = man.project(q0 + 0.4, 0.0)[0]
    ctrl = MotionForceController(
        ur5, plane, FixedJoint(target), ConstraintForce(10.0),
        Gains.from_poles([-60.0] * 3, force="robust"), torque_limits="urdf",
    )  # fmt: skip
    sim = Simulator(ctrl, mode="sampled", control_period=1e-3, substeps=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = sim.run(q0, np.zeros(6), 0.6)
    force = -log.wrench[:, 2]
    assert log.saturation_count > 20  # the step does saturate
    assert np.max(force) <= 15.0  # <= 50% overshoot of 10 N
    assert np.max(np.abs(log.e[-1])) < 1e-3  # recovered


# ---------------------------------------------------------------------- pickling
def _wave(model: pin.Model, q0: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
    """A joint reference around ``q0`` (module level, so that it pickles)."""
    s = np.sin(t) * np.linspace(0.02, 0.08, model.nv)
    c = np.cos(t) * np.linspace(0.02, 0.08, model.nv)
    return pin.integrate(model, q0, s), c, -s


def _pickled_case(panda: Robot, compiled: bool) -> tuple[MotionForceController, list[Any]]:
    """A Panda pressing on a tilted plane with every piece of controller state in use: the
    joint and force integrals (K_I, K_FI), the measured friction filter, a wrench filter;
    and 60 seeded inputs ``(t, q, v, w)`` at 1 ms."""
    p = panda.state_at(panda.q_ref).position.copy()
    plane = Plane(p, (0.1, -0.2, 1.0))
    q0, _ = ConstraintManifold(panda, plane).project(panda.q_ref, 0.0)
    ctrl = MotionForceController(
        panda, plane, JointFunction(functools.partial(_wave, panda.model, q0), panda.nq),
        ConstraintForce(10.0, ramp_time=0.02),
        Gains(100.0, 20.0, 5.0, kf=0.5, kfi=20.0, kfi_limit=30.0),
        wrench_filter=LowPassWrenchFilter(0.5), compiled=compiled,
    )  # fmt: skip
    rng = np.random.default_rng(21)
    push = np.array([0, 0, -10.0, 0, 0, 0])
    inputs = [
        (1e-3 * (i + 1), pin.integrate(panda.model, q0, 0.05 * rng.standard_normal(panda.nv)),
         rng.standard_normal(panda.nv), rng.standard_normal(6) + push)
        for i in range(60)
    ]  # fmt: skip
    return ctrl, inputs


@pytest.mark.parametrize("compiled", [False, True], ids=["python", "compiled"])
def test_a_pickled_controller_continues_as_the_original(panda: Robot, compiled: bool) -> None:
    """Pickled after 30 steps, the copy's next 30 torques, integrals and records are those
    of a twin never pickled; so are the original's (pickling hands the compiled kernel's
    state back to the controller)."""
    if compiled and compiled_step_module() is None:
        pytest.skip("motionforce._cstep is not built here")
    ctrl, inputs = _pickled_case(panda, compiled)
    twin, _ = _pickled_case(panda, compiled)
    for step in inputs[:30]:
        ctrl.compute(*step)
        twin.compute(*step)
    copy = pickle.loads(pickle.dumps(ctrl))
    assert copy.uses_compiled_step == compiled
    np.testing.assert_array_equal(copy.last_output.tau_free, twin.last_output.tau_free)
    np.testing.assert_array_equal(copy.state.q, twin.state.q)
    for step in inputs[30:]:
        expected = twin.compute(*step)
        np.testing.assert_allclose(copy.compute(*step), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ctrl.compute(*step), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(copy.integral_state, ctrl.integral_state, rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        copy.force_integral_state, ctrl.force_integral_state, rtol=0, atol=1e-13
    )
    assert copy.manifold.partition == ctrl.manifold.partition


def test_a_pickled_controller_keeps_the_partition_the_user_set(panda: Robot) -> None:
    ctrl, inputs = _pickled_case(panda, False)
    ctrl.compute(*inputs[0])
    first = ctrl.manifold.partition.dependent
    other = next(i for i in range(panda.nv) if (i,) != first)
    ctrl.manifold.set_partition([other])
    copy = pickle.loads(pickle.dumps(ctrl))
    assert copy.manifold.partition.dependent == (other,)


def test_a_controller_never_stepped_pickles_and_has_no_record(panda: Robot) -> None:
    ctrl, inputs = _pickled_case(panda, False)
    copy = pickle.loads(pickle.dumps(ctrl))
    with pytest.raises(InvalidReferenceError, match="only set by compute"):
        copy.last_output  # noqa: B018
    np.testing.assert_array_equal(copy.compute(*inputs[0]), ctrl.compute(*inputs[0]))
