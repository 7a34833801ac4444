"""motionforce.friction: the friction model against its closed form, the RLS estimator on
synthetic data, the controller's feed-forward against J_E' of the analytic wrench, and the
measured compensation against its closed form (J_E' of the friction force and its moment),
the rigid constrained dynamics (what reaches the contact force and the motion) and the
sampled first-order low-pass."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

from motionforce import ConstraintForce, FixedJoint, Gains, MotionForceController, Robot
from motionforce._row_law import projector
from motionforce.constraints import Plane
from motionforce.errors import FrictionModelError
from motionforce.friction import (
    CoulombViscous,
    FrictionEstimator,
    FrictionStep,
    MeasuredCompensation,
    MeasuredFriction,
)

LWA = pin.LOCAL_WORLD_ALIGNED


def test_coulomb_viscous_force_is_the_closed_form() -> None:
    model = CoulombViscous(0.3, viscous=4.0, regularization=1e-3)
    v = np.array([0.12, -0.05, 0.0])
    speed = math.hypot(0.12, 0.05)
    expected = (0.3 * 10.0 * speed / math.sqrt(speed**2 + 1e-6) + 4.0 * speed) * v / speed
    np.testing.assert_allclose(model.force(10.0, v), expected, rtol=1e-14, atol=0)


def test_coulomb_force_is_regularised_to_zero_at_rest() -> None:
    model = CoulombViscous(0.5, regularization=1e-3)
    np.testing.assert_array_equal(model.force(10.0, np.zeros(3)), np.zeros(3))
    # far above v_eps it is mu F_n
    f = model.force(10.0, np.array([1.0, 0.0, 0.0]))
    assert f[0] == pytest.approx(5.0, rel=1e-6)


def test_rls_recovers_mu_and_b_from_exact_data() -> None:
    rng = np.random.default_rng(0)
    est = FrictionEstimator(forgetting=1.0, covariance=1e6, regularization=1e-3)
    truth = CoulombViscous(0.27, viscous=3.5, regularization=1e-3)
    for _ in range(200):
        v = rng.uniform(-0.3, 0.3, 3)
        v[2] = 0.0
        fn = rng.uniform(5.0, 15.0)
        est.update(fn, v, truth.force(fn, v))
    assert est.mu == pytest.approx(0.27, abs=1e-6)
    assert est.viscous == pytest.approx(3.5, abs=1e-5)


def test_rls_recovers_mu_and_b_from_noisy_data() -> None:
    rng = np.random.default_rng(1)
    est = FrictionEstimator(forgetting=1.0)
    truth = CoulombViscous(0.1, viscous=2.0)
    for _ in range(4000):
        v = rng.uniform(-0.3, 0.3, 3)
        v[2] = 0.0
        fn = rng.uniform(5.0, 15.0)
        est.update(fn, v, truth.force(fn, v) + rng.normal(0.0, 0.05, 3))
    # least squares with 4000 samples of 0.05 N noise: standard errors ~1e-4 and ~4e-3
    assert est.mu == pytest.approx(0.1, abs=2e-3)
    assert est.viscous == pytest.approx(2.0, abs=5e-2)


def test_rls_does_not_update_below_min_speed() -> None:
    est = FrictionEstimator(0.2, 1.0, min_speed=1e-2)
    est.update(10.0, np.array([1e-3, 0.0, 0.0]), np.array([5.0, 0.0, 0.0]))
    assert (est.mu, est.viscous, est.updates) == (0.2, 1.0, 0)


@pytest.mark.parametrize(
    ("make", "word"),
    [
        (lambda: CoulombViscous(-0.1), "mu"),
        (lambda: CoulombViscous(0.1, viscous=float("nan")), "viscous"),
        (lambda: CoulombViscous(0.1, regularization=0.0), "regularization"),
        (lambda: FrictionEstimator(forgetting=1.5), "forgetting"),
        (lambda: FrictionEstimator(covariance=0.0), "covariance"),
        (lambda: MeasuredFriction("tangential"), "'tangential'"),
        (lambda: MeasuredFriction(0.5), "wrench must be 'contact' or 'all'"),  # type: ignore[arg-type]
        (lambda: MeasuredFriction(contact_point=(0.0, 0.01)), "contact_point"),  # type: ignore[arg-type]
        (lambda: MeasuredFriction(contact_point=(0.0, 0.0, math.nan)), "contact_point"),
        (lambda: MeasuredFriction(force_cutoff=0.0), "force_cutoff"),
        (lambda: MeasuredFriction(force_cutoff=-10.0), "force_cutoff"),
        (lambda: MeasuredFriction(force_cutoff=math.inf), "force_cutoff"),
    ],
)
def test_bad_coefficients_raise_friction_model_error(make, word: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(FrictionModelError, match=word):
        make()


# ---------------------------------------------------------------- in the controller
@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_example("ur5", "tool0")


Q = np.array([0.1, -1.4, 1.5, -1.7, -1.57, 0.2])


def _ctrl(ur5: Robot, friction: object) -> tuple[MotionForceController, Plane]:
    p = np.asarray(ur5.state_at(Q).position, dtype=float)
    plane = Plane(p, (0.0, 0.0, 1.0))
    ctrl = MotionForceController(
        ur5, plane, FixedJoint(Q), ConstraintForce(10.0), Gains(4.0, 4.0, kf=0.3),
        friction=friction,
    )  # fmt: skip
    return ctrl, plane


def test_feedforward_torque_is_j_transpose_of_the_analytic_friction_force(ur5: Robot) -> None:
    model = CoulombViscous(0.3, viscous=2.5, regularization=1e-3)
    with_ff, _ = _ctrl(ur5, model)
    without, _ = _ctrl(ur5, None)
    rng = np.random.default_rng(3)
    v = rng.uniform(-0.5, 0.5, 6)
    w = np.concatenate([rng.uniform(-2, 2, 2), [-12.0], rng.uniform(-0.5, 0.5, 3)])
    tau = with_ff.compute(0.0, Q, v, w) - without.compute(0.0, Q, v, w)
    data = ur5.model.createData()
    J = pin.computeFrameJacobian(ur5.model, data, Q, ur5.ee_frame_id, LWA)
    v_lin = J[:3] @ v
    v_t = np.array([v_lin[0], v_lin[1], 0.0])  # the plane's normal is z
    f = model.force(12.0, v_t)  # F_n = -n' f_z = 12 N
    np.testing.assert_allclose(tau, J[:3].T @ f, rtol=0, atol=1e-10)


def test_the_estimator_learns_in_compute(ur5: Robot) -> None:
    est = FrictionEstimator(forgetting=1.0, covariance=1e8)  # a weak prior
    ctrl, _ = _ctrl(ur5, est)
    data = ur5.model.createData()
    J = pin.computeFrameJacobian(ur5.model, data, Q, ur5.ee_frame_id, LWA)
    truth = CoulombViscous(0.2, viscous=1.5)
    rng = np.random.default_rng(4)
    for i in range(60):
        v = rng.uniform(-0.5, 0.5, 6)
        v_lin = J[:3] @ v
        f = truth.force(10.0, np.array([v_lin[0], v_lin[1], 0.0]))
        ctrl.compute(1e-3 * i, Q, v, np.concatenate([f[:2], [-10.0], np.zeros(3)]))
    assert est.updates == 60
    assert est.mu == pytest.approx(0.2, abs=1e-6)
    assert est.viscous == pytest.approx(1.5, abs=1e-5)
    ctrl.reset()
    assert est.updates == 0


def test_bad_friction_option_raises_and_names_the_value(ur5: Robot) -> None:
    with pytest.raises(FrictionModelError, match="'coulomb'"):
        _ctrl(ur5, "coulomb")


# ---------------------------------------------------------------- the measured compensation
R_TIP = np.array([0.01, -0.02, 0.05])  # a contact point in the tool frame, m


def _compensation(
    ur5: Robot, friction: object, t: float, w: np.ndarray, v: np.ndarray | None = None
) -> np.ndarray:
    """The torque the compensation adds at one first step (``friction`` minus None)."""
    v = np.zeros(6) if v is None else v
    with_c, _ = _ctrl(ur5, friction)
    without, _ = _ctrl(ur5, None)
    return with_c.compute(t, Q, v, w) - without.compute(t, Q, v, w)


def test_default_compensation_is_j_transpose_of_the_friction_force_and_its_moment(
    ur5: Robot,
) -> None:
    rng = np.random.default_rng(11)
    w = np.concatenate([rng.uniform(-3, 3, 2), [-12.0], rng.uniform(-0.5, 0.5, 3)])
    tau = _compensation(ur5, MeasuredFriction(contact_point=tuple(R_TIP)), 0.0, w)
    data = ur5.model.createData()
    J = pin.computeFrameJacobian(ur5.model, data, Q, ur5.ee_frame_id, LWA)
    pin.updateFramePlacements(ur5.model, data)
    r = data.oMf[ur5.ee_frame_id].rotation @ R_TIP  # world axes
    f_t = np.array([w[0], w[1], 0.0])  # the plane's normal is z; the moments are not used
    np.testing.assert_allclose(tau, J[:3].T @ f_t + J[3:].T @ np.cross(r, f_t), atol=1e-10)


def test_a_frictionless_wrench_and_any_moment_add_nothing(ur5: Robot) -> None:
    # a normal force and measured moments are not friction: the law is the paper's
    w = np.array([0.0, 0.0, -12.0, 0.4, -0.3, 0.2])
    tau = _compensation(ur5, "measured", 0.0, w, np.full(6, 0.3))
    np.testing.assert_allclose(tau, np.zeros(6), rtol=0, atol=1e-12)


def _constrained_response(ur5: Robot, dtau: np.ndarray) -> tuple[float, np.ndarray]:
    """What a torque change does on the rigid plane (z normal) at rest: the contact force
    change ``(A D^-1 A')^-1 A D^-1 dtau`` and the generalised force on the motions the
    plane allows, ``N' dtau`` (N an orthonormal basis of the null space of A)."""
    data = ur5.model.createData()
    D = pin.crba(ur5.model, data, Q)
    D = np.triu(D) + np.triu(D, 1).T
    A = pin.computeFrameJacobian(ur5.model, data, Q, ur5.ee_frame_id, LWA)[2:3]
    DiA = np.linalg.solve(D, A.T)
    force = float((DiA.T @ dtau)[0] / (A @ DiA)[0, 0])
    N = np.linalg.svd(A)[2][1:].T  # (6, 5)
    return force, N.T @ dtau


def test_wrench_noise_reaches_the_motion_in_full_and_the_contact_force_low_passed(
    ur5: Robot,
) -> None:
    fc, T = 10.0, 1e-3
    ctrl, _ = _ctrl(ur5, MeasuredFriction(force_cutoff=fc))
    w0 = np.array([1.0, -0.5, -10.0, 0.0, 0.0, 0.0])
    ctrl.compute(0.0, Q, np.zeros(6), w0)  # starts the filter
    out = ctrl.evaluate(T, Q, np.zeros(6))
    plain, _ = _ctrl(ur5, None)
    gain = out.wrench_gain - plain.evaluate(T, Q, np.zeros(6)).wrench_gain
    rng = np.random.default_rng(12)
    noise = rng.normal(0.0, 0.2, 6)  # white noise on every axis of the sensor
    force, motion = _constrained_response(ur5, gain @ noise)
    data = ur5.model.createData()
    J = pin.computeFrameJacobian(ur5.model, data, Q, ur5.ee_frame_id, LWA)
    friction = J[:3].T @ np.array([noise[0], noise[1], 0.0])  # J_E' of its tangential force
    full_force, full_motion = _constrained_response(ur5, friction)
    alpha = 1.0 - math.exp(-2.0 * math.pi * fc * T)
    np.testing.assert_allclose(motion, full_motion, rtol=0, atol=1e-10)
    assert force == pytest.approx(alpha * full_force, rel=1e-9)


def test_the_constraint_force_part_follows_the_sampled_first_order_low_pass(
    ur5: Robot,
) -> None:
    fc = 7.0
    ctrl, _ = _ctrl(ur5, MeasuredFriction(force_cutoff=fc))
    plain, _ = _ctrl(ur5, None)
    v, w0 = np.zeros(6), np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    w = np.array([2.0, -1.0, -10.0, 0.0, 0.0, 0.0])  # a friction force appears at t = 0
    ctrl.compute(0.0, Q, v, w0)
    plain.compute(0.0, Q, v, w0)
    data = ur5.model.createData()
    J = pin.computeFrameJacobian(ur5.model, data, Q, ur5.ee_frame_id, LWA)
    full = J[:3].T @ np.array([2.0, -1.0, 0.0])
    force_full = _constrained_response(ur5, full)[0]
    times = np.cumsum(np.random.default_rng(13).uniform(2e-4, 3e-3, 40))  # uneven samples
    for t in times:
        dtau = ctrl.compute(float(t), Q, v, w) - plain.compute(float(t), Q, v, w)
        force = _constrained_response(ur5, dtau)[0]
        # the step response of 1 / (1 + s / (2 pi fc)), sampled exactly at uneven instants
        expected = force_full * (1.0 - math.exp(-2.0 * math.pi * fc * t))
        assert force == pytest.approx(expected, rel=1e-9, abs=1e-12)
    ctrl.reset()
    plain.reset()
    dtau = ctrl.compute(0.0, Q, v, w) - plain.compute(0.0, Q, v, w)  # unfiltered again
    np.testing.assert_allclose(dtau, full, rtol=0, atol=1e-10)


def test_on_mujoco_the_default_adds_no_normal_force_noise() -> None:
    """0.2 N / N m of white noise on every sensor axis: the contact force's error is the
    force loop's own floor (``friction=None``), not the plain term's ~0.9 N (docs)."""
    pytest.importorskip("mujoco")
    from motionforce import ConstraintManifold
    from motionforce.plants import ToolSphere
    from motionforce.plants.mujoco import MujocoPlant

    robot = Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    plane = Plane(robot.state_at(robot.q_ref).position.copy(), (0.0, 0.0, 1.0))
    q0 = ConstraintManifold(robot, plane).project(robot.q_ref, 0.0)[0]

    def normal_force_rms(friction: object) -> float:
        ctrl = MotionForceController(
            robot, plane, FixedJoint(q0), ConstraintForce(10.0, ramp_time=0.05),
            Gains.from_poles([-30.0] * 3, force="robust"), friction=friction,
            control_period=1e-3,
        )  # fmt: skip
        plant = MujocoPlant(robot, plane, ToolSphere(0.015), wrench_noise=0.2, noise_seed=5)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            log = plant.run(ctrl, 0.4, q0=q0, v0=np.zeros(robot.nv))
        w = log.t >= 0.15
        err = (log.wrench_desired - log.wrench)[w][:, :3] @ np.array([0.0, 0.0, 1.0])
        return float(np.sqrt(np.mean(err**2)))

    floor = normal_force_rms(None)
    assert 0.01 < floor < 0.06  # K_F sigma / sqrt(1 - K_F^2) = 30 mN, and MuJoCo's contact
    assert normal_force_rms("measured") < 1.2 * floor


@pytest.mark.parametrize(
    ("options", "rows"),
    [
        (MeasuredFriction("all"), [0, 1, 2, 3, 4, 5]),
        (MeasuredFriction(), [0, 1, 2, 3, 4, 5]),
        (MeasuredFriction(contact_point=(0.01, -0.02, 0.05)), [0, 1, 2, 3, 4, 5]),
        (MeasuredFriction(contact_point=(0.01, -0.02, 0.05)), [0, 1, 5]),  # planar xy
        (MeasuredFriction(), [0, 1, 5]),
    ],
    ids=["all", "contact", "contact point", "contact point, planar", "contact, planar"],
)
def test_the_one_row_motion_wrench_is_the_projected_one(
    options: MeasuredFriction, rows: list[int]
) -> None:
    # m = 1: Pi_f = g g' / (g'g); with the float-form step's projector, the matrix form's
    comp = MeasuredCompensation(options, rows)
    rng = np.random.default_rng(14)
    for _ in range(200):
        g, w = rng.standard_normal(len(rows)), rng.standard_normal(len(rows))
        Rr = rng.standard_normal(3)
        P = np.outer(g, g) / (g @ g)
        ref = comp.motion_wrench(w, P @ w, P.dot, Rr)
        got = comp.motion_wrench(w, P @ w, projector(g, 1.0 / (g @ g)), Rr)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14 * (1.0 + np.abs(ref).max()))


