"""Tests of :mod:`motionforce.references`: validation, the force ramp, constraint forces.

Expected values are written here: the quintic ramp ``10 s^3 - 15 s^4 + 6 s^5`` and its
derivatives by hand (checked by central finite differences), and the pressing force of a
plane from its normal (sign convention of :mod:`motionforce.constraints.base`: the normal
points into free space, pressing means a force along ``-n``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from motionforce.constraints import Circle, Plane
from motionforce.errors import InvalidReferenceError
from motionforce.references import (
    ConstraintForce,
    FixedJoint,
    JointFunction,
    WrenchFunction,
    ZeroForce,
)

NQ = 3
GOOD = (np.zeros(NQ), np.zeros(NQ), np.zeros(NQ))
IDENTITY = pin.SE3.Identity()


# ---------------------------------------------------------------------- JointFunction
def test_joint_function_returns_the_callable_values() -> None:
    def fn(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.sin(t) * np.ones(NQ), np.cos(t) * np.ones(NQ), -np.sin(t) * np.ones(NQ)

    s = JointFunction(fn, NQ).sample(0.3)
    np.testing.assert_allclose(
        [s.q, s.v, s.a],
        [np.full(NQ, np.sin(0.3)), np.full(NQ, np.cos(0.3)), np.full(NQ, -np.sin(0.3))],
        rtol=0,
        atol=0,
    )


@pytest.mark.parametrize("which", [0, 1, 2], ids=["q", "qd", "qdd"])
def test_joint_function_rejects_a_wrong_size(which: int) -> None:
    out = list(GOOD)
    out[which] = np.zeros(NQ + 1)
    ref = JointFunction(lambda t: tuple(out), NQ)
    with pytest.raises(InvalidReferenceError, match=r"must have shape \(3,\), got shape \(4,\)"):
        ref.sample(0.0)


@pytest.mark.parametrize("which", [0, 1, 2], ids=["q", "qd", "qdd"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_joint_function_rejects_non_finite_values(which: int, bad: float) -> None:
    out = [np.zeros(NQ) for _ in range(3)]
    out[which][1] = bad
    ref = JointFunction(lambda t: tuple(out), NQ)
    with pytest.raises(InvalidReferenceError, match="non-finite"):
        ref.sample(0.0)


def test_joint_function_rejects_a_callable_returning_two_arrays() -> None:
    ref = JointFunction(lambda t: (np.zeros(NQ), np.zeros(NQ)), NQ)
    with pytest.raises(InvalidReferenceError, match=r"must return \(q, qd, qdd\)"):
        ref.sample(0.0)


def test_joint_function_rejects_a_non_callable() -> None:
    with pytest.raises(InvalidReferenceError, match="must be callable"):
        JointFunction(np.zeros(NQ), NQ)  # type: ignore[arg-type]


def test_joint_function_validates_nv_separately_from_nq() -> None:
    # continuous joints: nq = 4, nv = 2
    ref = JointFunction(lambda t: (np.array([1.0, 0.0, 1.0, 0.0]), np.zeros(2), np.zeros(2)), 4, 2)
    assert ref.sample(0.0).v.shape == (2,)
    bad = JointFunction(lambda t: (np.array([1.0, 0.0, 1.0, 0.0]), np.zeros(4), np.zeros(2)), 4, 2)
    with pytest.raises(InvalidReferenceError, match="qd_D"):
        bad.sample(0.0)


def test_fixed_joint_holds_the_configuration_with_zero_rates() -> None:
    s = FixedJoint([0.1, -0.2, 0.3]).sample(5.0)
    np.testing.assert_allclose([s.q, s.v, s.a], [[0.1, -0.2, 0.3], [0, 0, 0], [0, 0, 0]])


def test_fixed_joint_rejects_nan() -> None:
    with pytest.raises(InvalidReferenceError, match="finite"):
        FixedJoint([0.0, np.nan])


# ---------------------------------------------------------------------- WrenchFunction
def test_wrench_function_rejects_a_wrong_size() -> None:
    ref = WrenchFunction(lambda M, t: np.zeros(3))
    with pytest.raises(InvalidReferenceError, match=r"must have shape \(2,\), got shape \(3,\)"):
        ref.wrench(IDENTITY, 0.0, np.zeros((1, 2)))


@pytest.mark.parametrize("bad", [np.nan, -np.inf])
def test_wrench_function_rejects_non_finite_values(bad: float) -> None:
    ref = WrenchFunction(lambda M, t: np.array([1.0, bad]))
    with pytest.raises(InvalidReferenceError, match="non-finite value"):
        ref.wrench(IDENTITY, 0.0, np.zeros((1, 2)))


def test_wrench_function_rejects_a_non_callable() -> None:
    with pytest.raises(InvalidReferenceError, match="must be callable"):
        WrenchFunction(3.0)  # type: ignore[arg-type]


def test_wrench_function_evaluates_at_the_given_placement() -> None:
    # the paper's Section 5 reference, alpha (l^2 + y^2) / l^3 [x, y], l = 1, alpha = 5
    ref = WrenchFunction(lambda M, t: 5.0 * (1 + M.translation[1] ** 2) * M.translation[:2])
    M = pin.SE3(np.eye(3), np.array([0.6, 0.8, 0.0]))
    np.testing.assert_allclose(
        ref.wrench(M, 0.0, np.zeros((1, 2))), 5.0 * 1.64 * np.array([0.6, 0.8]), rtol=1e-15
    )


def test_zero_force_has_the_workspace_size() -> None:
    np.testing.assert_allclose(ZeroForce().wrench(IDENTITY, 0.0, np.ones((2, 6))), np.zeros(6))


# ---------------------------------------------------------------------- ConstraintForce
@pytest.mark.parametrize("bad", [np.nan, [1.0, np.inf], [[1.0, 2.0]]])
def test_constraint_force_rejects_bad_magnitudes(bad: object) -> None:
    with pytest.raises(InvalidReferenceError, match=r"ConstraintForce magnitudes? (must|contains)"):
        ConstraintForce(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [-0.1, np.nan, np.inf])
def test_constraint_force_rejects_a_bad_ramp_time(bad: float) -> None:
    with pytest.raises(InvalidReferenceError, match=r"ramp_time must be (>= 0|a finite number)"):
        ConstraintForce(1.0, ramp_time=bad)


def test_constraint_force_rejects_a_magnitude_count_mismatch() -> None:
    with pytest.raises(InvalidReferenceError, match="2 magnitudes but the constraint has m = 3"):
        ConstraintForce([1.0, 2.0]).wrench(IDENTITY, 0.0, np.eye(3, 6))


def test_plane_desired_wrench_presses_f_newtons_along_the_inward_normal() -> None:
    rng = np.random.default_rng(8)
    normal = rng.standard_normal(3) * 3.0  # not unit: the plane normalises it
    plane = Plane(rng.standard_normal(3), normal)
    M = pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3))
    w = ConstraintForce(7.5).wrench(M, 0.0, plane.jacobian(M))
    n = normal / np.linalg.norm(normal)
    np.testing.assert_allclose(w, np.concatenate([-7.5 * n, np.zeros(3)]), rtol=0, atol=1e-14)


def test_plane_desired_wrench_in_a_position_workspace_has_three_components() -> None:
    plane = Plane((0.0, 0.0, 0.1), (0.0, 0.0, 1.0))
    G_w = plane.jacobian(IDENTITY)[:, :3]
    np.testing.assert_allclose(ConstraintForce(4.0).wrench(IDENTITY, 0.0, G_w), [0, 0, -4.0])


def test_circle_desired_force_has_magnitude_f_despite_the_squared_form() -> None:
    # the squared form has |grad h| = 2 r; the desired force must still be f newtons, radial
    # outward (the tool is inside the ring and presses on it)
    circle = Circle(radius=1.5)
    p = 1.5 * np.array([np.cos(0.7), np.sin(0.7), 0.0])
    M = pin.SE3(np.eye(3), p)
    G_w = circle.jacobian(M)[:, :2]
    w = ConstraintForce(3.0).wrench(M, 0.0, G_w)
    np.testing.assert_allclose(w, 3.0 * p[:2] / 1.5, rtol=0, atol=1e-14)


def test_one_magnitude_per_row_for_two_rows() -> None:
    G_w = np.array([[0.0, 0.0, 2.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    w = ConstraintForce([5.0, 0.5]).wrench(IDENTITY, 0.0, G_w)
    np.testing.assert_allclose(w, [0, 0, -5.0, 0, 0, -0.5], rtol=0, atol=1e-15)


# ---------------------------------------------------------------------- ramp
RAMP = 0.4


def _quintic(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = np.clip(t / RAMP, 0.0, 1.0)
    inside = (t > 0) & (t < RAMP)
    f = 10 * s**3 - 15 * s**4 + 6 * s**5
    d1 = np.where(inside, 30 * s**2 * (1 - s) ** 2 / RAMP, 0.0)
    d2 = np.where(inside, 60 * s * (1 - s) * (1 - 2 * s) / RAMP**2, 0.0)
    return f, d1, d2


def test_ramp_is_zero_at_start_and_one_after_ramp_time() -> None:
    ref = ConstraintForce(1.0, ramp_time=RAMP)
    got = [ref.scale(t) for t in (-1.0, 0.0, RAMP, RAMP + 1e-9, 10.0)]
    np.testing.assert_allclose(got, [0.0, 0.0, 1.0, 1.0, 1.0], rtol=0, atol=0)


def test_ramp_values_follow_the_quintic() -> None:
    ref = ConstraintForce(1.0, ramp_time=RAMP)
    t = np.linspace(-0.1, RAMP + 0.1, 97)
    np.testing.assert_allclose([ref.scale(x) for x in t], _quintic(t)[0], rtol=0, atol=1e-14)


def test_ramp_first_derivative_is_continuous_by_finite_differences() -> None:
    # central differences, step 1e-6: truncation ~1e-12 s^2 |f'''| ~ 1e-9, round-off ~1e-10
    ref = ConstraintForce(1.0, ramp_time=RAMP)
    h = 1e-6
    t = np.concatenate([np.linspace(-0.05, RAMP + 0.05, 61), [0.0, RAMP]])
    fd = [(ref.scale(x + h) - ref.scale(x - h)) / (2 * h) for x in t]
    np.testing.assert_allclose(fd, _quintic(t)[1], rtol=0, atol=1e-7)


def test_ramp_second_derivative_matches_the_quintic_by_finite_differences() -> None:
    # step 1e-4 away from the junctions: truncation h^2 max|f^(4)| / 12 = 1e-8 * (360 / T^4)
    # / 12 ~ 1.2e-5; round-off 4 eps / h^2 ~ 1e-7
    ref = ConstraintForce(1.0, ramp_time=RAMP)
    h = 1e-4
    t = np.linspace(-0.05, RAMP + 0.05, 61)
    t = t[(np.abs(t) > 2 * h) & (np.abs(t - RAMP) > 2 * h)]
    fd = [(ref.scale(x + h) - 2 * ref.scale(x) + ref.scale(x - h)) / h**2 for x in t]
    np.testing.assert_allclose(fd, _quintic(t)[2], rtol=0, atol=1e-4)


@pytest.mark.parametrize("junction", [0.0, RAMP], ids=["start", "end"])
def test_ramp_second_derivative_is_continuous_at_the_junctions(junction: float) -> None:
    # C2: the second difference across a junction vanishes like h (f''' jumps by 60 / T^3,
    # so it is 10 h / T^3 = 4.7e-4 at h = 3e-6, plus round-off 4 eps / h^2 = 1e-4); a
    # C1-only ramp would leave a value of the order of max|f''| ~ 36.
    ref = ConstraintForce(1.0, ramp_time=RAMP)
    h = 3e-6
    x = junction
    fd = (ref.scale(x + h) - 2 * ref.scale(x) + ref.scale(x - h)) / h**2
    np.testing.assert_allclose(fd, 0.0, rtol=0, atol=2e-3)


def test_ramped_wrench_is_the_scaled_full_wrench() -> None:
    plane = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    G = plane.jacobian(IDENTITY)
    ref = ConstraintForce(10.0, ramp_time=RAMP)
    s = 0.3 / RAMP
    expected = -10.0 * (10 * s**3 - 15 * s**4 + 6 * s**5) * np.array([0, 1.0, 0, 0, 0, 0])
    np.testing.assert_allclose(ref.wrench(IDENTITY, 0.3, G), expected, rtol=1e-14, atol=1e-15)
