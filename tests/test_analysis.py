"""motionforce.analysis against closed forms: logs built from analytic signals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from motionforce import Gains, SimulationLog
from motionforce.analysis import (
    ErrorStats,
    error_stats,
    force_error,
    force_error_series,
    lti_comparison,
    lti_deviation,
    lti_settling_time,
    lti_solutions,
    position_error,
    settling_time,
    tracking_error,
    window,
)
from motionforce.errors import AnalysisError, MotionForceError

DT = 1e-3


def make_log(
    t: np.ndarray,
    e: np.ndarray | None = None,
    *,
    e_dot: np.ndarray | None = None,
    wrench: np.ndarray | None = None,
    wrench_desired: np.ndarray | None = None,
    position: np.ndarray | None = None,
    dependent: np.ndarray | None = None,
    workspace: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz"),
) -> SimulationLog:
    """A SimulationLog with the given columns (zeros elsewhere)."""
    n = t.size
    k = len(workspace)
    e = np.zeros((n, 1)) if e is None else e.reshape(n, -1)
    ed = np.zeros_like(e) if e_dot is None else e_dot.reshape(n, -1)
    w = np.zeros((n, k)) if wrench is None else wrench
    wd = np.zeros((n, k)) if wrench_desired is None else wrench_desired
    return SimulationLog(
        t=t,
        q=np.zeros((n, 2)),
        v=np.zeros((n, 2)),
        tau=np.zeros((n, 2)),
        wrench=w,
        wrench_measured=w,
        wrench_desired=wd,
        e=e,
        e_dot=ed,
        integral=np.zeros_like(e),
        lam=np.zeros((n, 1)),
        h=np.zeros((n, 1)),
        hdot=np.zeros((n, 1)),
        motion_leak=np.zeros(n),
        position=np.zeros((n, 3)) if position is None else position,
        dependent=np.zeros((n, 1)) if dependent is None else dependent,
        saturated=np.zeros((n, 2), dtype=bool),
        workspace=workspace,
    )


def grid(t_final: float) -> np.ndarray:
    return DT * np.arange(round(t_final / DT) + 1)


# ---------------------------------------------------------------------- error statistics
def test_error_stats_of_exponential_samples_is_the_geometric_sum() -> None:
    # x_k = A r^k, k = 0..N-1: mean(x^2) = A^2 (1 - r^2N) / (N (1 - r^2)), max = A
    t = grid(2.0)
    amp, tau = 0.3, 0.25
    stats = error_stats(amp * np.exp(-t / tau))
    r2, n = math.exp(-2 * DT / tau), t.size
    assert stats.rms == pytest.approx(amp * math.sqrt((1 - r2**n) / (n * (1 - r2))), rel=1e-12)
    assert stats.max == pytest.approx(amp, rel=1e-15)
    assert stats.samples == n


def test_tracking_error_of_a_sine_over_whole_periods_is_amplitude_over_root_two() -> None:
    # N uniform samples per period (N > 2): sum sin^2 = N / 2 exactly
    t = DT * np.arange(4000)  # 4 periods of 1 s, half-open
    amp = 2e-3
    log = make_log(t, amp * np.sin(2 * math.pi * t))
    stats = tracking_error(log)
    assert stats.rms == pytest.approx(amp / math.sqrt(2), rel=1e-12)
    assert stats.max == pytest.approx(amp, rel=1e-12)


def test_tracking_error_is_the_row_norm_over_coordinates() -> None:
    # e = (a cos w t, a sin w t): |e| = a at every row
    t = grid(1.0)
    e = np.column_stack([0.5 * np.cos(3 * t), 0.5 * np.sin(3 * t)])
    stats = tracking_error(make_log(t, e))
    assert stats.rms == pytest.approx(0.5, rel=1e-14)
    assert stats.max == pytest.approx(0.5, rel=1e-14)


def test_the_window_starts_at_t_from_including_round_off() -> None:
    t = grid(1.0)
    t[500] = 0.5 - 1e-14  # a sample at t_from up to round-off belongs to the window
    log = make_log(t, np.where(t < 0.5 - 1e-9, 1.0, 0.25))
    stats = tracking_error(log, t_from=0.5)
    assert stats.samples == 501
    assert (stats.rms, stats.max) == (0.25, 0.25)


def test_an_empty_window_gives_nan_and_zero_samples() -> None:
    t = grid(1.0)
    stats = tracking_error(make_log(t, np.ones(t.size)), t_from=2.0)
    assert stats.samples == 0
    assert math.isnan(stats.rms) and math.isnan(stats.max)


def test_error_stats_is_a_frozen_record() -> None:
    stats = ErrorStats(rms=1.0, max=2.0, samples=3)
    with pytest.raises(AttributeError):
        stats.rms = 0.0  # type: ignore[misc]


# ---------------------------------------------------------------------- position, force
def test_position_error_against_a_reference_offset_by_a_rotating_vector() -> None:
    # p - p_D = d (cos t, sin t, 0): |p - p_D| = d
    t = grid(2.0)
    p = np.column_stack([np.sin(t), np.cos(2 * t), t])
    offset = 1e-4 * np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    stats = position_error(make_log(t, position=p), p - offset, t_from=1.0)
    assert stats.rms == pytest.approx(1e-4, rel=1e-9)
    assert stats.max == pytest.approx(1e-4, rel=1e-9)
    assert stats.samples == 1001


def test_force_error_splits_force_and_moment_parts() -> None:
    # desired - actual = (3, 4, 0 | 0, 0, 12 sin(pi t)) over t in [0, 2): force 5 N,
    # moment RMS 12 / sqrt(2), all sqrt(25 + 144 sin^2)
    t = DT * np.arange(2000)
    wd = np.zeros((t.size, 6))
    wd[:, 0], wd[:, 1] = 3.0, 4.0
    wd[:, 5] = 12.0 * np.sin(math.pi * t)
    log = make_log(t, wrench_desired=wd)
    assert force_error(log, part="force").rms == pytest.approx(5.0, rel=1e-14)
    moment = force_error(log, part="moment")
    assert moment.rms == pytest.approx(12.0 / math.sqrt(2), rel=1e-12)
    assert moment.max == pytest.approx(12.0, rel=1e-12)
    total = force_error(log)
    assert total.rms == pytest.approx(math.sqrt(25.0 + 72.0), rel=1e-12)
    assert total.max == pytest.approx(13.0, rel=1e-12)


def test_force_error_against_another_desired_wrench() -> None:
    # actual wrench (x, y) = 2 (cos t, sin t), desired = 2.5 (cos t, sin t): error 0.5 N
    t = grid(1.0)
    u = np.column_stack([np.cos(t), np.sin(t)])
    log = make_log(t, wrench=2.0 * u, workspace=("x", "y"))
    stats = force_error(log, desired=2.5 * u)
    assert stats.max == pytest.approx(0.5, rel=1e-13)
    assert force_error(log, part="moment").max == 0.0  # planar workspace: no moment rows
    np.testing.assert_allclose(force_error_series(log), 2.0, rtol=1e-14)


def test_bad_inputs_raise_the_package_error_with_the_fix() -> None:
    t = grid(1.0)
    log = make_log(t)
    with pytest.raises(AnalysisError, match="expected"):
        position_error(log, np.zeros((3, 3)))
    with pytest.raises(AnalysisError, match="'all', 'force' or 'moment'"):
        force_error(log, part="torque")  # type: ignore[arg-type]
    with pytest.raises(AnalysisError, match="t_from"):
        tracking_error(log, t_from=math.nan)
    with pytest.raises(AnalysisError, match="1-D"):
        error_stats(np.zeros((3, 2)))
    with pytest.raises(AnalysisError, match="mask"):
        error_stats(np.zeros(3), window(np.zeros(4)))
    assert issubclass(AnalysisError, MotionForceError)


# ---------------------------------------------------------------------- settling time
def test_settling_time_of_an_exponential_is_the_first_sample_past_the_closed_form() -> None:
    # A e^{-t/tau} <= tol  <=>  t >= tau ln(A / tol)
    t = grid(3.0)
    amp, tau, tol = 1.0, 0.2, 1e-4
    exact = tau * math.log(amp / tol)
    found = settling_time(t, amp * np.exp(-t / tau), tol)
    assert exact <= found < exact + DT + 1e-12


def test_settling_time_of_a_decaying_oscillation_waits_for_the_last_excursion() -> None:
    # e^{-t} cos(2 pi t) with tol = 0.1: the peak at t = 2 (e^-2 = 0.135) is the last one
    # above the band (at t = 2.5, e^-2.5 = 0.082), and cos vanishes at t = 2.25, so the
    # signal settles in (2, 2.25), before the envelope e^{-t} enters the band (ln 10 = 2.30)
    t = grid(5.0)
    signal = np.exp(-t) * np.cos(2 * math.pi * t)
    found = settling_time(t, signal, 0.1)
    assert 2.0 < found < 2.25 < math.log(10.0)
    i = round(found / DT)
    assert abs(signal[i - 1]) > 0.1 >= np.max(np.abs(signal[i:]))


def test_settling_time_inside_from_the_start_and_never() -> None:
    t = grid(1.0)
    assert settling_time(t, 1e-9 * np.ones(t.size), 1e-6) == 0.0
    assert settling_time(t, np.ones(t.size), 1e-6) == math.inf
    with pytest.raises(AnalysisError, match="tol"):
        settling_time(t, np.ones(t.size), -1.0)


# ---------------------------------------------------------------------- the LTI law
def triple_pole_error(p: float, e0: float, ed0: float, t: np.ndarray) -> tuple:
    """e(t) of e'' + 3p e' + 3p^2 e + p^3 int e = 0 (poles -p, -p, -p) with int e(0) = 0.

    E = int e = (e0 t + c2 t^2) e^{-pt} with c2 = (ed0 + 2 p e0) / 2 (E(0) = 0, E'(0) = e0,
    E''(0) = ed0), so e = E' = (e0 + (2 c2 - p e0) t - p c2 t^2) e^{-pt}.
    """
    c2 = 0.5 * (ed0 + 2 * p * e0)
    x = np.exp(-p * t)
    e = (e0 + (2 * c2 - p * e0) * t - p * c2 * t * t) * x
    ed = ((2 * c2 - p * e0) - 2 * p * c2 * t) * x - p * e
    return e, ed


def test_lti_solutions_match_the_triple_pole_closed_form() -> None:
    t = grid(3.0)
    p = 5.0
    e, ed = triple_pole_error(p, -0.1, 0.3, t)
    log = make_log(t, e, e_dot=ed)
    (sol,) = lti_solutions(log, Gains.from_poles([-p] * 3))
    np.testing.assert_allclose(sol.e, e, rtol=0, atol=1e-13)


def test_lti_deviation_recovers_a_known_perturbation() -> None:
    # e = e_LTI + d sin(t) with zero perturbation at t = 0 (same initial state up to e'(0)):
    # use d sin^2 so that both e(0) and e'(0) match the law's start
    t = grid(3.0)
    p, d = 5.0, 1e-6
    e, ed = triple_pole_error(p, -0.1, 0.0, t)
    bump = d * np.sin(t) ** 2
    log = make_log(t, e + bump, e_dot=ed)
    assert lti_deviation(log, Gains.from_poles([-p] * 3)) == pytest.approx(
        float(np.max(bump)), rel=1e-6
    )


def test_lti_comparison_stops_at_the_first_repartition() -> None:
    t = grid(2.0)
    p = 4.0
    e, ed = triple_pole_error(p, 0.05, 0.0, t)
    e_bad = e.copy()
    e_bad[1200:] += 1.0  # after the re-partition the coordinates change meaning
    dep = np.zeros((t.size, 1))
    dep[1200:] = 1
    comp = lti_comparison(make_log(t, e_bad, e_dot=ed, dependent=dep), Gains.from_poles([-p] * 3))
    assert comp.rows == 1200
    assert comp.window == pytest.approx(t[1199])
    assert comp.deviation < 1e-12


def test_lti_settling_time_of_a_triple_pole_from_the_closed_form() -> None:
    p, e0, tol = 20.0, 1e-3, 1e-7
    found = lti_settling_time(Gains.from_poles([-p] * 3), [e0], [0.0], tol, step=DT)
    t = DT * np.arange(5000)
    e, _ = triple_pole_error(p, e0, 0.0, t)
    last = int(np.nonzero(np.abs(e) > tol)[0][-1])
    assert found == pytest.approx(t[last + 1], abs=1e-12)


def test_lti_settling_time_is_zero_inside_the_band_at_rest() -> None:
    assert lti_settling_time(Gains.from_poles([-5.0] * 3), [1e-9], [0.0], 1e-7) == 0.0
