"""Plane: h = n . (p - p0) with n normalised (eqn 3.1)."""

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

from motionforce.constraints import Plane
from motionforce.errors import ConstraintError, NonFiniteError, ShapeError


def test_value_is_signed_distance_with_normalised_normal() -> None:
    plane = Plane((0.0, 0.0, 0.2), (0.0, 0.0, 5.0))
    M = pin.SE3(np.eye(3), np.array([0.3, -0.1, 0.5]))
    np.testing.assert_allclose(plane.value(M), [0.3], rtol=0, atol=1e-15)


def test_value_is_positive_on_the_normal_side() -> None:
    plane = Plane((1.0, 2.0, 3.0), (1.0, 1.0, 0.0))
    above = pin.SE3(np.eye(3), np.array([1.0, 2.0, 3.0]) + 0.01 * np.array([1.0, 1.0, 0.0]))
    assert plane.value(above)[0] > 0.0


def test_unit_normal_is_stored() -> None:
    plane = Plane((0.0, 0.0, 0.0), (3.0, 0.0, 4.0))
    np.testing.assert_allclose(plane.normal, [0.6, 0.0, 0.8], rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_derivatives_match_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(seed)
    plane = Plane(rng.normal(size=3), rng.normal(size=3))
    assert_terms_match_fd(plane, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng))


def test_evaluate_matches_separate_methods() -> None:
    rng = np.random.default_rng(1)
    plane = Plane(rng.normal(size=3), rng.normal(size=3))
    assert_evaluate_matches_methods(plane, random_placement(rng), 0.4, random_twist(rng))


def test_returned_jacobian_is_a_copy() -> None:
    plane = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    G = plane.jacobian(pin.SE3.Identity())
    G[0, 2] = 99.0
    np.testing.assert_array_equal(plane.jacobian(pin.SE3.Identity()), [[0, 0, 1, 0, 0, 0]])


def test_is_stationary_and_unilateral() -> None:
    plane = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    assert (plane.dim, plane.unilateral, plane.is_stationary) == (1, (True,), True)


def test_zero_normal_is_rejected() -> None:
    with pytest.raises(
        ConstraintError, match=r"normal must be a non-zero vector, got \[0.0, 0.0, 0.0\]"
    ):
        Plane((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def test_non_finite_point_is_rejected() -> None:
    with pytest.raises(NonFiniteError, match="Plane point contains a non-finite value"):
        Plane((0.0, np.nan, 0.0), (0.0, 0.0, 1.0))


def test_wrong_size_normal_is_rejected() -> None:
    with pytest.raises(ShapeError, match=r"Plane normal must have shape \(3,\), got shape \(2,\)"):
        Plane((0.0, 0.0, 0.0), (0.0, 1.0))


def test_wrong_size_twist_is_rejected() -> None:
    plane = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ShapeError, match=r"twist must have shape \(6,\)"):
        plane.drift(pin.SE3.Identity(), 0.0, np.zeros(3))


def test_row_terms_match_the_separate_methods() -> None:
    assert_row_terms_match_methods(
        Plane((0.1, 0.2, 0.3), (0.3, -0.5, 0.8)), np.random.default_rng(5)
    )
