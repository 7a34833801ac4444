"""motionforce.friction: the friction model against its closed form, the RLS estimator on
synthetic data, and the controller's feed-forward against J_E' of the analytic wrench."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from motionforce import ConstraintForce, FixedJoint, Gains, MotionForceController, Robot
from motionforce.constraints import Plane
from motionforce.errors import FrictionModelError
from motionforce.friction import CoulombViscous, FrictionEstimator, MeasuredFriction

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
        (lambda: MeasuredFriction(0.0), "alpha"),
        (lambda: MeasuredFriction.from_cutoff(-1.0, 1e-3), "cutoff_hz"),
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
