"""Tests of :mod:`motionforce.filters` against recurrences and closed forms written here.

The sampled force loop (docs/method.md Remark 4.3) is re-derived in the test as a scalar
recurrence: with the wrench measured one period late, ``w_k = (1 + K_F) w_D - K_F y_k``
where ``y_k`` is the (filtered) measurement of ``w_{k-1}``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionforce.errors import GainError
from motionforce.filters import LowPassWrenchFilter, sampled_force_loop_pole


def test_filter_matches_the_first_order_recurrence() -> None:
    rng = np.random.default_rng(5)
    alpha = 0.37
    xs = rng.standard_normal((50, 3))
    f = LowPassWrenchFilter(alpha)
    y = xs[0].copy()  # initialised with the first sample
    for k, x in enumerate(xs):
        if k > 0:
            y = y + alpha * (x - y)
        np.testing.assert_allclose(f.update(x), y, rtol=1e-14, atol=1e-15)


def test_filter_with_alpha_one_passes_samples_through() -> None:
    xs = np.random.default_rng(6).standard_normal((10, 2))
    f = LowPassWrenchFilter(1.0)
    np.testing.assert_allclose([f.update(x) for x in xs], xs, rtol=0, atol=1e-15)


def test_reset_makes_the_next_sample_the_initial_value() -> None:
    f = LowPassWrenchFilter(0.2)
    f.update(np.array([1.0, 2.0]))
    f.update(np.array([3.0, 4.0]))
    f.reset()
    np.testing.assert_allclose(f.update(np.array([-5.0, 7.0])), [-5.0, 7.0], rtol=0, atol=0)


def test_returned_value_does_not_alias_the_filter_state() -> None:
    f = LowPassWrenchFilter(0.5)
    y = f.update(np.array([1.0]))
    y[0] = 100.0
    np.testing.assert_allclose(f.update(np.array([1.0])), [1.0], rtol=0, atol=0)


@pytest.mark.parametrize(("fc", "T"), [(10.0, 1e-3), (50.0, 1e-3), (2.0, 4e-3)])
def test_from_cutoff_uses_the_exact_discretisation_formula(fc: float, T: float) -> None:
    f = LowPassWrenchFilter.from_cutoff(fc, T)
    np.testing.assert_allclose(f.alpha, 1.0 - math.exp(-2.0 * math.pi * fc * T), rtol=1e-15)


def test_from_cutoff_step_response_samples_the_continuous_low_pass() -> None:
    # a first-order low-pass 1 / (tau s + 1), tau = 1 / (2 pi fc), step response 1 - e^{-t/tau}
    fc, T = 8.0, 1e-3
    f = LowPassWrenchFilter.from_cutoff(fc, T)
    f.update(np.zeros(1))
    y = np.array([f.update(np.ones(1))[0] for _ in range(200)])
    t = T * np.arange(1, 201)
    np.testing.assert_allclose(y, 1.0 - np.exp(-2.0 * math.pi * fc * t), rtol=0, atol=1e-13)


@pytest.mark.parametrize(("fc", "T"), [(0.0, 1e-3), (-1.0, 1e-3), (10.0, 0.0), (np.inf, 1e-3)])
def test_from_cutoff_rejects_non_positive_or_infinite_arguments(fc: float, T: float) -> None:
    with pytest.raises(GainError, match=r"must be (positive|a finite number)"):
        LowPassWrenchFilter.from_cutoff(fc, T)


@pytest.mark.parametrize("alpha", [0.0, -0.2, 1.5, np.nan, "0.5"])
def test_filter_rejects_alpha_outside_zero_one(alpha: object) -> None:
    with pytest.raises(GainError, match=r"alpha must be a (number in \(0, 1\]|finite|real)"):
        LowPassWrenchFilter(alpha)  # type: ignore[arg-type]


@pytest.mark.parametrize("kf", [0.0, 0.5, 1.0, 1.5, 4.0])
def test_deadbeat_alpha_is_one_over_one_plus_kf(kf: float) -> None:
    np.testing.assert_allclose(LowPassWrenchFilter.deadbeat(kf).alpha, 1.0 / (1.0 + kf))


# ---------------------------------------------------------------------- sampled loop
def _loop_ratio(kf: float, alpha: float, n: int = 6) -> np.ndarray:
    """Per-period ratio of the force error of the scalar sampled loop written here."""
    w_d = 10.0
    w = 4.0  # last period's wrench: an initial error of 6 N
    y = w  # filter initialised with the first sample
    errs = []
    for k in range(n):
        x = w  # measured: the previous period's wrench
        y = x if k == 0 else y + alpha * (x - y)
        w = (1.0 + kf) * w_d - kf * y
        errs.append(w_d - w)
    e = np.array(errs)
    return e[1:] / e[:-1]


@pytest.mark.parametrize("kf", [0.2, 0.5, 0.99, 1.0, 1.5, 3.0])
def test_pole_without_filter_is_minus_kf(kf: float) -> None:
    np.testing.assert_allclose(sampled_force_loop_pole(kf), -kf, rtol=0, atol=1e-15)
    np.testing.assert_allclose(_loop_ratio(kf, 1.0), -kf, rtol=1e-9)


@pytest.mark.parametrize(("kf", "alpha"), [(1.5, 0.6), (1.5, 0.3), (3.0, 0.45), (0.5, 0.9)])
def test_pole_with_filter_matches_the_filtered_loop(kf: float, alpha: float) -> None:
    pole = sampled_force_loop_pole(kf, alpha)
    np.testing.assert_allclose(pole, 1.0 - alpha * (1.0 + kf), rtol=0, atol=1e-15)
    np.testing.assert_allclose(_loop_ratio(kf, alpha), pole, rtol=1e-9)


@pytest.mark.parametrize("kf", [0.5, 1.5, 3.0])
def test_deadbeat_filter_cancels_the_pole(kf: float) -> None:
    alpha = LowPassWrenchFilter.deadbeat(kf).alpha
    assert abs(sampled_force_loop_pole(kf, alpha)) < 1e-15


@pytest.mark.parametrize("kf", [1.0, 1.5, 3.0])
def test_stability_bound_on_alpha_is_two_over_one_plus_kf(kf: float) -> None:
    bound = 2.0 / (1.0 + kf)
    assert abs(sampled_force_loop_pole(kf, 0.999 * bound)) < 1.0
    if bound * 1.001 <= 1.0:
        assert abs(sampled_force_loop_pole(kf, 1.001 * bound)) > 1.0


@pytest.mark.parametrize(("kf", "alpha"), [(-0.1, 1.0), (1.0, 0.0), (1.0, 1.2)])
def test_pole_rejects_invalid_arguments(kf: float, alpha: float) -> None:
    with pytest.raises(GainError):
        sampled_force_loop_pole(kf, alpha)
