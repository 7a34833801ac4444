"""Tests of :mod:`motionforce.lti` (eqn 4.20) against closed forms and SciPy.

* Triple pole ``s = -p``: ``E(t) = (c0 + c1 t + c2 t^2) exp(-p t)`` with ``E = int e``,
  the constants fixed by ``E(0) = z0``, ``E'(0) = e0``, ``E''(0) = ed0``.
* Distinct poles: ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12) on the same ODE.
* The matrix exponential: ``scipy.linalg.expm``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from motionforce.errors import GainError
from motionforce.lti import expm, lti_error_solution

P = 5.0  # triple pole at -5: kd = 15, kp = 75, ki = 125
KD, KP, KI = 3 * P, 3 * P**2, P**3


def _triple_pole(e0: float, ed0: float, z0: float, t: np.ndarray) -> dict[str, np.ndarray]:
    """``E, E', E''`` of ``(s + P)^3 E = 0`` from ``E(0) = z0, E'(0) = e0, E''(0) = ed0``."""
    c0 = z0
    c1 = e0 + P * c0
    c2 = 0.5 * (ed0 + 2 * P * c1 - P**2 * c0)
    x = np.exp(-P * t)
    E = (c0 + c1 * t + c2 * t**2) * x
    dE = (c1 + 2 * c2 * t) * x - P * E
    ddE = 2 * c2 * x - 2 * P * (c1 + 2 * c2 * t) * x + P**2 * E
    return {"integral": E, "e": dE, "e_dot": ddE}


@pytest.mark.parametrize("field", ["e", "e_dot", "integral"])
def test_triple_pole_matches_the_closed_form_on_a_uniform_grid(field: str) -> None:
    t = np.linspace(0.0, 3.0, 3001)
    sol = lti_error_solution(KP, KD, KI, -0.1, 0.4, t)
    ref = _triple_pole(-0.1, 0.4, 0.0, t)[field]
    np.testing.assert_allclose(getattr(sol, field), ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize("field", ["e", "e_dot", "integral"])
def test_triple_pole_matches_the_closed_form_on_a_random_grid(field: str) -> None:
    t = np.sort(np.random.default_rng(3).uniform(0.0, 4.0, 200))
    sol = lti_error_solution(KP, KD, KI, 0.3, -1.2, t, z0=0.05)
    ref = _triple_pole(0.3, -1.2, 0.05, t)[field]
    np.testing.assert_allclose(getattr(sol, field), ref, rtol=0, atol=1e-13)


def test_initial_values_are_returned_at_time_zero() -> None:
    sol = lti_error_solution(KP, KD, KI, 0.2, -0.7, np.array([0.0]), z0=0.01)
    np.testing.assert_allclose([sol.e[0], sol.e_dot[0], sol.integral[0]], [0.2, -0.7, 0.01])


def _ivp(kp: float, kd: float, ki: float, x0: np.ndarray, t: np.ndarray) -> np.ndarray:
    def f(_t: float, x: np.ndarray) -> np.ndarray:
        z, e, ed = x
        return np.array([e, ed, -ki * z - kp * e - kd * ed])

    out = scipy.integrate.solve_ivp(
        f, (0.0, float(t[-1])), x0, method="DOP853", t_eval=t, rtol=1e-12, atol=1e-14
    )
    assert out.success
    return np.asarray(out.y)


@pytest.mark.parametrize(
    "poles",
    [(-2.0, -5.0, -9.0), (-1.5 + 4.0j, -1.5 - 4.0j, -6.0), (-0.7, -3.0 + 1.0j, -3.0 - 1.0j)],
    ids=["real", "underdamped", "slow-real"],
)
def test_distinct_poles_match_scipy_solve_ivp(poles: tuple[complex, ...]) -> None:
    c = np.poly(poles).real
    kd, kp, ki = c[1], c[2], c[3]
    t = np.linspace(0.0, 5.0, 501)
    sol = lti_error_solution(kp, kd, ki, 0.25, -0.8, t, z0=-0.02)
    ref = _ivp(kp, kd, ki, np.array([-0.02, 0.25, -0.8]), t)
    got = np.vstack([sol.integral, sol.e, sol.e_dot])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)


def test_pd_law_without_integral_matches_the_damped_oscillator() -> None:
    # e'' + 2 z w e' + w^2 e = 0, z = 0.3, w = 4: e = exp(-a t)(A cos(b t) + B sin(b t))
    w, z = 4.0, 0.3
    a, b = z * w, w * np.sqrt(1 - z * z)
    e0, ed0 = 0.1, 0.5
    t = np.linspace(0.0, 4.0, 401)
    sol = lti_error_solution(w * w, 2 * z * w, 0.0, e0, ed0, t)
    ref = np.exp(-a * t) * (e0 * np.cos(b * t) + (ed0 + a * e0) / b * np.sin(b * t))
    np.testing.assert_allclose(sol.e, ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize(
    ("kp", "kd", "ki"),
    [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, -1.0), (-1.0, 2.0, 0.5)],
)
def test_invalid_gains_raise(kp: float, kd: float, ki: float) -> None:
    with pytest.raises(GainError, match="need kp > 0, kd > 0, ki >= 0"):
        lti_error_solution(kp, kd, ki, 0.1, 0.0, np.linspace(0, 1, 3))


# ---------------------------------------------------------------------- expm
# Relative accuracy (to the largest entry) measured against scipy: <= 3e-13 for the norms
# below. It degrades with the norm (1e-12 at |A| ~ 100, 1e-10 for the companion matrix
# at t = 10 s), because the scaling makes |A| / 2^s <= 0.25 and every squaring adds
# round-off; lti_error_solution only needs short steps or moderate t.
@pytest.mark.parametrize("scale", [0.01, 0.3, 1.0, 5.0, 20.0])
@pytest.mark.parametrize("n", [2, 3, 4])
def test_expm_matches_scipy_for_random_matrices(scale: float, n: int) -> None:
    A = scale * np.random.default_rng(n * 100 + int(scale * 10)).standard_normal((n, n))
    ref = scipy.linalg.expm(A)
    np.testing.assert_allclose(expm(A), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("t", [0.001, 0.1, 1.0])
def test_expm_matches_scipy_for_companion_matrices(t: float) -> None:
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-KI, -KP, -KD]]) * t
    ref = scipy.linalg.expm(C)
    np.testing.assert_allclose(expm(C), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_expm_of_zero_is_identity() -> None:
    np.testing.assert_allclose(expm(np.zeros((3, 3))), np.eye(3), rtol=0, atol=0)


def test_expm_of_a_rotation_generator_is_the_rotation() -> None:
    th = 2.5
    R = expm(np.array([[0.0, -th], [th, 0.0]]))
    np.testing.assert_allclose(
        R, [[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]], rtol=0, atol=1e-14
    )
