"""motionforce.force_loop: the sampled force loop on a compliant contact, against an
independent simulation of the 1-DOF sampled system and scipy's ZOH discretisation."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.signal import cont2discrete

from motionforce import ConstraintForce, FixedJoint, Gains, MotionForceController, Robot
from motionforce.constraints import Plane
from motionforce.errors import GainError, SampledForceLoopWarning
from motionforce.force_loop import largest_stable_kf, sampled_force_loop

T = 1e-3


def _damping(k: float, m: float, zeta: float) -> float:
    return 2.0 * zeta * math.sqrt(k * m)


def _simulate(
    kf: float, k: float, c: float, m: float, periods: int, kfi: float = 0.0, alpha: float = 1.0
) -> np.ndarray:
    """The 1-DOF loop of the module docstring, integrated by classical RK4 (200 steps per
    period) with the force held over each period: the force error at each sample."""
    f_d, sub = 10.0, 200
    h = T / sub
    x, v = 0.5 * f_d / k, 0.0  # start at half the force: a 5 N step
    y, W = None, 0.0
    out = np.zeros(periods)

    def acc(x: float, v: float, u: float) -> float:
        return (u - k * x - c * v) / m

    for i in range(periods):
        F = k * x + c * v
        out[i] = f_d - F
        y_prev = F if y is None else y
        y = y_prev + alpha * (F - y_prev)
        if i > 0:
            W = W + T * (f_d - y_prev)
        u = (1.0 + kf) * f_d - kf * y + kfi * W
        for _ in range(sub):
            a1 = acc(x, v, u)
            a2 = acc(x + 0.5 * h * v, v + 0.5 * h * a1, u)
            a3 = acc(x + 0.5 * h * (v + 0.5 * h * a1), v + 0.5 * h * a2, u)
            a4 = acc(x + h * (v + 0.5 * h * a2), v + h * a3, u)
            x, v = (
                x + h * v + h * h / 6.0 * (a1 + a2 + a3),
                v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4),
            )
    return out


def test_stiff_limit_pole_is_minus_kf() -> None:
    rec = sampled_force_loop(T, 0.6)
    np.testing.assert_allclose(rec.poles, [-0.6], rtol=0, atol=1e-15)
    assert rec.max_stable_kf == pytest.approx(1.0, rel=1e-5)
    # a very stiff damped contact (k T^2 / m = 1e6) tends to the same pole
    m = 2.0
    k = 1e6 * m / T**2
    stiff = sampled_force_loop(T, 0.6, stiffness=k, damping=_damping(k, m, 0.7), effective_mass=m)
    assert stiff.stiffness_number == pytest.approx(1e6)
    np.testing.assert_allclose(stiff.spectral_radius, 0.6, rtol=0, atol=1e-3)


def test_stiff_limit_with_the_filter_is_the_filters_pole() -> None:
    rec = sampled_force_loop(T, 1.5, alpha=0.6)
    assert np.min(np.abs(rec.poles - (1.0 - 0.6 * 2.5))) < 1e-12


@pytest.mark.parametrize(
    ("kf", "k", "zeta", "kfi"),
    [(0.5, 1e5, 0.5, 0.0), (3.0, 1e5, 0.5, 0.0), (1.2, 1e6, 0.3, 40.0), (10.0, 1e4, 0.5, 0.0)],
)
def test_growth_rate_of_the_simulated_loop_is_the_spectral_radius(
    kf: float, k: float, zeta: float, kfi: float
) -> None:
    m = 2.5
    c = _damping(k, m, zeta)
    rec = sampled_force_loop(T, kf, stiffness=k, damping=c, effective_mass=m, kfi=kfi)
    # long enough for the dominant pole to dominate, short of round-off (rho^n >= 1e-9)
    r = rec.spectral_radius
    n = 160 if r >= 1.0 else min(160, int(math.log(1e-9) / math.log(r)))
    err = _simulate(kf, k, c, m, n, kfi=kfi)
    # the envelope over the last quarter against the quarter before: rho^(n / 4)
    w = n // 4
    a, b = np.max(np.abs(err[-2 * w : -w])), np.max(np.abs(err[-w:]))
    rate = (b / a) ** (1.0 / w)
    np.testing.assert_allclose(rate, rec.spectral_radius, rtol=2e-2)
    assert rec.stable == (rec.spectral_radius < 1.0)


def _zoh_scipy(k: float, c: float, m: float) -> tuple[np.ndarray, np.ndarray]:
    """scipy's ZOH discretisation (an implementation independent of the package's)."""
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    B = np.array([[0.0], [1.0 / m]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    return Ad, Bd


def _rho(kf: float, Ad: np.ndarray, Bd: np.ndarray, k: float, c: float) -> float:
    """Spectral radius of the unfiltered loop ``x+ = (Ad - K_F Bd C) x``, ``C = [k, c]``."""
    C = np.array([[k, c]])
    return float(np.max(np.abs(np.linalg.eigvals(Ad - kf * Bd @ C))))


@pytest.mark.parametrize("k", [1e4, 1e5, 1e6, 1e7])
def test_largest_stable_kf_matches_a_brute_force_scan(k: float) -> None:
    m = 3.0
    c = _damping(k, m, 0.5)
    best = largest_stable_kf(T, stiffness=k, damping=c, effective_mass=m)
    # a scan of +-10% around it in 0.1% steps: stable below, unstable from one step above
    grid = np.linspace(0.9 * best, 1.1 * best, 201)
    Ad, Bd = _zoh_scipy(k, c, m)
    rho = np.array([_rho(g, Ad, Bd, k, c) for g in grid])
    assert rho[0] < 1.0 and rho[-1] >= 1.0
    first_unstable = grid[np.argmax(rho >= 1.0)]
    step = grid[1] - grid[0]
    assert abs(first_unstable - best) <= 1.01 * step


def test_a_softer_contact_allows_kf_above_one() -> None:
    m = 3.0
    soft = largest_stable_kf(T, stiffness=1e5, damping=_damping(1e5, m, 0.5), effective_mass=m)
    assert soft > 2.0  # the issue: K_F = 1.5 runs stable on a softer contact
    assert largest_stable_kf(T) == pytest.approx(1.0, rel=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"period": 0.0}, "period"),
        ({"period": T, "kf": -1.0}, "kf"),
        ({"period": T, "stiffness": -5.0, "effective_mass": 1.0}, "stiffness"),
        ({"period": T, "stiffness": 1e5}, "effective_mass"),
        ({"period": T, "stiffness": 1e5, "effective_mass": 0.0}, "effective_mass"),
        ({"period": T, "damping": -1.0}, "damping"),
        ({"period": T, "alpha": 1.5}, "alpha"),
    ],
)
def test_bad_inputs_raise_gain_error_naming_the_value(kwargs: dict, word: str) -> None:
    args = {"kf": 0.5, **kwargs}
    with pytest.raises(GainError, match=word):
        sampled_force_loop(args.pop("period"), args.pop("kf"), **args)


# ---------------------------------------------------------------- the controller's check
@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_example("ur5", "tool0")


def _ur5_plane(ur5: Robot, kf: float) -> tuple[MotionForceController, np.ndarray]:
    q = np.array([0.1, -1.4, 1.5, -1.7, -1.57, 0.2])
    p = np.asarray(ur5.state_at(q).position, dtype=float)
    ctrl = MotionForceController(
        ur5, Plane(p, (0.0, 0.0, 1.0)), FixedJoint(q), ConstraintForce(10.0), Gains(1.0, 2.0, kf=kf)
    )
    return ctrl, q


def test_effective_mass_is_the_inverse_normal_operational_inertia(ur5: Robot) -> None:
    ctrl, q = _ur5_plane(ur5, 0.5)
    rec = ctrl.check_sampled_stability(T, stiffness=1e5, damping=100.0, q=q)
    model, data = ur5.model, ur5.model.createData()
    Minv = pin.computeMinverse(model, data, q)
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    J = pin.computeFrameJacobian(model, data, q, ur5.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
    n = np.array([0.0, 0.0, 1.0])
    expected = 1.0 / float(n @ J[:3] @ Minv @ J[:3].T @ n)
    assert rec.effective_mass == pytest.approx(expected, rel=1e-10)


def test_warning_only_where_the_loop_is_predicted_unstable(ur5: Robot) -> None:
    ctrl, q = _ur5_plane(ur5, 1.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SampledForceLoopWarning)
        soft = ctrl.check_sampled_stability(T, stiffness=1e5, damping=300.0, q=q)
    assert soft.stable
    with pytest.warns(SampledForceLoopWarning, match="largest stable K_F"):
        rigid = ctrl.check_sampled_stability(T)
    assert not rigid.stable
