"""Cylinder: h = dist(p, axis) - r outside, r - dist inside (eqn 3.1)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _fd import (
    assert_evaluate_matches_methods,
    assert_row_terms_match_methods,
    assert_terms_match_fd,
    random_placement,
    random_twist,
)

from motionforce.constraints import Cylinder
from motionforce.errors import ConstraintError


def _at(p) -> pin.SE3:
    return pin.SE3(np.eye(3), np.asarray(p, dtype=float))


def test_outside_value_is_axis_distance_minus_radius() -> None:
    cyl = Cylinder((0.0, 0.0, 1.0), (0.0, 0.0, 2.0), 0.3)
    np.testing.assert_allclose(cyl.value(_at((0.3, 0.4, -7.0))), [0.2], rtol=0, atol=1e-15)


def test_inside_value_is_radius_minus_axis_distance() -> None:
    cyl = Cylinder((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.5, side="inside")
    np.testing.assert_allclose(cyl.value(_at((4.0, 0.0, 0.2))), [0.3], rtol=0, atol=1e-15)


def test_axis_sign_does_not_matter() -> None:
    rng = np.random.default_rng(0)
    M = random_placement(rng)
    a = Cylinder((0.1, 0.0, 0.0), (1.0, 2.0, 3.0), 0.4)
    b = Cylinder((0.1, 0.0, 0.0), (-1.0, -2.0, -3.0), 0.4)
    np.testing.assert_allclose(a.jacobian(M), b.jacobian(M), rtol=0, atol=1e-15)


@pytest.mark.parametrize("side", ["outside", "inside"])
@pytest.mark.parametrize("seed", range(4))
def test_derivatives_match_finite_differences(side: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    cyl = Cylinder(rng.uniform(-0.2, 0.2, size=3), rng.normal(size=3), 0.5, side=side)
    assert_terms_match_fd(cyl, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng))


@pytest.mark.parametrize("side", ["inside", "outside"])
def test_evaluate_matches_separate_methods(side: str) -> None:
    rng = np.random.default_rng(5)
    cyl = Cylinder((0.0, 0.1, 0.0), (0.0, 1.0, 1.0), 0.2, side=side)
    for _ in range(300):
        M, nu = random_placement(rng), random_twist(rng)
        d = M.translation - cyl.point
        rho = float(np.linalg.norm(d - (d @ cyl.axis) * cyl.axis))
        scale = float(nu[:3] @ nu[:3]) / rho
        assert_evaluate_matches_methods(cyl, M, 0.0, nu, drift_scale=scale)


def test_motion_along_the_axis_has_no_drift() -> None:
    cyl = Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.5)
    drift = cyl.drift(_at((0.5, 0.0, 0.0)), 0.0, np.array([0.0, 0.0, 3.0, 1.0, 2.0, 3.0]))
    np.testing.assert_allclose(drift, [0.0], rtol=0, atol=1e-15)


def test_point_on_the_axis_raises() -> None:
    cyl = Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.5)
    with pytest.raises(ConstraintError, match="gradient is undefined on the axis"):
        cyl.jacobian(_at((0.0, 0.0, 2.0)))


def test_zero_axis_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="Cylinder axis must be a non-zero vector"):
        Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.5)


def test_negative_radius_is_rejected() -> None:
    with pytest.raises(ConstraintError, match=r"Cylinder radius must be > 0 \(metres\), got -1.0"):
        Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -1.0)


def test_bad_side_is_rejected() -> None:
    with pytest.raises(ConstraintError, match=r"Cylinder side must be 'outside'.*got 'in'"):
        Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0, side="in")


@pytest.mark.parametrize("side", ["inside", "outside"])
def test_row_terms_match_the_separate_methods(side: str) -> None:
    assert_row_terms_match_methods(
        Cylinder((0.1, 0.2, 0.3), (0.3, -0.5, 0.8), 0.4, side=side), np.random.default_rng(5)
    )
