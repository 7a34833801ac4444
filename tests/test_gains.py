"""Tests of :mod:`motionforce.gains` against independent references.

Expected values come from the characteristic polynomial of eqn 4.20,
``s^3 + K_D s^2 + K_P s + K_I``, expanded by hand or solved with ``numpy.roots``, and
from the Routh-Hurwitz criterion (checked here against the roots themselves).
"""

from __future__ import annotations

import numpy as np
import pytest

from motionforce.errors import GainError
from motionforce.gains import Gains

# Roots of a cubic with a (near-)repeated root are only accurate to ~eps^(1/3); the
# random poles below are well separated (gap >= 0.5), so np.roots is good to ~1e-12.
ROOT_RTOL = 1e-9


def _sorted_roots(coeffs: np.ndarray) -> np.ndarray:
    r = np.roots(coeffs)
    return r[np.lexsort((r.imag, r.real))]


def _sorted(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=complex)
    return p[np.lexsort((p.imag, p.real))]


def _random_poles(rng: np.random.Generator, complex_pair: bool) -> np.ndarray:
    """Three stable poles: three distinct reals, or one real and a conjugate pair."""
    if complex_pair:
        re, im, real = rng.uniform(-8, -1), rng.uniform(0.5, 6), rng.uniform(-10, -0.5)
        return np.array([re + 1j * im, re - 1j * im, real])
    base = -np.sort(rng.uniform(0.5, 3.0, 3).cumsum() + np.arange(3) * 0.5)
    return base.astype(complex)


# ---------------------------------------------------------------------- from_poles
def test_triple_pole_at_minus_five_gives_the_binomial_gains() -> None:
    # (s + 5)^3 = s^3 + 15 s^2 + 75 s + 125
    g = Gains.from_poles([-5, -5, -5])
    np.testing.assert_allclose([g.kd[0], g.kp[0], g.ki[0]], [15.0, 75.0, 125.0], rtol=1e-14)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("complex_pair", [False, True])
def test_closed_loop_roots_equal_the_requested_poles(seed: int, complex_pair: bool) -> None:
    poles = _random_poles(np.random.default_rng(seed), complex_pair)
    g = Gains.from_poles(poles)
    roots = _sorted_roots([1.0, g.kd[0], g.kp[0], g.ki[0]])
    np.testing.assert_allclose(roots, _sorted(poles), rtol=ROOT_RTOL, atol=1e-12)


def test_two_poles_give_pd_gains_with_zero_integral_gain() -> None:
    # (s + 2)(s + 7) = s^2 + 9 s + 14
    g = Gains.from_poles([-2, -7])
    np.testing.assert_allclose([g.kd[0], g.kp[0], g.ki[0]], [9.0, 14.0, 0.0], rtol=1e-14)


def test_complex_pd_poles_give_the_second_order_gains() -> None:
    # (s + 3 - 4j)(s + 3 + 4j) = s^2 + 6 s + 25
    g = Gains.from_poles([-3 + 4j, -3 - 4j])
    np.testing.assert_allclose([g.kd[0], g.kp[0], g.ki[0]], [6.0, 25.0, 0.0], rtol=1e-14)


def test_per_coordinate_poles_give_one_gain_triple_per_coordinate() -> None:
    rng = np.random.default_rng(11)
    rows = [_random_poles(rng, bool(i % 2)) for i in range(4)]
    g = Gains.from_poles(rows)
    assert g.kp.shape == g.kd.shape == g.ki.shape == (4,)
    for i, poles in enumerate(rows):
        roots = _sorted_roots([1.0, g.kd[i], g.kp[i], g.ki[i]])
        np.testing.assert_allclose(roots, _sorted(poles), rtol=ROOT_RTOL, atol=1e-12)


def test_force_gains_are_passed_through_from_poles() -> None:
    g = Gains.from_poles([-5, -5, -5], kf=0.7, kfi=2.0)
    np.testing.assert_allclose([g.kf[0], g.kfi[0]], [0.7, 2.0], rtol=0)


def test_poles_method_returns_the_placed_poles() -> None:
    poles = np.array([-1.0 + 2.0j, -1.0 - 2.0j, -4.0])
    got = Gains.from_poles(poles).poles()
    assert got.shape == (1, 3)
    np.testing.assert_allclose(_sorted(got[0]), _sorted(poles), rtol=ROOT_RTOL)


@pytest.mark.parametrize(
    "poles",
    [[-1.0, 2.0, -3.0], [0.0, -1.0, -2.0], [1j, -1j, -2.0], [0.5 + 1j, 0.5 - 1j]],
    ids=["positive-real", "zero", "imaginary-axis", "unstable-pair"],
)
def test_from_poles_rejects_poles_without_negative_real_part(poles: list[complex]) -> None:
    with pytest.raises(GainError, match="negative real part"):
        Gains.from_poles(poles)


def test_from_poles_rejects_unpaired_complex_poles() -> None:
    with pytest.raises(GainError, match="conjugate"):
        Gains.from_poles([-1 + 1j, -1 + 1j, -2])


