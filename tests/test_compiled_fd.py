"""The kernel's finite differences of user functions (``motionforce/_ext/fd.hpp``).

For a :class:`~motionforce.constraints.FunctionConstraint` and a
:class:`~motionforce.constraints.Moving` on a
:class:`~motionforce.constraints.FunctionMotion`, the compiled kernel calls only the user's
functions and differentiates them itself. Agreement with the Python law on 1000 random
states per kind is in test_compiled_kernel.py; here: the kernel calls the user's functions
and nothing else (not the constraint's ``evaluate`` nor the motion's ``state``), as many
times as the docstrings say; a bad user output (wrong shape, NaN, an exception) raises the
Python law's error with its message and leaves the controller as it was; an output the
kernel does not read (a list) runs the Python law, with the same result.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce._compiled import compiled_step_module
from motionforce.constraints import (
    Constraint,
    FunctionConstraint,
    FunctionMotion,
    Moving,
    Plane,
)
from motionforce.errors import ConstraintOutputError

if compiled_step_module() is None:
    pytest.skip("motionforce._cstep is not built here", allow_module_level=True)

LOCK = ["panda_finger_joint1", "panda_finger_joint2"]


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


def _pair(robot: mf.Robot, c: Constraint) -> tuple[mf.MotionForceController, ...]:
    def make(compiled: bool) -> mf.MotionForceController:
        return mf.MotionForceController(
            robot, c, mf.FixedJoint(robot.q_ref, robot.nv), mf.ConstraintForce(10.0),
            mf.Gains(kp=80.0, kd=15.0, ki=2.0, kf=0.5), compiled=compiled,
        )  # fmt: skip

    return make(True), make(False)


def _states(robot: mf.Robot, n: int, seed: int) -> list[tuple[float, Any, Any, Any]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        q = pin.integrate(robot.model, robot.q_ref, 0.1 * rng.standard_normal(robot.nv))
        out.append((1e-3 * (i + 1), q, rng.standard_normal(robot.nv), rng.standard_normal(6)))
    return out


def _close(a: Any, b: Any) -> None:
    np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-10 * max(1.0, float(np.max(np.abs(b)))))


def _floor_height(robot: mf.Robot) -> float:
    return float(robot.state_at(robot.q_ref).position[2])


def _sine(z0: float) -> Callable[[pin.SE3, float], Any]:
    def h(M: pin.SE3, t: float) -> np.ndarray:
        x = M.translation
        return np.array([x[2] - z0 - 0.02 * math.sin(15.0 * x[0])])

    return h


def _counting(fn: Callable[..., Any], calls: list[int]) -> Callable[..., Any]:
    def wrapped(*args: Any) -> Any:
        calls[0] += 1
        return fn(*args)

    return wrapped


def _forbid(obj: Any, name: str) -> None:
    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError(f"the kernel called {name}")

    setattr(obj, name, refuse)


@pytest.mark.parametrize(
    ("stationary", "stencil", "calls"),
    [(True, 3, 17), (False, 3, 19), (True, 5, 29), (False, 5, 33)],
)
def test_the_kernel_calls_only_h_as_often_as_documented(
    panda: mf.Robot, stationary: bool, stencil: int, calls: int
) -> None:
    """17 / 19 calls of h per step (29 / 33 with stencil=5), as the class docstring says,
    and never FunctionConstraint.evaluate."""
    count = [0]
    c = FunctionConstraint(
        _counting(_sine(_floor_height(panda)), count), 1, stationary=stationary, stencil=stencil
    )
    fast, _ = _pair(panda, c)
    assert fast.compiled_kernel.terms == "finite differences" and not fast.compiled_terms
    _forbid(c, "evaluate")
    for t, q, v, w in _states(panda, 5, seed=1):
        fast.compute(t, q, v, w)
    assert fast.compiled_steps == 5
    assert count[0] == 5 * calls


def test_a_function_motion_is_differentiated_in_the_kernel(panda: mf.Robot) -> None:
    """5 calls of placement_fn per step (FunctionMotion's docstring), never its state()."""
    count = [0]

    def lift(t: float) -> pin.SE3:
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.02 * math.sin(2.0 * t)]))

    motion = FunctionMotion(_counting(lift, count))
    c = Moving(Plane(panda.state_at(panda.q_ref).position, (0.0, 0.0, 1.0)), motion)
    fast, slow = _pair(panda, c)
    assert fast.compiled_kernel.terms == "finite differences"
    for t, q, v, w in _states(panda, 5, seed=2):
        _close(fast.compute(t, q, v, w), slow.compute(t, q, v, w))
    _forbid(motion, "state")
    _forbid(c, "evaluate")
    count[0] = 0
    for t, q, v, w in _states(panda, 5, seed=3):
        fast.compute(t + 1.0, q, v, w)
    assert fast.compiled_steps == 10 and count[0] == 25


