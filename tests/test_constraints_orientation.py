"""AxisAlignment, FixedOrientation and FlatFaceOnPlane (orientation rows, eqn 3.1)."""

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

from motionforce.constraints import AxisAlignment, FixedOrientation, FlatFaceOnPlane, Plane
from motionforce.errors import ConstraintError


def _rotation_taking(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A rotation R with R a = b (unit vectors, not antiparallel)."""
    return pin.Quaternion.FromTwoVectors(a, b).toRotationMatrix()


# ---- AxisAlignment --------------------------------------------------------------------


def test_alignment_is_zero_when_tool_axis_is_along_direction() -> None:
    d = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    R = _rotation_taking(np.array([0.0, 1.0, 0.0]), d)
    c = AxisAlignment((0.0, 1.0, 0.0), d)
    np.testing.assert_allclose(c.value(pin.SE3(R, np.ones(3))), [0.0, 0.0], rtol=0, atol=1e-15)


def test_alignment_also_vanishes_on_the_antiparallel_branch() -> None:
    c = AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    flipped = pin.SE3(pin.exp3(np.array([np.pi, 0.0, 0.0])), np.zeros(3))
    np.testing.assert_allclose(c.value(flipped), [0.0, 0.0], rtol=0, atol=1e-15)
    assert c.cosine(flipped) == pytest.approx(-1.0)


def test_alignment_rows_are_tool_axis_components_on_the_basis() -> None:
    rng = np.random.default_rng(0)
    c = AxisAlignment((1.0, 0.0, 0.0), rng.normal(size=3))
    M = random_placement(rng)
    t1, t2 = c.basis
    b = M.rotation[:, 0]
    np.testing.assert_allclose(c.value(M), [t1 @ b, t2 @ b], rtol=0, atol=1e-15)


@pytest.mark.parametrize("direction", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (0.3, -0.4, 0.8)])
def test_basis_is_orthonormal_right_handed_and_normal_to_direction(direction) -> None:
    c = AxisAlignment((0.0, 0.0, 1.0), direction)
    t1, t2 = c.basis
    frame = np.column_stack([t1, t2, c.direction])
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), rtol=0, atol=1e-15)
    assert np.linalg.det(frame) == pytest.approx(1.0, abs=1e-14)


def test_basis_for_vertical_direction_is_x_y() -> None:
    t1, t2 = AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, 2.0)).basis
    np.testing.assert_allclose(np.vstack([t1, t2]), [[1, 0, 0], [0, 1, 0]], rtol=0, atol=0)


def test_alignment_rows_are_bilateral() -> None:
    c = AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
    assert (c.dim, c.unilateral, c.is_stationary) == (2, (False, False), True)


@pytest.mark.parametrize("seed", range(5))
def test_alignment_derivatives_match_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(seed)
    c = AxisAlignment(rng.normal(size=3), rng.normal(size=3))
    assert_terms_match_fd(c, random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng))


def test_alignment_evaluate_matches_separate_methods() -> None:
    rng = np.random.default_rng(9)
    c = AxisAlignment((0.0, 1.0, 1.0), (1.0, 0.0, 0.0))
    for _ in range(300):
        assert_evaluate_matches_methods(c, random_placement(rng), 0.0, random_twist(rng))


def test_alignment_zero_axis_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="AxisAlignment tool_axis must be a non-zero vector"):
        AxisAlignment((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def test_alignment_zero_direction_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="AxisAlignment direction must be a non-zero vector"):
        AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


# ---- FixedOrientation -----------------------------------------------------------------


def test_fixed_orientation_is_zero_at_target() -> None:
    Rt = pin.exp3(np.array([0.4, -0.2, 1.0]))
    c = FixedOrientation(Rt)
    np.testing.assert_allclose(c.value(pin.SE3(Rt, np.ones(3))), np.zeros(3), rtol=0, atol=1e-15)


def test_fixed_orientation_value_is_twice_gibbs_vector_of_world_error() -> None:
    Rt = pin.exp3(np.array([0.4, -0.2, 1.0]))
    u = np.array([2.0, -1.0, 2.0]) / 3.0
    theta = 2.0
    R = pin.exp3(theta * u) @ Rt  # world-frame error exp(theta [u]x)
    c = FixedOrientation(Rt)
    np.testing.assert_allclose(
        c.value(pin.SE3(R, np.zeros(3))), 2.0 * np.tan(theta / 2.0) * u, rtol=1e-13
    )


@pytest.mark.parametrize("seed", range(5))
def test_fixed_orientation_derivatives_match_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(seed)
    Rt = pin.exp3(rng.normal(size=3))
    # Rotation errors up to ~120 deg: |h| = 2 tan(theta / 2) <= ~3.5.
    M = pin.SE3(pin.exp3(rng.uniform(-1.2, 1.2, size=3)) @ Rt, rng.normal(size=3))
    assert_terms_match_fd(FixedOrientation(Rt), M, 0.0, random_twist(rng))


def test_fixed_orientation_evaluate_matches_separate_methods() -> None:
    rng = np.random.default_rng(4)
    c = FixedOrientation(pin.exp3(rng.normal(size=3)))
    for _ in range(300):  # (rotations within 1e-6 rad of a half turn raise; none is drawn)
        assert_evaluate_matches_methods(c, random_placement(rng), 0.0, random_twist(rng))


def test_fixed_orientation_jacobian_is_identity_at_target() -> None:
    Rt = pin.exp3(np.array([0.1, 0.2, 0.3]))
    G = FixedOrientation(Rt).jacobian(pin.SE3(Rt, np.zeros(3)))
    np.testing.assert_allclose(G, np.hstack([np.zeros((3, 3)), np.eye(3)]), rtol=0, atol=1e-15)


def test_fixed_orientation_hddot_is_G_nudot_plus_drift() -> None:
    # Along R(s) = exp(s w + s^2/2 alpha) R0 the angular velocity at 0 is w and its
    # derivative alpha; the second difference of h must equal G [0; alpha] + drift.
    rng = np.random.default_rng(7)
    Rt = pin.exp3(rng.normal(size=3))
    R0 = pin.exp3(rng.uniform(-0.8, 0.8, size=3)) @ Rt
    w, alpha = rng.normal(size=3), rng.normal(size=3)
    c = FixedOrientation(Rt)

    def h(s: float) -> np.ndarray:
        return c.value(pin.SE3(pin.exp3(s * w + 0.5 * s * s * alpha) @ R0, np.zeros(3)))

    hddot = (h(EPS2) - 2.0 * h(0.0) + h(-EPS2)) / EPS2**2
    M0 = pin.SE3(R0, np.zeros(3))
    twist = np.concatenate([np.zeros(3), w])
    predicted = c.jacobian(M0) @ np.concatenate([np.zeros(3), alpha]) + c.drift(M0, 0.0, twist)
    np.testing.assert_allclose(hddot, predicted, rtol=1e-6, atol=2e-6)


def test_fixed_orientation_half_turn_raises() -> None:
    c = FixedOrientation(np.eye(3))
    with pytest.raises(ConstraintError, match="undefined when the end-effector is rotated by half"):
        c.value(pin.SE3(pin.exp3(np.array([0.0, np.pi, 0.0])), np.zeros(3)))


def test_fixed_orientation_rejects_non_rotation() -> None:
    with pytest.raises(ConstraintError, match="must be a proper rotation matrix"):
        FixedOrientation(np.diag([1.0, 1.0, -1.0]))


# ---- FlatFaceOnPlane ------------------------------------------------------------------


def test_flat_face_rows_are_plane_then_tilts() -> None:
    rng = np.random.default_rng(3)
    face = FlatFaceOnPlane((0.0, 0.0, 0.1), (0.0, 0.0, 1.0))
    M = random_placement(rng)
    expected = np.concatenate(
        [
            Plane((0.0, 0.0, 0.1), (0.0, 0.0, 1.0)).value(M),
            AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)).value(M),
        ]
    )
    np.testing.assert_allclose(face.value(M), expected, rtol=0, atol=1e-15)


def test_flat_face_has_one_surface_row_and_two_tilts() -> None:
    face = FlatFaceOnPlane((0.0, 0.0, 0.0), (0.0, 1.0, 1.0), tool_axis=(1.0, 0.0, 0.0))
    assert (face.dim, face.unilateral) == (3, (True, False, False))


def test_flat_face_is_satisfied_with_tool_axis_into_the_surface() -> None:
    n = np.array([0.0, 0.6, 0.8])
    R = _rotation_taking(np.array([0.0, 0.0, 1.0]), -n)
    face = FlatFaceOnPlane((0.0, 0.0, 0.0), n)
    M = pin.SE3(R, np.array([1.0, 0.8, -0.6]))  # in the plane
    np.testing.assert_allclose(face.value(M), np.zeros(3), rtol=0, atol=1e-15)
    assert face.alignment.cosine(M) == pytest.approx(1.0)


@pytest.mark.parametrize("seed", range(3))
def test_flat_face_derivatives_match_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(seed)
    face = FlatFaceOnPlane(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
    assert_terms_match_fd(face, random_placement(rng), 0.0, random_twist(rng))
