"""Stack: rows of several constraints concatenated."""

from __future__ import annotations

import numpy as np
import pytest
from _fd import assert_terms_match_fd, random_placement, random_twist

from motionforce.constraints import (
    AxisAlignment,
    Circle,
    Moving,
    Oscillation,
    Plane,
    Sphere,
    Stack,
)
from motionforce.errors import ConstraintError


def _parts() -> tuple[Plane, AxisAlignment, Sphere]:
    return (
        Plane((0.0, 0.0, 0.1), (0.0, 0.0, 1.0)),
        AxisAlignment((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)),
        Sphere((1.0, 2.0, 3.0), 0.5),
    )


def test_dim_is_sum_of_parts() -> None:
    assert Stack(*_parts()).dim == 4


def test_unilateral_flags_are_concatenated() -> None:
    assert Stack(*_parts()).unilateral == (True, False, False, True)


def test_terms_are_the_parts_terms_concatenated() -> None:
    rng = np.random.default_rng(0)
    M, nu = random_placement(rng), random_twist(rng)
    parts = _parts()
    terms = Stack(*parts).evaluate(M, 0.3, nu)
    each = [p.evaluate(M, 0.3, nu) for p in parts]
    np.testing.assert_array_equal(terms.h, np.concatenate([k.h for k in each]))
    np.testing.assert_array_equal(terms.G, np.vstack([k.G for k in each]))
    np.testing.assert_array_equal(terms.h_t, np.concatenate([k.h_t for k in each]))
    np.testing.assert_array_equal(terms.drift, np.concatenate([k.drift for k in each]))


def test_separate_methods_are_the_parts_concatenated() -> None:
    rng = np.random.default_rng(1)
    M, nu = random_placement(rng), random_twist(rng)
    parts = _parts()
    stack = Stack(*parts)
    np.testing.assert_array_equal(
        stack.value(M, 0.2), np.concatenate([p.value(M, 0.2) for p in parts])
    )
    np.testing.assert_array_equal(
        stack.jacobian(M, 0.2), np.vstack([p.jacobian(M, 0.2) for p in parts])
    )
    np.testing.assert_array_equal(
        stack.drift(M, 0.2, nu), np.concatenate([p.drift(M, 0.2, nu) for p in parts])
    )


def test_stationary_when_all_parts_are() -> None:
    assert Stack(*_parts()).is_stationary


def test_not_stationary_with_a_moving_part() -> None:
    moving = Moving(Circle(radius=0.5), Oscillation((1.0, 0.0, 0.0), 0.1, 2.0))
    assert not Stack(Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), moving).is_stationary


def test_derivatives_with_a_moving_part_match_finite_differences() -> None:
    rng = np.random.default_rng(2)
    moving = Moving(Sphere((0.0, 0.0, 0.0), 0.5), Oscillation((0.0, 1.0, 0.0), 0.05, 3.0))
    stack = Stack(AxisAlignment((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), moving)
    assert_terms_match_fd(stack, random_placement(rng), 0.7, random_twist(rng))


def test_empty_stack_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="Stack needs at least one constraint, got none"):
        Stack()


def test_non_constraint_argument_is_rejected() -> None:
    with pytest.raises(
        ConstraintError,
        match=r"Stack argument 0 must be a Constraint, got list.*Stack\(\*constraints\)",
    ):
        Stack(list(_parts()))  # type: ignore[arg-type]