@pytest.mark.parametrize("poles", [[-1.0], [-1.0, -2.0, -3.0, -4.0]], ids=["one", "four"])
def test_from_poles_rejects_a_wrong_number_of_poles(poles: list[float]) -> None:
    with pytest.raises(GainError, match="2 \\(PD\\) or 3 \\(PID\\)"):
        Gains.from_poles(poles)


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("kwargs", "name", "need"),
    [
        ({"kp": 0.0, "kd": 1.0}, "kp", "> 0"),
        ({"kp": -2.0, "kd": 1.0}, "kp", "> 0"),
        ({"kp": 1.0, "kd": 0.0}, "kd", "> 0"),
        ({"kp": 1.0, "kd": [1.0, -1.0]}, "kd", "> 0"),
        ({"kp": 1.0, "kd": 1.0, "ki": -0.1}, "ki", ">= 0"),
        ({"kp": 1.0, "kd": 1.0, "kf": -0.5}, "kf", ">= 0"),
        ({"kp": 1.0, "kd": 1.0, "kfi": -1.0}, "kfi", ">= 0"),
    ],
)
def test_non_positive_gains_raise_with_the_gain_named(
    kwargs: dict[str, object], name: str, need: str
) -> None:
    with pytest.raises(GainError, match=f"^{name} must be {need}"):
        Gains(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [np.nan, np.inf, "fast", [[1.0, 2.0]], []])
def test_non_finite_or_malformed_gains_raise(bad: object) -> None:
    with pytest.raises(GainError, match="kp must"):
        Gains(kp=bad, kd=1.0)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kp", "kd", "ki"),
    [(2.0, 3.0, 6.0), (2.0, 3.0, 7.5), (1.0, 0.5, 10.0)],
    ids=["marginal", "unstable", "very-unstable"],
)
def test_routh_hurwitz_unstable_gains_raise(kp: float, kd: float, ki: float) -> None:
    # independent check that these gains are indeed not asymptotically stable
    assert np.max(np.roots([1.0, kd, kp, ki]).real) >= -1e-9
    with pytest.raises(GainError, match="Routh-Hurwitz"):
        Gains(kp=kp, kd=kd, ki=ki)


def test_gains_just_inside_the_routh_hurwitz_bound_are_accepted_and_stable() -> None:
    kp, kd, ki = 2.0, 3.0, 5.99
    g = Gains(kp=kp, kd=kd, ki=ki)
    assert np.max(np.roots([1.0, g.kd[0], g.kp[0], g.ki[0]]).real) < 0.0


def test_routh_hurwitz_is_checked_per_coordinate() -> None:
    with pytest.raises(GainError, match="coordinate 1"):
        Gains(kp=[2.0, 2.0], kd=[3.0, 3.0], ki=[1.0, 6.5])


def test_incompatible_gain_lengths_raise() -> None:
    with pytest.raises(GainError, match="incompatible lengths"):
        Gains(kp=[1.0, 2.0], kd=[1.0, 2.0, 3.0])


def test_gain_arrays_are_read_only() -> None:
    g = Gains(kp=4.0, kd=4.0)
    with pytest.raises(ValueError):
        g.kp[0] = -1.0


@pytest.mark.parametrize(
    ("gains", "match"),
    [
        (Gains(kp=[1.0, 2.0, 3.0], kd=1.0), "kp has 3 entries but the controller has l = 5"),
        (Gains(kp=1.0, kd=[1.0, 2.0]), "kd has 2 entries but the controller has l = 5"),
        (Gains(kp=1.0, kd=1.0, kf=[0.1, 0.2]), "kf has 2 entries but the workspace has k = 6"),
    ],
    ids=["kp", "kd", "kf"],
)
def test_check_size_rejects_gains_of_the_wrong_size(gains: Gains, match: str) -> None:
    with pytest.raises(GainError, match=match):
        gains.check_size(5, 6)


def test_check_size_accepts_scalars_and_matching_vectors() -> None:
    Gains(kp=1.0, kd=np.ones(5), kf=np.ones(6)).check_size(5, 6)


# ---------------------------------------------------------------------- issue 13: force preset
def test_robust_preset_has_the_documented_force_gains() -> None:
    from motionforce.gains import ROBUST_FORCE

    g = Gains.from_poles([-20, -20, -20], force="robust")
    assert (g.kf[0], g.kfi[0], g.kfi_limit) == (
        ROBUST_FORCE["kf"],
        ROBUST_FORCE["kfi"],
        ROBUST_FORCE["kfi_limit"],
    )
    # the motion gains are the poles' (s + 20)^3 = s^3 + 60 s^2 + 1200 s + 8000
    np.testing.assert_allclose([g.kd[0], g.kp[0], g.ki[0]], [60.0, 1200.0, 8000.0], rtol=1e-12)


def test_robust_preset_values_can_be_overridden() -> None:
    g = Gains.from_poles([-20, -20, -20], kf=0.1, force="robust")
    assert g.kf[0] == 0.1 and g.kfi[0] > 0


def test_robust_preset_is_stable_in_the_stiff_sampled_limit() -> None:
    from motionforce.force_loop import sampled_force_loop

    g = Gains.from_poles([-20, -20, -20], force="robust")
    assert sampled_force_loop(1e-3, float(g.kf[0]), kfi=float(g.kfi[0])).stable


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [({"force": "stiff"}, "'stiff'"), ({"kfi_limit": 0.0}, "kfi_limit"),
     ({"kfi_limit": -1.0}, "kfi_limit")],
)  # fmt: skip
def test_bad_force_preset_or_clamp_raises(kwargs: dict, word: str) -> None:
    with pytest.raises(GainError, match=word):
        Gains.from_poles([-5, -5, -5], **kwargs)


def test_default_clamp_is_infinite() -> None:
    assert Gains(1.0, 2.0, kfi=3.0).kfi_limit == float("inf")
