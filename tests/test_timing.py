"""Time scalings s(t): rest-to-rest boundary values, derivatives, trapezoid cruise speed.

Finite-difference budget (``s`` of order 1, ``eps = 2.2e-16``): central differences with
step ``H = 1e-5`` s have truncation ``H^2 |s'''| / 6`` and round-off ``~eps / H``. For the
quintic with ``T = 2`` s, ``|s'''| <= 60 / T^3 = 7.5`` and ``|s''''| <= 360 / T^4 = 22.5``,
so ``s'`` is matched to ``~1e-10`` and ``s''`` (a difference of ``s'``) to ``~1e-9``:
``ATOL = 1e-8`` leaves a 10x margin. The trapezoid is piecewise quadratic, so away from
its breakpoints the central differences are exact up to round-off.
"""

from __future__ import annotations

import numpy as np
import pytest

from motionforce.errors import InvalidReferenceError
from motionforce.timing import QuinticScaling, TimeScaling, TrapezoidalScaling

H = 1e-5
ATOL = 1e-8


def _fd(scaling: TimeScaling, t: float) -> tuple[float, float]:
    """Central differences of ``s`` and of ``s'`` at ``t``."""
    sp, sdp, _ = scaling(t + H)
    sm, sdm, _ = scaling(t - H)
    return (sp - sm) / (2 * H), (sdp - sdm) / (2 * H)


SCALINGS = [
    QuinticScaling(2.0),
    TrapezoidalScaling(2.0),
    TrapezoidalScaling(3.0, accel_fraction=0.1),
    TrapezoidalScaling(1.0, accel_fraction=0.5),
]


@pytest.mark.parametrize("scaling", SCALINGS, ids=repr)
def test_rest_to_rest_boundary_values(scaling: TimeScaling) -> None:
    T = scaling.duration
    assert scaling(0.0) == (0.0, 0.0, 0.0)
    s, sd, _ = scaling(T)
    assert s == 1.0 and sd == 0.0
    # at rest just inside the ends too: s' -> 0 continuously
    assert scaling(1e-9)[1] < 1e-7
    assert scaling(T - 1e-9)[1] < 1e-7
    # held outside [0, T]
    assert scaling(-1.0) == (0.0, 0.0, 0.0)
    assert scaling(T + 1.0) == (1.0, 0.0, 0.0)


def test_quintic_has_zero_end_accelerations_and_its_peak_speed() -> None:
    q = QuinticScaling(2.0)
    assert q(0.0)[2] == 0.0 and q(2.0)[2] == 0.0
    assert abs(q(1e-6)[2]) < 1e-4 and abs(q(2.0 - 1e-6)[2]) < 1e-4  # continuous at the ends
    s, sd, sdd = q(1.0)
    assert s == pytest.approx(0.5, abs=1e-15)
    assert sd == pytest.approx(1.875 / 2.0, rel=1e-14)  # peak 1.875 / T at T / 2
    assert sdd == pytest.approx(0.0, abs=1e-14)
    assert q.breakpoints == ()


@pytest.mark.parametrize("scaling", SCALINGS, ids=repr)
def test_derivatives_equal_finite_differences(scaling: TimeScaling) -> None:
    T = scaling.duration
    bps = np.array(scaling.breakpoints)
    for t in np.linspace(0.0, T, 241)[1:-1]:
        if bps.size and np.min(np.abs(bps - t)) < 2 * H:
            continue  # s'' jumps there; both sides are checked below
        _, sd, sdd = scaling(float(t))
        fd1, fd2 = _fd(scaling, float(t))
        assert abs(fd1 - sd) <= ATOL, (t, fd1, sd)
        assert abs(fd2 - sdd) <= ATOL, (t, fd2, sdd)


@pytest.mark.parametrize(("T", "fraction"), [(2.0, 0.25), (3.0, 0.1), (1.0, 0.5)])
def test_trapezoid_cruise_speed_and_breakpoints(T: float, fraction: float) -> None:
    trap = TrapezoidalScaling(T, accel_fraction=fraction)
    ta = fraction * T
    cruise = 1.0 / (T - ta)
    if fraction < 0.5:
        assert trap.breakpoints == pytest.approx((ta, T - ta), abs=1e-15)
        for t in np.linspace(ta, T - ta, 11):
            _, sd, sdd = trap(float(t))
            assert sd == pytest.approx(cruise, rel=1e-14)
            assert sdd == 0.0
    else:  # no cruise phase: one switch from acceleration to deceleration
        assert trap.breakpoints == pytest.approx((ta,), abs=1e-15)
        assert trap(ta)[1] == pytest.approx(cruise, rel=1e-14)
    accel = cruise / ta
    # constant acceleration, then deceleration; s and s' continuous at each breakpoint
    assert trap(0.5 * ta)[2] == pytest.approx(accel, rel=1e-14)
    assert trap(T - 0.5 * ta)[2] == pytest.approx(-accel, rel=1e-14)
    for tb in trap.breakpoints:
        left, right = trap(tb - 1e-9), trap(tb + 1e-9)
        assert abs(left[0] - right[0]) < 1e-8
        assert abs(left[1] - right[1]) < 1e-8
        jump = accel if fraction < 0.5 else 2.0 * accel  # a -> 0 -> -a, or a -> -a
        assert abs(left[2] - right[2]) == pytest.approx(jump, rel=1e-12)
        # one-sided differences on each side match that side's derivatives
        for side in (-1.0, 1.0):
            t = tb + side * 3 * H
            _, sd, sdd = trap(t)
            fd1, fd2 = _fd(trap, t)
            assert abs(fd1 - sd) <= ATOL and abs(fd2 - sdd) <= ATOL
    # the path is covered exactly once: s increases from 0 to 1
    s_values = [trap(float(t))[0] for t in np.linspace(0, T, 101)]
    assert np.all(np.diff(s_values) > 0)
    assert s_values[-1] == 1.0


@pytest.mark.parametrize(
    "make",
    [
        lambda: QuinticScaling(0.0),
        lambda: QuinticScaling(-1.0),
        lambda: QuinticScaling(float("inf")),
        lambda: TrapezoidalScaling(1.0, accel_fraction=0.0),
        lambda: TrapezoidalScaling(1.0, accel_fraction=0.6),
    ],
)
def test_bad_inputs_raise(make: object) -> None:
    with pytest.raises(InvalidReferenceError):
        make()  # type: ignore[operator]


@pytest.mark.parametrize("scaling", SCALINGS, ids=repr)
def test_repr_rebuilds_the_same_scaling(scaling: TimeScaling) -> None:
    namespace = {"QuinticScaling": QuinticScaling, "TrapezoidalScaling": TrapezoidalScaling}
    twin = eval(repr(scaling), namespace)
    for t in np.linspace(0.0, scaling.duration, 17):
        assert twin(float(t)) == scaling(float(t))
