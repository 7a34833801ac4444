"""check_derivatives: catches wrong derivatives and passes correct ones."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from motionforce.constraints import (
    Circle,
    ConstraintTerms,
    DerivativeCheck,
    DerivativeCheckError,
    FixedOrientation,
    FunctionConstraint,
    Moving,
    Oscillation,
    Plane,
    Rotation,
    Sphere,
    check_derivatives,
)
from motionforce.errors import ConstraintError, ConstraintOutputError


class PlaneWithWrongDrift(Plane):
    """A plane that claims a curvature it does not have."""

    def drift(self, placement: pin.SE3, t: float, twist: np.ndarray) -> np.ndarray:
        return np.array([0.5 * float(twist[:3] @ twist[:3])])

    def evaluate(self, placement: pin.SE3, t: float, twist: np.ndarray) -> ConstraintTerms:
        terms = super().evaluate(placement, t, twist)
        return dataclasses.replace(terms, drift=self.drift(placement, t, twist))


class PlaneWithInconsistentEvaluate(Plane):
    """Correct separate methods, but evaluate() forgets the sign of G."""

    def evaluate(self, placement: pin.SE3, t: float, twist: np.ndarray) -> ConstraintTerms:
        terms = super().evaluate(placement, t, twist)
        return dataclasses.replace(terms, G=-terms.G)


class MovingWithoutTimeDerivative(Moving):
    """A moving surface that forgets h_t (a common mistake)."""

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> np.ndarray:
        return np.zeros(self.dim)

    def evaluate(self, placement: pin.SE3, t: float, twist: np.ndarray) -> ConstraintTerms:
        terms = super().evaluate(placement, t, twist)
        return dataclasses.replace(terms, h_t=np.zeros(self.dim))


def _sine_floor(M: pin.SE3, t: float) -> float:
    return M.translation[2] - 0.05 * np.sin(3.0 * M.translation[0])


@pytest.mark.parametrize(
    "constraint",
    [
        Plane((0.0, 0.0, 0.1), (0.0, 1.0, 1.0)),
        Sphere((0.1, 0.2, 0.3), 0.3),
        Circle((0.1, 0.0), radius=0.5),
        Moving(Sphere((0.0, 0.0, 0.0), 0.4), Rotation((0, 0, 1), (0.1, 0, 0), 1.2)),
        FunctionConstraint(_sine_floor, 1),
    ],
    ids=["plane", "sphere", "circle", "moving-sphere", "function"],
)
def test_correct_constraints_pass(constraint) -> None:
    result = check_derivatives(constraint, t=0.4)
    assert result.ok, result.failures


def test_correct_constraint_passes_at_a_given_placement() -> None:
    # Random rotations can land near FixedOrientation's half-turn singularity; check it
    # where it is used, within 90 degrees of the target, with random twists.
    M = pin.SE3(pin.exp3(np.array([0.3, -0.5, 0.2])), np.zeros(3))
    result = check_derivatives(FixedOrientation(np.eye(3)), M)
    assert result.ok and result.samples == 8, result.failures


def test_passing_check_does_not_raise() -> None:
    check_derivatives(Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))).raise_if_failed()


def test_wrong_drift_is_caught() -> None:
    result = check_derivatives(PlaneWithWrongDrift((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))
    assert not result.ok


def test_wrong_drift_error_names_the_drift_and_the_size() -> None:
    result = check_derivatives(PlaneWithWrongDrift((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))
    with pytest.raises(
        DerivativeCheckError, match=r"drift is off by \d\.\d{3}e[+-]\d\d at entry 0"
    ):
        result.raise_if_failed()


def test_wrong_drift_leaves_jacobian_error_small() -> None:
    result = check_derivatives(PlaneWithWrongDrift((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))
    assert result.jacobian_error < 1e-9 and result.drift_error > 0.1


def test_wrong_user_jacobian_is_caught() -> None:
    wrong = FunctionConstraint(
        _sine_floor,
        1,
        jacobian=lambda M, t: [[0.15 * np.cos(3.0 * M.translation[0]), 0, 1, 0, 0, 0]],
    )
    with pytest.raises(DerivativeCheckError, match=r"G is off by .* at entry \(0, 0\)"):
        check_derivatives(wrong).raise_if_failed()


def test_missing_time_derivative_is_caught() -> None:
    c = MovingWithoutTimeDerivative(
        Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), Oscillation((0.0, 0.0, 1.0), 0.05, 2.0)
    )
    with pytest.raises(DerivativeCheckError, match="h_t is off by"):
        check_derivatives(c, t=0.1).raise_if_failed()


def test_inconsistent_evaluate_is_caught() -> None:
    c = PlaneWithInconsistentEvaluate((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(DerivativeCheckError, match=r"evaluate\(\) vs the separate methods is off"):
        check_derivatives(c).raise_if_failed()


def test_error_is_a_constraint_error() -> None:
    assert issubclass(DerivativeCheckError, ConstraintError)


def test_reports_tolerance_and_sample_count() -> None:
    result = check_derivatives(Sphere((0, 0, 0), 1.0), samples=3, rtol=1e-4, atol=1e-5)
    assert isinstance(result, DerivativeCheck)
    assert (result.samples, result.rtol, result.atol) == (3, 1e-4, 1e-5)


def test_same_seed_gives_same_result() -> None:
    c = Sphere((0.1, 0.0, 0.0), 0.5)
    assert check_derivatives(c, seed=3) == check_derivatives(c, seed=3)


def test_given_placement_and_twist_are_used_once() -> None:
    seen: list[tuple[float, ...]] = []

    def h(M: pin.SE3, t: float) -> float:
        seen.append(tuple(M.translation))
        return M.translation[0]

    M = pin.SE3(np.eye(3), np.array([0.25, 0.5, 0.75]))
    result = check_derivatives(FunctionConstraint(h, 1, stationary=True), M, twist=np.ones(6))
    assert result.samples == 1 and (0.25, 0.5, 0.75) in seen


def test_wrong_output_shape_of_a_method_is_reported() -> None:
    class BadShape(Plane):
        def jacobian(self, placement: pin.SE3, t: float = 0.0) -> np.ndarray:
            return np.zeros(6)[None, :3]

    with pytest.raises(
        ConstraintOutputError, match=r"BadShape.jacobian returned an array of shape \(1, 3\)"
    ):
        check_derivatives(BadShape((0, 0, 0), (0, 0, 1)))


def test_rejects_non_constraint() -> None:
    with pytest.raises(ConstraintError, match="check_derivatives needs a Constraint, got function"):
        check_derivatives(_sine_floor)  # type: ignore[arg-type]


def test_rejects_zero_tolerances() -> None:
    with pytest.raises(ConstraintError, match="rtol >= 0 and atol >= 0, not both zero"):
        check_derivatives(Plane((0, 0, 0), (0, 0, 1)), rtol=0.0, atol=0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"samples": 0}, r"samples must be an integer >= 1 \(random samples\), got 0.*samples=8"),
        ({"samples": 2.5}, r"samples must be an integer.*type float.*samples=8"),
        ({"placement": "here"}, r"placement must be a pinocchio\.SE3 or None.*'here'.*Identity"),
        ({"rtol": 0.0, "atol": 0.0}, r"not both zero; got rtol=0\.0, atol=0\.0\. Pass e\.g\."),
        ({"step": -1.0}, r"step must be > 0 .*got -1\.0\. Pass a small positive step"),
    ],
)
def test_check_derivatives_errors_name_the_value_and_the_fix(
    kwargs: dict[str, object], match: str
) -> None:
    with pytest.raises(ConstraintError, match=match):
        check_derivatives(Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), **kwargs)  # type: ignore[arg-type]


def test_a_failed_check_says_how_to_fix_the_derivative() -> None:
    report = check_derivatives(PlaneWithWrongDrift((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))
    with pytest.raises(DerivativeCheckError, match=r"(?s)drift.*Fix the analytic derivative"):
        report.raise_if_failed()
