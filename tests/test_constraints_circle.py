"""Circle (planar arms, squared form): h = r^2 - |d|^2 inside, |d|^2 - r^2 outside."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _fd import (
    assert_evaluate_matches_methods,
    assert_terms_match_fd,
    random_placement,
    random_twist,
)

from motionforce.constraints import Circle
from motionforce.errors import ConstraintError, ShapeError


def _at(p) -> pin.SE3:
    return pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.5])), np.asarray(p, dtype=float))


def test_default_is_the_papers_inside_circle() -> None:
    # The paper's example: x^2 + y^2 = l^2, the arm at the origin inside the ring.
    circle = Circle(radius=2.0)
    x, y, z = 0.5, -1.0, 7.0
    np.testing.assert_allclose(circle.value(_at((x, y, z))), [4.0 - x**2 - y**2], rtol=1e-15)


def test_outside_value_is_opposite_sign() -> None:
    circle = Circle((0.1, 0.2), radius=0.5, side="outside")
    x, y = 0.9, -0.4
    np.testing.assert_allclose(
        circle.value(_at((x, y, 0.0))), [(x - 0.1) ** 2 + (y - 0.2) ** 2 - 0.25], rtol=1e-14
    )


def test_only_in_plane_columns_are_nonzero() -> None:
    G = Circle((0.1, 0.2), radius=0.5).jacobian(_at((0.4, 0.6, 0.3)))
    np.testing.assert_allclose(G, [[-0.6, -0.8, 0.0, 0.0, 0.0, 0.0]], rtol=0, atol=1e-15)


def test_xz_plane_uses_x_and_z() -> None:
    circle = Circle((0.0, 1.0), radius=0.5, plane="xz")
    G = circle.jacobian(_at((0.3, 9.0, 1.4)))
    np.testing.assert_allclose(G, [[-0.6, 0.0, -0.8, 0.0, 0.0, 0.0]], rtol=0, atol=1e-15)


@pytest.mark.parametrize("plane", ["xy", "xz", "yz"])
@pytest.mark.parametrize("side", ["inside", "outside"])
def test_derivatives_match_finite_differences(plane: str, side: str) -> None:
    rng = np.random.default_rng(len(plane + side))
    circle = Circle(rng.uniform(-0.2, 0.2, size=2), radius=0.7, side=side, plane=plane)
    assert_terms_match_fd(
        circle, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng)
    )


def test_evaluate_matches_separate_methods() -> None:
    rng = np.random.default_rng(2)
    circle = Circle((0.1, -0.1), radius=0.3, plane="yz")
    assert_evaluate_matches_methods(circle, random_placement(rng), 0.0, random_twist(rng))


def test_drift_is_minus_twice_planar_speed_squared() -> None:
    drift = Circle(radius=1.0).drift(_at((1.0, 0.0, 0.0)), 0.0, np.array([1.0, 2.0, 5, 6, 7, 8]))
    np.testing.assert_allclose(drift, [-2.0 * (1.0 + 4.0)], rtol=1e-15)


def test_missing_radius_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="Circle needs a radius"):
        Circle((0.0, 0.0))


def test_negative_radius_is_rejected() -> None:
    with pytest.raises(ConstraintError, match=r"Circle radius must be > 0 \(metres\), got -0.5"):
        Circle(radius=-0.5)


def test_bad_side_is_rejected() -> None:
    with pytest.raises(ConstraintError, match=r"Circle side must be 'inside'.*got 'Inside'"):
        Circle(radius=1.0, side="Inside")


def test_bad_plane_is_rejected() -> None:
    with pytest.raises(
        ConstraintError, match=r"Circle plane must be one of \['xy', 'xz', 'yz'\], got 'zx'"
    ):
        Circle(radius=1.0, plane="zx")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"radius": 1.0, "plane": "ab"}, r"plane must be one of .*got 'ab'.*plane='xy'"),
        ({"radius": 1.0, "side": "up"}, r"side must be .*got 'up'\. Pass e\.g\. side="),
    ],
)
def test_circle_errors_name_the_value_and_the_fix(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ConstraintError, match=match):
        Circle(**kwargs)  # type: ignore[arg-type]


def test_a_radius_given_as_text_is_a_shape_error_with_the_fix() -> None:
    with pytest.raises(ShapeError, match=r"Circle radius must be a real number.*'1'.*radius=0\.5"):
        Circle(radius="1")  # type: ignore[arg-type]
