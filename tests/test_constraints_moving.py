"""Moving: h(chi, t) = c(M_s(t)^-1 chi, t) (eqn 3.1')."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _fd import (
    EPS2,
    assert_evaluate_matches_methods,
    assert_terms_match_fd,
    random_placement,
    random_twist,
)

from motionforce.constraints import (
    AxisAlignment,
    Circle,
    Constraint,
    Cylinder,
    FunctionConstraint,
    FunctionMotion,
    Moving,
    Oscillation,
    Plane,
    RigidMotion,
    Rotation,
    Sphere,
)
from motionforce.errors import ConstraintError, NonFiniteError

INNER = {
    "plane": lambda: Plane((0.1, -0.2, 0.3), (1.0, 2.0, 2.0)),
    "sphere": lambda: Sphere((0.1, 0.0, -0.1), 0.4),
    "circle": lambda: Circle((0.1, -0.1), radius=0.6),
    "alignment": lambda: AxisAlignment((0.0, 1.0, 1.0), (1.0, 0.0, -1.0)),
}
MOTION = {
    "oscillation": lambda: Oscillation((0.3, -0.2, 1.0), 0.05, 2.0, phase=0.3),
    "rotation": lambda: Rotation((1.0, 1.0, 2.0), (0.2, 0.1, -0.3), 1.3),
}


@pytest.mark.parametrize("motion", sorted(MOTION))
@pytest.mark.parametrize("inner", sorted(INNER))
@pytest.mark.parametrize("seed", range(3))
def test_derivatives_match_finite_differences(inner: str, motion: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    c = Moving(INNER[inner](), MOTION[motion]())
    assert_terms_match_fd(c, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng))


@pytest.mark.parametrize("motion", sorted(MOTION))
@pytest.mark.parametrize("inner", sorted(INNER))
def test_evaluate_matches_separate_methods(inner: str, motion: str) -> None:
    rng = np.random.default_rng(11)
    c = Moving(INNER[inner](), MOTION[motion]())
    assert_evaluate_matches_methods(c, random_placement(rng), 1.1, random_twist(rng))


def test_oscillating_plane_value() -> None:
    # "A plane oscillating 0.05 sin(2t) along its normal": h = z - 0.05 sin 2t.
    c = Moving(Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Oscillation((0.0, 0.0, 1.0), 0.05, 2.0))
    M = pin.SE3(pin.exp3(np.array([0.2, 0.1, 0.0])), np.array([0.3, 0.1, 0.02]))
    np.testing.assert_allclose(c.value(M, 0.4), [0.02 - 0.05 * np.sin(0.8)], rtol=1e-14)


def test_oscillating_plane_time_derivative() -> None:
    c = Moving(Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Oscillation((0.0, 0.0, 1.0), 0.05, 2.0))
    np.testing.assert_allclose(
        c.time_derivative(pin.SE3.Identity(), 0.4), [-0.1 * np.cos(0.8)], rtol=1e-14
    )


def test_moving_circle_centre_value() -> None:
    # "The circle's centre moving as (0.1 sin 2t, 0)": h = r^2 - (x - 0.1 sin 2t)^2 - y^2.
    c = Moving(Circle(radius=0.5), Oscillation((1.0, 0.0, 0.0), 0.1, 2.0))
    x, y, t = 0.3, -0.2, 0.7
    M = pin.SE3(np.eye(3), np.array([x, y, 0.0]))
    expected = 0.25 - (x - 0.1 * np.sin(2 * t)) ** 2 - y**2
    np.testing.assert_allclose(c.value(M, t), [expected], rtol=1e-14)


def test_point_carried_by_rotating_drum_keeps_its_value() -> None:
    motion = Rotation((0.0, 0.0, 1.0), (0.1, 0.2, 0.0), 1.7)
    c = Moving(Sphere((0.4, 0.0, 0.1), 0.3), motion)
    M0 = pin.SE3(pin.exp3(np.array([0.1, 0.2, 0.3])), np.array([0.9, -0.4, 0.5]))
    carried = motion.placement(2.3) * M0  # a placement fixed in the surface frame
    np.testing.assert_allclose(c.value(carried, 2.3), c.value(M0, 0.0), rtol=1e-14)


def test_hddot_is_G_nudot_plus_drift_along_an_accelerating_path() -> None:
    # Along p(s) = p + s v + s^2/2 a, R(s) = exp(s w + s^2/2 alpha) R0, t + s, the classical
    # acceleration at s = 0 is [a; alpha]: hddot = G [a; alpha] + drift.
    rng = np.random.default_rng(5)
    c = Moving(AxisAlignment((0.0, 0.0, 1.0), (0.0, 1.0, 1.0)), Rotation((0, 1, 0), (1, 0, 0), 0.8))
    c2 = Moving(Sphere((0.0, 0.0, 0.0), 0.5), Oscillation((1.0, 0.0, 1.0), 0.1, 3.0))
    M0, t0 = random_placement(rng), 0.6
    nu, nudot = random_twist(rng), random_twist(rng)
    for con in (c, c2):

        def h(s: float, con: Constraint = con) -> np.ndarray:
            R = pin.exp3(s * nu[3:] + 0.5 * s * s * nudot[3:]) @ M0.rotation
            p = M0.translation + s * nu[:3] + 0.5 * s * s * nudot[:3]
            return con.value(pin.SE3(R, p), t0 + s)

        hddot = (h(EPS2) - 2.0 * h(0.0) + h(-EPS2)) / EPS2**2
        terms = con.evaluate(M0, t0, nu)
        np.testing.assert_allclose(hddot, terms.G @ nudot + terms.drift, rtol=1e-6, atol=2e-6)


def test_nested_moving_matches_finite_differences() -> None:
    rng = np.random.default_rng(8)
    inner = Moving(
        Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.4), Oscillation((1, 0, 0), 0.1, 2.0)
    )
    c = Moving(inner, Rotation((0.0, 0.0, 1.0), (0.3, 0.0, 0.0), 0.9))
    assert_terms_match_fd(c, random_placement(rng), 1.4, random_twist(rng))


def test_time_dependent_inner_constraint_matches_finite_differences() -> None:
    # Inner h_t and drift (here numerical, ~1e-8 accurate) enter the chain rule.
    inner = FunctionConstraint(
        lambda M, t: M.translation[2] - 0.05 * np.sin(3.0 * M.translation[0] - 2.0 * t), 1
    )
    c = Moving(inner, Rotation((0.0, 1.0, 1.0), (0.0, 0.0, 0.2), 0.6))
    rng = np.random.default_rng(9)
    assert_terms_match_fd(c, random_placement(rng), 0.8, random_twist(rng))


def test_function_motion_matches_finite_differences() -> None:
    def placement(t: float) -> pin.SE3:
        return pin.SE3(
            pin.exp3(np.array([0.3 * np.sin(t), 0.2 * t, 0.1])), np.array([np.cos(t), 0.0, t * t])
        )

    c = Moving(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 1.0)), FunctionMotion(placement))
    rng = np.random.default_rng(10)
    assert_terms_match_fd(c, random_placement(rng), 0.5, random_twist(rng))


def test_dim_and_flags_are_the_inner_ones() -> None:
    c = Moving(AxisAlignment((0, 0, 1), (0, 0, 1)), Oscillation((0, 0, 1), 0.1, 1.0))
    assert (c.dim, c.unilateral, c.is_stationary) == (2, (False, False), False)


def test_rejects_non_constraint() -> None:
    with pytest.raises(ConstraintError, match="Moving constraint must be a Constraint"):
        Moving("plane", Oscillation((0, 0, 1), 0.1, 1.0))  # type: ignore[arg-type]


def test_rejects_non_motion() -> None:
    with pytest.raises(ConstraintError, match="Moving motion must be a RigidMotion"):
        Moving(Plane((0, 0, 0), (0, 0, 1)), pin.SE3.Identity())  # type: ignore[arg-type]


def test_static_custom_motion_gives_the_inner_terms() -> None:
    class Still(RigidMotion):
        def placement(self, t: float) -> pin.SE3:
            return pin.SE3.Identity()

        def velocity(self, t: float) -> np.ndarray:
            return np.zeros(6)

        def acceleration(self, t: float) -> np.ndarray:
            return np.zeros(6)

    rng = np.random.default_rng(12)
    M, nu = random_placement(rng), random_twist(rng)
    plane = Plane((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    terms, ref = Moving(plane, Still()).evaluate(M, 0.0, nu), plane.evaluate(M, 0.0, nu)
    for term in ("h", "G", "h_t", "drift"):
        np.testing.assert_allclose(getattr(terms, term), getattr(ref, term), rtol=0, atol=1e-15)


def test_moving_errors_name_the_value_and_the_fix() -> None:
    plane = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ConstraintError, match=r"must be a Constraint.*'plane'.*Moving\(Plane"):
        Moving("plane", Oscillation((0, 0, 1), 0.01, 3.0))  # type: ignore[arg-type]
    with pytest.raises(ConstraintError, match=r"must be a RigidMotion.*got float.*Oscillation\("):
        Moving(plane, 0.5)  # type: ignore[arg-type]


def test_a_non_finite_placement_is_named_as_such() -> None:
    # the relative twist is NaN then too; the message names the placement, not the twist
    moving = Moving(Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Oscillation((0, 0, 1), 0.01, 2.0))
    bad = pin.SE3(np.eye(3), np.array([0.1, np.nan, 0.2]))
    with pytest.raises(NonFiniteError, match="placement contains a non-finite value"):
        moving.evaluate(bad, 0.0, np.zeros(6))