def _bad_cases(robot: mf.Robot) -> dict[str, tuple[Constraint, Callable[[bool], None]]]:
    """Constraints whose user function misbehaves while a switch is on: (constraint, switch)."""
    z0 = _floor_height(robot)
    good = _sine(z0)
    p = robot.state_at(robot.q_ref).position
    on = [False]

    def switch(state: bool) -> None:
        on[0] = state

    def wrong_shape(M: pin.SE3, t: float) -> Any:
        return np.zeros(2) if on[0] else good(M, t)

    def nan_in_a_sample(M: pin.SE3, t: float) -> Any:  # only at the time samples t +- step
        off = abs(t - round(t, 4))
        return np.array([math.nan]) if on[0] and 1e-9 < off < 1e-5 else good(M, t) + 1e-3 * t

    def raises(M: pin.SE3, t: float) -> Any:
        if on[0]:
            raise RuntimeError("the user's function failed")
        return good(M, t)

    def jacobian(M: pin.SE3, t: float) -> Any:
        G = np.array([[-0.3 * math.cos(15.0 * M.translation[0]), 0.0, 1.0, 0.0, 0.0, 0.0]])
        return np.vstack([G, G]) if on[0] else G

    def drift(M: pin.SE3, t: float, nu: Any) -> Any:
        c = 4.5 * math.sin(15.0 * M.translation[0]) * nu[0] ** 2
        return np.array([math.inf if on[0] else c])

    def motion(t: float) -> Any:
        return np.eye(4) if on[0] else pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.01 * t]))

    def motion_nan(t: float) -> Any:
        z = math.nan if on[0] else 0.01 * t
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, z]))

    plane = Plane(p, (0.0, 0.0, 1.0))
    return {
        "h of the wrong shape": (FunctionConstraint(wrong_shape, 1, stationary=True), switch),
        "NaN in a time sample": (FunctionConstraint(nan_in_a_sample, 1), switch),
        "h raises": (FunctionConstraint(raises, 1, stationary=True), switch),
        "jacobian of the wrong shape": (FunctionConstraint(good, 1, jacobian=jacobian), switch),
        "infinite drift": (FunctionConstraint(good, 1, drift=drift, stationary=True), switch),
        "placement_fn not an SE3": (Moving(plane, FunctionMotion(motion)), switch),
        "placement_fn NaN": (Moving(plane, FunctionMotion(motion_nan)), switch),
    }


BAD = [
    "h of the wrong shape", "NaN in a time sample", "h raises", "jacobian of the wrong shape",
    "infinite drift", "placement_fn not an SE3", "placement_fn NaN",
]  # fmt: skip


@pytest.mark.parametrize("case", BAD)
def test_a_bad_user_output_raises_the_python_error_and_keeps_the_state(
    panda: mf.Robot, case: str
) -> None:
    c, switch = _bad_cases(panda)[case]
    fast, slow = _pair(panda, c)
    assert fast.compiled_kernel.terms == "finite differences"
    states = _states(panda, 8, seed=4)
    for t, q, v, w in states[:4]:
        _close(fast.compute(t, q, v, w), slow.compute(t, q, v, w))
    before = (fast.integral_state.copy(), fast.force_integral_state.copy(), fast.compiled_steps)
    record = fast.last_output.tau_free.copy()
    t, q, v, w = states[4]
    switch(True)
    with pytest.raises(Exception) as slow_exc:
        slow.compute(t, q, v, w)
    with pytest.raises(type(slow_exc.value)) as fast_exc:
        fast.compute(t, q, v, w)
    switch(False)
    assert str(fast_exc.value) == str(slow_exc.value)
    if case != "h raises":
        assert isinstance(fast_exc.value, ConstraintOutputError)
    np.testing.assert_array_equal(fast.integral_state, before[0])
    np.testing.assert_array_equal(fast.force_integral_state, before[1])
    assert fast.compiled_steps == before[2]
    np.testing.assert_array_equal(fast.last_output.tau_free, record)
    for t, q, v, w in states[5:]:  # and the kernel carries on from the same state
        _close(fast.compute(t, q, v, w), slow.compute(t, q, v, w))
    assert fast.compiled_steps == before[2] + 3
    _close(fast.integral_state, slow.integral_state)


def test_an_output_the_kernel_does_not_read_runs_the_python_law(panda: mf.Robot) -> None:
    """h returning a list (which FunctionConstraint accepts): each step declines to the
    Python law, with the same result."""
    good = _sine(_floor_height(panda))
    c = FunctionConstraint(lambda M, t: good(M, t).tolist(), 1, stationary=True)
    fast, slow = _pair(panda, c)
    for t, q, v, w in _states(panda, 5, seed=5):
        _close(fast.compute(t, q, v, w), slow.compute(t, q, v, w))
    assert fast.compiled_steps == 0
