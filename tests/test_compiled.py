"""The compiled control step (motionforce._cstep) gives the Python law's torque.

The Python step is the reference implementation, itself checked against closed forms,
finite differences and pinocchio.rnea in test_controller.py; here the compiled step must
reproduce it to round-off on random states (including the integral states it advances),
decline what it does not cover, and report bad input through the Python path.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce._compiled import compiled_step_module
from motionforce.constraints import FunctionConstraint, Plane, Sphere
from motionforce.errors import InvalidReferenceError, NonFiniteError
from motionforce.friction import CoulombViscous, MeasuredFriction

if compiled_step_module() is None:
    if os.environ.get("CI"):  # .ci/run builds the package with a compiler: it must be there
        raise RuntimeError("motionforce._cstep was not built (or not for this pinocchio)")
    pytest.skip("motionforce._cstep is not built here", allow_module_level=True)

LOCK = ["panda_finger_joint1", "panda_finger_joint2"]


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


def _controllers(
    robot: mf.Robot, kp: float | list[float] = 100.0, friction: object = "measured"
) -> tuple[object, ...]:
    p = robot.state_at(robot.q_ref).position.copy()
    plane = Plane(p, (0.1, -0.2, 1.0))
    q0, _ = mf.ConstraintManifold(robot, plane).project(robot.q_ref, 0.0)
    nv = robot.nv

    def ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.sin(t) * np.linspace(0.02, 0.08, nv)
        c = np.cos(t) * np.linspace(0.02, 0.08, nv)
        return pin.integrate(robot.model, q0, s), c, -s

    def make(compiled: bool) -> mf.MotionForceController:
        return mf.MotionForceController(
            robot,
            plane,
            mf.JointFunction(ref, robot.nq),
            mf.ConstraintForce(10.0, ramp_time=0.2),
            mf.Gains(kp, 20.0, 5.0, 0.7),
            compiled=compiled,
            friction=friction,
        )

    return make(True), make(False), q0


@pytest.mark.parametrize(
    ("kp", "friction"),
    [
        (100.0, "measured"),
        ([100.0, 90.0, 80.0, 70.0, 60.0, 50.0], "measured"),
        (100.0, None),
        (100.0, MeasuredFriction(contact_point=(0.01, -0.02, 0.05), force_cutoff=3.0)),
        (100.0, MeasuredFriction("all")),
        (100.0, MeasuredFriction("all", force_cutoff=None)),
        (100.0, MeasuredFriction(contact_point=(0.0, 0.0, 0.015), force_cutoff=None)),
    ],
)
def test_compiled_step_equals_the_python_law(panda: mf.Robot, kp: object, friction: object) -> None:
    fast, slow, q0 = _controllers(panda, kp, friction)  # type: ignore[arg-type]
    assert fast.uses_compiled_step and not slow.uses_compiled_step  # type: ignore[attr-defined]
    rng = np.random.default_rng(3)
    worst = 0.0
    t = 0.0
    for _ in range(200):
        t += float(rng.uniform(1e-4, 2e-3))
        q = pin.integrate(panda.model, q0, 0.2 * rng.standard_normal(panda.nv))
        v = rng.standard_normal(panda.nv)
        w = rng.standard_normal(6)
        tau_fast = fast.compute(t, q, v, w)  # type: ignore[attr-defined]
        tau_slow = slow.compute(t, q, v, w)  # type: ignore[attr-defined]
        worst = max(worst, float(np.max(np.abs(tau_fast - tau_slow))))
    assert worst <= 1e-10, worst
    np.testing.assert_allclose(fast.integral_state, slow.integral_state, rtol=0, atol=1e-13)  # type: ignore[attr-defined]
    np.testing.assert_allclose(
        fast.force_integral_state,  # type: ignore[attr-defined]
        slow.force_integral_state,  # type: ignore[attr-defined]
        rtol=0,
        atol=1e-12,
    )
    a, b = fast.last_output, slow.last_output  # type: ignore[attr-defined]
    np.testing.assert_allclose(a.tau_free, b.tau_free, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.wrench_gain, b.wrench_gain, rtol=0, atol=1e-10)
    # the friction filter state continues alike: one more step on each
    t += 1e-3
    np.testing.assert_allclose(
        fast.compute(t, q, v, w),  # type: ignore[attr-defined]
        slow.compute(t, q, v, w),  # type: ignore[attr-defined]
        rtol=0,
        atol=1e-10,
    )
    assert fast.manifold.partition == slow.manifold.partition  # type: ignore[attr-defined]


def test_a_declined_step_falls_back_to_the_python_law(panda: mf.Robot) -> None:
    """A partition whose A2 is tiny: the compiled step declines, the Python law
    re-partitions; the torque is still the Python one."""
    fast, slow, q0 = _controllers(panda)
    state = panda.state_at(q0)
    A = (np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])) @ state.J6[:3]
    weakest = int(np.argmin(np.abs(A)))
    for c in (fast, slow):
        c.manifold.set_partition([weakest])  # type: ignore[attr-defined]
    v = np.full(panda.nv, 0.1)
    w = np.zeros(6)
    np.testing.assert_allclose(
        fast.compute(0.0, q0, v, w),  # type: ignore[attr-defined]
        slow.compute(0.0, q0, v, w),  # type: ignore[attr-defined]
        rtol=0,
        atol=1e-10,
    )
    assert fast.manifold.partition.dependent != (weakest,)  # type: ignore[attr-defined]


def test_a_partition_set_between_compiled_steps_is_the_next_steps(panda: mf.Robot) -> None:
    """The compiled step's fast path (the kernel keeps the partition it last used) must
    still take a partition the user sets on the manifold between two steps."""
    fast, slow, q0 = _controllers(panda)
    v, w = np.full(panda.nv, 0.1), np.zeros(6)
    for c in (fast, slow):
        c.compute(0.0, q0, v, w)  # type: ignore[attr-defined]
    chosen = fast.manifold.partition.dependent  # type: ignore[attr-defined]
    A = np.abs(panda.state_at(q0).J6[:3].T @ (np.array([0.1, -0.2, 1.0]) / np.sqrt(1.05)))
    other = int(np.argsort(A)[-2])  # the second-best dependent joint: healthy, not chosen
    assert (other,) != chosen
    for c in (fast, slow):
        c.manifold.set_partition([other])  # type: ignore[attr-defined]
    np.testing.assert_allclose(
        fast.compute(1e-3, q0, v, w),  # type: ignore[attr-defined]
        slow.compute(1e-3, q0, v, w),  # type: ignore[attr-defined]
        rtol=0,
        atol=1e-10,
    )
    assert fast.manifold.partition.dependent == (other,)  # type: ignore[attr-defined]
    assert fast.compiled_steps == 2  # type: ignore[attr-defined]


def test_a_wrench_that_leaks_later_still_warns_on_the_compiled_step(panda: mf.Robot) -> None:
    """The projection warning is tested on every compiled step until it has fired: a
    desired wrench along the plane's normal for 5 steps, then tilted, warns at the 6th."""
    p = panda.state_at(panda.q_ref).position.copy()
    normal = np.array([0.1, -0.2, 1.0]) / np.sqrt(1.05)
    plane = Plane(p, normal)
    q0, _ = mf.ConstraintManifold(panda, plane).project(panda.q_ref, 0.0)

    def wrench(M: pin.SE3, t: float) -> np.ndarray:
        f = -10.0 * normal if t < 5.5e-3 else np.array([1.0, 0.0, -10.0])
        return np.concatenate([f, np.zeros(3)])

    ctrl = mf.MotionForceController(
        panda, plane, mf.FixedJoint(q0, panda.nv), mf.WrenchFunction(wrench),
        mf.Gains(100.0, 20.0), compiled=True,
    )  # fmt: skip
    v, w = np.zeros(panda.nv), np.zeros(6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", mf.errors.ForceReferenceWarning)
        for i in range(5):
            ctrl.compute(1e-3 * (i + 1), q0, v, w)
    with pytest.warns(mf.errors.ForceReferenceWarning, match="at t = 0.006 "):
        ctrl.compute(6e-3, q0, v, w)
    assert ctrl.compiled_steps == 6


def test_non_finite_input_is_reported_by_name(panda: mf.Robot) -> None:
    fast, _, q0 = _controllers(panda)
    q = q0.copy()
    q[2] = np.nan
    with pytest.raises(NonFiniteError, match="q contains a non-finite value"):
        fast.compute(0.0, q, np.zeros(panda.nv), np.zeros(6))  # type: ignore[attr-defined]
    with pytest.raises(NonFiniteError, match="wrench"):
        fast.compute(0.0, q0, np.zeros(panda.nv), np.full(6, np.inf))  # type: ignore[attr-defined]
    np.testing.assert_array_equal(fast.integral_state, np.zeros(panda.nv))  # type: ignore[attr-defined]


def test_compiled_true_in_free_motion_raises(panda: mf.Robot) -> None:
    with pytest.raises(InvalidReferenceError, match="needs a constraint"):
        mf.MotionForceController(
            panda, None, mf.FixedJoint(panda.q_ref), None, mf.Gains(100.0, 20.0), compiled=True
        )


@pytest.mark.parametrize(
    ("option", "word"),
    [
        ({"velocity_limits": "urdf"}, "velocity governor"),
        ({"friction": CoulombViscous(0.1)}, "model-based"),
    ],
)
def test_it_declines_the_options_it_does_not_implement(
    panda: mf.Robot, option: dict, word: str
) -> None:
    p = panda.state_at(panda.q_ref).position

    def make(compiled: bool | None) -> mf.MotionForceController:
        return mf.MotionForceController(
            panda,
            Sphere(p - np.array([0.0, 0.0, 0.3]), 0.3),
            mf.FixedJoint(panda.q_ref),
            mf.ConstraintForce(5.0),
            mf.Gains(100.0, 20.0, kf=0.5),
            compiled=compiled,
            **option,
        )

    assert not make(None).uses_compiled_step
    with pytest.raises(InvalidReferenceError, match=word):
        make(True)


def test_a_frozen_surface_runs_compiled_only_on_a_compiled_constraint(panda: mf.Robot) -> None:
    p = panda.state_at(panda.q_ref).position

    def h(pl: pin.SE3, t: float) -> np.ndarray:
        return np.array([pl.translation[2] - p[2]])

    def make(constraint: Any, compiled: bool | None) -> mf.MotionForceController:
        return mf.MotionForceController(
            panda, constraint, mf.FixedJoint(panda.q_ref), mf.ConstraintForce(5.0),
            mf.Gains(100.0, 20.0, kf=0.5), compiled=compiled, surface_motion_terms=False,
        )  # fmt: skip

    assert make(Sphere(p - np.array([0.0, 0.0, 0.3]), 0.3), None).uses_compiled_step
    assert not make(FunctionConstraint(h, 1), None).uses_compiled_step
    with pytest.raises(InvalidReferenceError, match="surface_motion_terms=False"):
        make(FunctionConstraint(h, 1), True)


def test_environment_variable_disables_it() -> None:
    code = "from motionforce._compiled import compiled_step_module as m; print(m() is None)"
    env = dict(os.environ, MOTIONFORCE_NO_COMPILED="1")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout.strip() == "True"


def test_a_non_finite_time_is_rejected_and_leaves_no_state(panda: mf.Robot) -> None:
    fast, _, q0 = _controllers(panda)
    with pytest.raises(NonFiniteError, match="t must be a finite number"):
        fast.compute(float("nan"), q0, np.zeros(panda.nv), np.zeros(6))  # type: ignore[attr-defined]
    tau = fast.compute(0.0, q0, np.zeros(panda.nv), np.zeros(6))  # type: ignore[attr-defined]
    assert np.all(np.isfinite(tau))


_WITHOUT = """
import sys, warnings
import numpy as np
{setup}
import motionforce as mf
from motionforce.constraints import Plane
robot = mf.Robot.from_urdf(mf.planar_arm_urdf(), "ee", workspace="xy")
p = robot.state_at(robot.q_ref).position
def make():
    return mf.MotionForceController(
        robot, Plane(p, (0.0, 1.0, 0.0)), mf.FixedJoint(robot.q_ref), mf.ConstraintForce(5.0),
        mf.Gains(100.0, 20.0))
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    a, b = make(), make()
kinds = [w.category.__name__ for w in caught]
tau = a.compute(0.0, robot.q_ref, np.zeros(robot.nv), np.zeros(robot.workspace_dim))
print(kinds, a.uses_compiled_step, bool(np.all(np.isfinite(tau))))
print(caught[0].message if caught else "")
"""


@pytest.mark.parametrize(
    ("setup", "reason"),
    [
        ("sys.modules['motionforce._cstep'] = None", "is not built"),
        ("import pinocchio; pinocchio.__version__ = '0.0.1'", "was built against pin"),
    ],
    ids=["not-built", "other-pin"],
)
def test_without_the_kernel_the_python_law_runs_and_says_why_once(
    setup: str, reason: str, tmp_path: Path
) -> None:
    out = subprocess.run(  # outside the source folder: the installed package is imported
        [sys.executable, "-c", _WITHOUT.format(setup=setup)],
        capture_output=True, text=True, check=True, cwd=tmp_path,
    )  # fmt: skip
    first, message = out.stdout.strip().splitlines()
    assert first == "['CompiledKernelWarning'] False True", out.stdout
    assert reason in message and "Python law" in message
