"""FunctionConstraint: user h(placement, t) with numerical G, h_t and drift.

The references here are analytic derivatives of the test surfaces (derived by hand), so
the stated accuracy of the numerical derivatives (1e-9 for G and h_t, 1e-7 for the drift,
relative to max(1, |exact|)) is checked directly.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from _fd import random_placement, random_twist

from motionforce.constraints import FunctionConstraint
from motionforce.errors import ConstraintError, ConstraintOutputError

G_TOL = 1e-9  # stated accuracy of G and h_t (rtol = atol: relative to max(1, |exact|))
DRIFT_TOL = 1e-7  # stated accuracy of the drift

# ---- an ellipsoid touched by a tool tip offset from the end-effector origin ------------
AXES = np.array([0.5, 0.4, 0.3])
D = np.diag(1.0 / AXES**2)
TIP = np.array([0.0, 0.05, 0.1])  # tool tip in the end-effector frame (m)


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def ellipsoid(M: pin.SE3, t: float) -> np.ndarray:
    x = M.translation + M.rotation @ TIP
    return np.array([np.sqrt(x @ D @ x) - 1.0])


def ellipsoid_terms(M: pin.SE3, nu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r = M.rotation @ TIP
    x = M.translation + r
    q = np.sqrt(x @ D @ x)
    grad = D @ x / q
    hess = D / q - np.outer(D @ x, D @ x) / q**3
    G = np.concatenate([grad, -grad @ _skew(r)])[None, :]
    w = nu[3:]
    xdot = nu[:3] + np.cross(w, r)
    xddot = np.cross(w, np.cross(w, r))  # at constant twist
    return G, np.array([xdot @ hess @ xdot + grad @ xddot])


# ---- a travelling sine-wave floor z = a sin(k x - w t) ----------------------------------
A, K, W = 0.05, 10.0, 2.0


def sine_floor(M: pin.SE3, t: float) -> np.ndarray:
    x, _, z = M.translation
    return np.array([z - A * np.sin(K * x - W * t)])


def sine_floor_terms(M: pin.SE3, t: float, nu: np.ndarray):
    phase = K * M.translation[0] - W * t
    G = np.array([[-A * K * np.cos(phase), 0.0, 1.0, 0.0, 0.0, 0.0]])
    h_t = np.array([A * W * np.cos(phase)])
    drift = np.array([A * (K * nu[0] - W) ** 2 * np.sin(phase)])
    return G, h_t, drift


def _ellipsoid_sample(seed: int) -> tuple[pin.SE3, np.ndarray]:
    rng = np.random.default_rng(seed)
    M = random_placement(rng)
    return M, random_twist(rng)


@pytest.mark.parametrize("seed", range(6))
def test_ellipsoid_jacobian_reaches_stated_accuracy(seed: int) -> None:
    M, nu = _ellipsoid_sample(seed)
    c = FunctionConstraint(ellipsoid, 1, stationary=True)
    G, _ = ellipsoid_terms(M, nu)
    np.testing.assert_allclose(c.jacobian(M), G, rtol=G_TOL, atol=G_TOL)


@pytest.mark.parametrize("seed", range(6))
def test_ellipsoid_drift_reaches_stated_accuracy(seed: int) -> None:
    M, nu = _ellipsoid_sample(seed)
    c = FunctionConstraint(ellipsoid, 1, stationary=True)
    _, drift = ellipsoid_terms(M, nu)
    np.testing.assert_allclose(c.drift(M, 0.0, nu), drift, rtol=DRIFT_TOL, atol=DRIFT_TOL)


def test_ellipsoid_drift_is_also_accurate_when_time_is_varied() -> None:
    # stationary=False differentiates along t too; h does not depend on t.
    M, nu = _ellipsoid_sample(42)
    _, drift = ellipsoid_terms(M, nu)
    terms = FunctionConstraint(ellipsoid, 1).evaluate(M, 0.3, nu)
    np.testing.assert_allclose(terms.drift, drift, rtol=DRIFT_TOL, atol=DRIFT_TOL)
    np.testing.assert_allclose(terms.h_t, [0.0], atol=G_TOL)


@pytest.mark.parametrize("seed", range(6))
def test_sine_floor_jacobian_reaches_stated_accuracy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    M, t, nu = random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng)
    G, _, _ = sine_floor_terms(M, t, nu)
    np.testing.assert_allclose(
        FunctionConstraint(sine_floor, 1).jacobian(M, t), G, rtol=G_TOL, atol=G_TOL
    )


@pytest.mark.parametrize("seed", range(6))
def test_sine_floor_time_derivative_reaches_stated_accuracy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    M, t, nu = random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng)
    _, h_t, _ = sine_floor_terms(M, t, nu)
    np.testing.assert_allclose(
        FunctionConstraint(sine_floor, 1).time_derivative(M, t), h_t, rtol=G_TOL, atol=G_TOL
    )


@pytest.mark.parametrize("seed", range(6))
def test_sine_floor_drift_reaches_stated_accuracy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    M, t, nu = random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng)
    _, _, drift = sine_floor_terms(M, t, nu)
    np.testing.assert_allclose(
        FunctionConstraint(sine_floor, 1).drift(M, t, nu), drift, rtol=DRIFT_TOL, atol=DRIFT_TOL
    )


def test_evaluate_matches_separate_methods() -> None:
    rng = np.random.default_rng(3)
    M, nu = random_placement(rng), random_twist(rng)
    c = FunctionConstraint(sine_floor, 1)
    terms = c.evaluate(M, 0.5, nu)
    np.testing.assert_allclose(terms.h, c.value(M, 0.5), rtol=0, atol=0)
    np.testing.assert_allclose(terms.G, c.jacobian(M, 0.5), rtol=0, atol=0)
    np.testing.assert_allclose(terms.h_t, c.time_derivative(M, 0.5), rtol=0, atol=0)
    np.testing.assert_allclose(terms.drift, c.drift(M, 0.5, nu), rtol=0, atol=1e-12)


def test_stationary_has_zero_time_derivative() -> None:
    c = FunctionConstraint(lambda M, t: M.translation[:2] * (1.0 + t), 2, stationary=True)
    np.testing.assert_array_equal(c.time_derivative(pin.SE3.Identity(), 1.0), np.zeros(2))


def test_user_derivatives_are_used() -> None:
    c = FunctionConstraint(
        sine_floor,
        1,
        jacobian=lambda M, t: np.full((1, 6), 7.0),
        time_derivative=lambda M, t: 8.0,
        drift=lambda M, t, nu: [9.0],
    )
    terms = c.evaluate(pin.SE3.Identity(), 0.0, np.zeros(6))
    assert (terms.G.tolist(), terms.h_t.tolist(), terms.drift.tolist()) == (
        [[7.0] * 6],
        [8.0],
        [9.0],
    )


def test_scalar_output_is_accepted_for_one_equation() -> None:
    c = FunctionConstraint(lambda M, t: M.translation[2] - 0.1, 1)
    M = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3]))
    np.testing.assert_allclose(c.value(M), [0.2], rtol=1e-15)


def test_flags_default_to_surface_rows() -> None:
    c = FunctionConstraint(lambda M, t: M.translation, 3)
    assert (c.dim, c.unilateral, c.is_stationary) == (3, (True, True, True), False)


def test_unilateral_accepts_one_bool_for_all_rows() -> None:
    assert (
        FunctionConstraint(lambda M, t: M.translation, 3, unilateral=False).unilateral
        == (False,) * 3
    )


def test_wrong_output_shape_names_function_and_shapes() -> None:
    def my_surface(M: pin.SE3, t: float) -> np.ndarray:
        return np.zeros(2)

    c = FunctionConstraint(my_surface, 1)
    with pytest.raises(
        ConstraintOutputError,
        match=r"h \(my_surface\) returned an array of shape \(2,\) .*expected shape \(1,\)",
    ):
        c.value(pin.SE3.Identity(), 0.0)


def test_nan_output_is_reported_with_its_location() -> None:
    c = FunctionConstraint(lambda M, t: [0.0, np.nan], 2, name="bumpy floor")
    with pytest.raises(
        ConstraintOutputError,
        match=r"h \(bumpy floor\) returned a non-finite value \(.*nan.* at index 1\) at transl",
    ):
        c.evaluate(pin.SE3.Identity(), 0.0, np.zeros(6))


def test_nan_reached_during_finite_differences_is_reported() -> None:
    # sqrt of a negative number just below z = 0: the value at z = 0 is fine, a FD sample is not.
    c = FunctionConstraint(lambda M, t: np.sqrt(M.translation[2]), 1, stationary=True)
    with np.errstate(invalid="ignore"), pytest.raises(ConstraintOutputError, match="non-finite"):
        c.jacobian(pin.SE3.Identity())


def test_wrong_user_jacobian_shape_is_reported() -> None:
    c = FunctionConstraint(sine_floor, 1, jacobian=lambda M, t: np.zeros((6, 1)))
    with pytest.raises(
        ConstraintOutputError,
        match=r"jacobian of sine_floor returned an array of shape \(6, 1\).*expected shape \(1, 6",
    ):
        c.jacobian(pin.SE3.Identity(), 0.0)


def test_non_finite_user_drift_is_reported() -> None:
    c = FunctionConstraint(sine_floor, 1, drift=lambda M, t, nu: [np.inf])
    with pytest.raises(
        ConstraintOutputError, match=r"drift of sine_floor returned a non-finite value"
    ):
        c.drift(pin.SE3.Identity(), 0.0, np.zeros(6))


@pytest.mark.parametrize("m", [0, -1, 1.5, True, "2"])
def test_m_must_be_a_positive_int(m) -> None:
    with pytest.raises(ConstraintError, match="m \\(number of equations\\) must be a positive int"):
        FunctionConstraint(sine_floor, m)


def test_time_derivative_with_stationary_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="time_derivative with stationary=True"):
        FunctionConstraint(sine_floor, 1, stationary=True, time_derivative=lambda M, t: 0.0)


def test_wrong_unilateral_length_is_rejected() -> None:
    with pytest.raises(ConstraintError, match=r"unilateral must be one bool or 2 bools"):
        FunctionConstraint(lambda M, t: M.translation[:2], 2, unilateral=(True,))


def test_non_callable_h_is_rejected() -> None:
    with pytest.raises(ConstraintError, match="FunctionConstraint h must be a callable, got float"):
        FunctionConstraint(0.5, 1)  # type: ignore[arg-type]


def test_non_positive_step_is_rejected() -> None:
    with pytest.raises(ConstraintError, match=r"FunctionConstraint step must be > 0.*got 0.0"):
        FunctionConstraint(sine_floor, 1, step=0.0)


def test_non_positive_drift_step_is_rejected() -> None:
    with pytest.raises(
        ConstraintError, match=r"FunctionConstraint drift_step must be > 0.*got -1.0"
    ):
        FunctionConstraint(sine_floor, 1, drift_step=-1.0)


def test_zero_twist_on_a_stationary_surface_has_zero_drift() -> None:
    c = FunctionConstraint(ellipsoid, 1, stationary=True)
    np.testing.assert_array_equal(c.drift(pin.SE3.Identity(), 0.0, np.zeros(6)), [0.0])


def test_function_constraint_errors_name_the_value_and_the_fix() -> None:
    def h(M: pin.SE3, t: float) -> np.ndarray:
        return np.array([M.translation[2]])

    with pytest.raises(ConstraintError, match=r"m .* positive int, got 0\. Pass the length"):
        FunctionConstraint(h, 0)
    with pytest.raises(ConstraintError, match=r"jacobian must be a callable, got str.*Pass a"):
        FunctionConstraint(h, 1, jacobian="G")  # type: ignore[arg-type]
    with pytest.raises(ConstraintError, match=r"unilateral must be .*got \[True, False\]\. Pass"):
        FunctionConstraint(h, 1, unilateral=[True, False])


def test_a_function_reusing_its_output_array_gets_correct_derivatives() -> None:
    # h writes into one buffer and returns it every time: each sample must be copied
    out = np.zeros(2)

    def h(M: pin.SE3, t: float) -> np.ndarray:
        x, _, z = M.translation
        out[0] = z - A * np.sin(K * x - W * t)
        out[1] = M.rotation[2, 2]
        return out

    rng = np.random.default_rng(12)
    M, t, nu = random_placement(rng), 0.4, random_twist(rng)
    G, h_t, drift = sine_floor_terms(M, t, nu)
    terms = FunctionConstraint(h, 2).evaluate(M, t, nu)
    np.testing.assert_allclose(terms.G[0:1], G, rtol=G_TOL, atol=G_TOL)
    np.testing.assert_allclose(terms.h_t[:1], h_t, rtol=G_TOL, atol=G_TOL)
    np.testing.assert_allclose(terms.drift[:1], drift, rtol=DRIFT_TOL, atol=DRIFT_TOL)


@pytest.mark.parametrize("seed", range(3))
def test_five_point_stencil_reaches_its_stated_accuracy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    M, t, nu = random_placement(rng), float(rng.uniform(0, 3)), random_twist(rng)
    G, h_t, _ = sine_floor_terms(M, t, nu)
    c = FunctionConstraint(sine_floor, 1, stencil=5)
    assert (c.stencil, c.step) == (5, 1e-4)
    np.testing.assert_allclose(c.jacobian(M, t), G, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(c.time_derivative(M, t), h_t, rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("stencil", [4, 7, True, "3"])
def test_stencil_must_be_three_or_five(stencil) -> None:
    with pytest.raises(ConstraintError, match=r"stencil must be 3 or 5 .*got"):
        FunctionConstraint(sine_floor, 1, stencil=stencil)