@pytest.mark.parametrize(
    "options",
    [
        MeasuredFriction("all"),
        MeasuredFriction(),
        MeasuredFriction(contact_point=(0.01, -0.02, 0.05)),
    ],
    ids=["all", "contact", "contact point"],
)
def test_the_six_row_float_motion_wrench_is_the_matrix_form(options: MeasuredFriction) -> None:
    # the spatial workspace's float form against motion_wrench with the projector matrix
    comp = MeasuredCompensation(options, [0, 1, 2, 3, 4, 5])
    assert comp.six and not MeasuredCompensation(options, [0, 1, 5]).six
    rng = np.random.default_rng(16)
    for _ in range(200):
        g, w, Rr = rng.standard_normal(6), rng.standard_normal(6), rng.standard_normal(3)
        P = np.outer(g, g) / (g @ g)
        ref = comp.motion_wrench(w, P @ w, P.dot, Rr)
        sw = float(g @ w) / float(g @ g)
        got = comp.six_motion_wrench(w.tolist(), g.tolist(), sw, 1.0 / float(g @ g), Rr)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14 * (1.0 + np.abs(ref).max()))


def test_the_one_row_filter_advances_as_the_array_filter() -> None:
    # y_k = y_{k-1} + alpha (lambda_k - y_{k-1}), alpha = 1 - exp(-2 pi fc dt): both forms
    rows = [0, 1, 2, 3, 4, 5]
    arrays, floats = (MeasuredCompensation(MeasuredFriction(force_cutoff=5.0), rows) for _ in "ab")
    rng = np.random.default_rng(15)
    t, y = 0.0, None
    for _ in range(50):
        t_prev, t = t, t + float(rng.uniform(1e-4, 3e-3))
        lam = float(rng.standard_normal())
        alpha, y_prev = floats.row_filter(t)
        assert alpha == arrays.alpha(t) and y_prev == y
        if y is not None:
            assert alpha == pytest.approx(1.0 - math.exp(-2.0 * math.pi * 5.0 * (t - t_prev)))
        fs = FrictionStep(alpha, None, None, np.ones((1, 1)), np.ones((1, 6)))
        fs.lam = np.array([lam])
        arrays.commit(t, fs, np.zeros(6), None)  # type: ignore[arg-type]
        floats.row_commit(t, alpha, lam)
        expected = lam if y is None else y + alpha * (lam - y)
        y = float(floats.state[1][0])  # type: ignore[index]
        assert y == pytest.approx(expected, rel=1e-15, abs=1e-15)
        assert floats.state[0] == arrays.state[0] == t
        assert y == float(arrays.state[1][0])  # type: ignore[index]
