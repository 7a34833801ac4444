"""Sphere: h = |p - c| - r outside, r - |p - c| inside (eqn 3.1)."""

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

from motionforce.constraints import Sphere
from motionforce.errors import ConstraintError


def _at(p) -> pin.SE3:
    return pin.SE3(np.eye(3), np.asarray(p, dtype=float))


def test_outside_value_is_distance_minus_radius() -> None:
    sphere = Sphere((1.0, 0.0, 0.0), 0.5)
    np.testing.assert_allclose(sphere.value(_at((1.0, 0.0, 0.8))), [0.3], rtol=0, atol=1e-15)


def test_inside_value_is_radius_minus_distance() -> None:
    sphere = Sphere((1.0, 0.0, 0.0), 0.5, side="inside")
    np.testing.assert_allclose(sphere.value(_at((1.0, 0.0, 0.2))), [0.3], rtol=0, atol=1e-15)


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_gradient_points_into_free_space(side: str) -> None:
    sphere = Sphere((0.0, 0.0, 0.0), 1.0, side=side)
    G = sphere.jacobian(_at((0.0, 0.0, 1.0)))
    expected = [0, 0, 1, 0, 0, 0] if side == "outside" else [0, 0, -1, 0, 0, 0]
    np.testing.assert_allclose(G, [expected], rtol=0, atol=1e-15)


@pytest.mark.parametrize("side", ["outside", "inside"])
@pytest.mark.parametrize("seed", range(4))
def test_derivatives_match_finite_differences(side: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    sphere = Sphere(rng.uniform(-0.2, 0.2, size=3), 0.6, side=side)
    assert_terms_match_fd(
        sphere, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng)
    )


@pytest.mark.parametrize("side", ["inside", "outside"])
def test_evaluate_matches_separate_methods(side: str) -> None:
    rng = np.random.default_rng(3)
    sphere = Sphere((0.1, 0.2, 0.3), 0.4, side=side)
    for _ in range(300):
        M, nu = random_placement(rng), random_twist(rng)
        scale = float(nu[:3] @ nu[:3]) / float(np.linalg.norm(M.translation - sphere.center))
        assert_evaluate_matches_methods(sphere, M, 0.0, nu, drift_scale=scale)


def test_drift_is_curvature_times_tangential_speed_squared() -> None:
    # On the sphere, moving tangentially at speed v: d^2/ds^2 (|p + s v| - r) = v^2 / r.
    sphere = Sphere((0.0, 0.0, 0.0), 0.5)
    drift = sphere.drift(_at((0.5, 0.0, 0.0)), 0.0, np.array([0.0, 2.0, 0.0, 0.3, 0.0, 0.0]))
    np.testing.assert_allclose(drift, [4.0 / 0.5], rtol=1e-14)


def test_centre_raises_with_clear_message() -> None:
    sphere = Sphere((0.1, 0.2, 0.3), 0.5)
    with pytest.raises(ConstraintError, match="gradient is undefined at the centre"):
        sphere.jacobian(_at((0.1, 0.2, 0.3)))


def test_centre_raises_in_evaluate() -> None:
    sphere = Sphere((0.0, 0.0, 0.0), 0.5, side="inside")
    with pytest.raises(ConstraintError, match="undefined at the centre"):
        sphere.evaluate(_at((0.0, 0.0, 0.0)), 0.0, np.zeros(6))


@pytest.mark.parametrize("radius", [-0.1, 0.0])
def test_non_positive_radius_is_rejected(radius: float) -> None:
    with pytest.raises(ConstraintError, match=r"Sphere radius must be > 0 \(metres\), got"):
        Sphere((0.0, 0.0, 0.0), radius)


def test_bad_side_is_rejected() -> None:
    with pytest.raises(
        ConstraintError, match=r"side must be 'outside' .* or 'inside' .*got 'above'"
    ):
        Sphere((0.0, 0.0, 0.0), 1.0, side="above")


@pytest.mark.parametrize("side", ["inside", "outside"])
def test_row_terms_match_the_separate_methods(side: str) -> None:
    assert_row_terms_match_methods(
        Sphere((0.1, 0.2, 0.3), 0.4, side=side), np.random.default_rng(5)
    )
