"""The compiled kernel (``motionforce._compiled_step``, ``_ext/kernel.hpp``) against the
Python law (``compiled=False``), the reference implementation.

The Python law is itself held to eqn 4.24 re-derived from Pinocchio in test_lean_law.py
(and to closed forms and ``pinocchio.rnea`` in test_controller.py); here, for every
built-in constraint kind (and the user functions the kernel differentiates itself: a
``FunctionConstraint`` with each option, a ``Moving`` on a ``FunctionMotion``), both force
references, vector ``K_F``, the force integral, the wrench filter, the friction
compensations and torque limits, two controllers run the same seeded random states
``(t, q, v, omega_c)`` (off the manifold: the law is defined everywhere) and must agree to
1e-10 relative on every output: the torque, every field of ``last_output`` and of its
``ManifoldState``, the integral states, and ``evaluate()``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from _agree import close, same_output

import motionforce as mf
from motionforce._compiled import compiled_step_module
from motionforce.constraints import (
    AxisAlignment,
    Circle,
    Constraint,
    Cylinder,
    FixedOrientation,
    FlatFaceOnPlane,
    FunctionConstraint,
    FunctionMotion,
    Moving,
    Oscillation,
    Plane,
    Rotation,
    Sphere,
    Stack,
)
from motionforce.errors import MotionForceError
from motionforce.filters import LowPassWrenchFilter
from motionforce.friction import MeasuredFriction

if compiled_step_module() is None:
    pytest.skip("motionforce._cstep is not built here", allow_module_level=True)

LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
RTOL = 1e-10
#: Agreement of the finite-difference kind whose ``h`` reads the rotation: the kernel and
#: the Python law form the moved placements by the same ``SE3`` products, but compiled
#: twice (the kernel's build, the pin wheel's), so the moved rotations differ by round-off
#: ``~eps`` (the translations are bit for bit: the other kinds agree to 1e-15), which the
#: drift's second difference divides by its parameter step squared (``drift_step /
#: |(pdot, omega, 1)| >= ~3e-4`` here): ``eps / (3e-4)^2 ~ 3e-9`` (measured: 2e-10). A
#: wrong stencil or step would differ by the truncation error, ``>= (1e-3 / 0.3)^2 ~ 1e-5``.
RTOL_FD = 1e-8


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


def _planar(continuous: bool) -> mf.Robot:
    path = str(mf.__path__[0]) + "/data/planar_2dof.urdf"
    text = open(path).read()
    if continuous:  # nq = 4, nv = 2 (each joint is (cos, sin))
        text = text.replace('type="revolute"', 'type="continuous"')
    return mf.Robot.from_urdf(text, "ee", workspace="xy", gravity=(0, -9.81, 0))


def _close(a: Any, b: Any, what: str, rtol: float = RTOL) -> None:
    close(a, b, what, rtol)


def _same_output(a: mf.ControlOutput, b: mf.ControlOutput, rtol: float = RTOL) -> None:
    same_output(a, b, rtol)


def _pair(
    robot: mf.Robot, constraint: Constraint, force: Any, **options: Any
) -> tuple[mf.MotionForceController, mf.MotionForceController]:
    l = robot.nv - constraint.dim  # noqa: E741
    gains = options.pop(
        "gains",
        mf.Gains(kp=np.linspace(90.0, 60.0, l).tolist(), kd=15.0, ki=2.0, kf=0.5),
    )
    qD = pin.integrate(robot.model, robot.q_ref, np.full(robot.nv, 0.05))
    vD, aD = np.linspace(-0.2, 0.2, robot.nv), np.linspace(0.3, -0.1, robot.nv)

    def motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return pin.integrate(robot.model, qD, 0.1 * np.sin(t) * vD), vD * np.cos(t), aD

    def make(compiled: bool) -> mf.MotionForceController:
        filt = options.get("wrench_filter")
        opts = dict(options)
        if filt is not None:  # a filter of its own per controller
            opts["wrench_filter"] = LowPassWrenchFilter(filt.alpha)
        return mf.MotionForceController(
            robot, constraint, mf.JointFunction(motion, robot.nq, robot.nv), force, gains,
            compiled=compiled, **opts,
        )  # fmt: skip

    fast, slow = make(True), make(False)
    assert fast.uses_compiled_step and not slow.uses_compiled_step
    return fast, slow


def _run(
    robot: mf.Robot,
    constraint: Constraint,
    force: Any,
    n: int,
    seed: int,
    spread: float = 0.15,
    rtol: float = RTOL,
    **options: Any,
) -> int:
    """``n`` random steps on both controllers; returns how many succeeded (both must raise
    the same error where one raises)."""
    fast, slow = _pair(robot, constraint, force, **options)
    rng = np.random.default_rng(seed)
    t, ok = 0.0, 0
    for i in range(n):
        t += float(rng.uniform(1e-4, 3e-3))
        q = pin.integrate(robot.model, robot.q_ref, spread * rng.standard_normal(robot.nv))
        v = rng.standard_normal(robot.nv)
        w = 5.0 * rng.standard_normal(robot.workspace_dim)
        try:
            tau_slow = slow.compute(t, q, v, w)
        except MotionForceError as exc:
            with pytest.raises(type(exc)):
                fast.compute(t, q, v, w)
            continue
        tau_fast = fast.compute(t, q, v, w)
        _close(tau_fast, tau_slow, f"tau at step {i}", rtol)
        _same_output(fast.last_output, slow.last_output, rtol)
        if i % 10 == 0:
            _close(fast.integral_state, slow.integral_state, "integral_state", rtol)
            _close(fast.force_integral_state, slow.force_integral_state, "force_integral", rtol)
            Z = 0.01 * rng.standard_normal(robot.nv)
            _same_output(fast.evaluate(t, q, v, Z), slow.evaluate(t, q, v, Z), rtol)
        ok += 1
    assert fast.compiled_steps >= ok - 2, (fast.compiled_steps, ok)  # the kernel took them
    return ok


def _kinds(robot: mf.Robot) -> dict[str, Constraint]:
    M = robot.state_at(robot.q_ref).placement
    p, R = M.translation.copy(), M.rotation.copy()
    n = R[:, 2]
    plane = Plane(p, (0.0, 0.0, 1.0))

    def h_fn(pl: pin.SE3, t: float) -> np.ndarray:
        x = pl.translation
        return np.array([x[2] - p[2] - 0.05 * np.sin(3.0 * x[0]) - 0.01 * t])

    def h_jacobian(pl: pin.SE3, t: float) -> np.ndarray:
        return np.array([[-0.15 * np.cos(3.0 * pl.translation[0]), 0.0, 1.0, 0.0, 0.0, 0.0]])

    def h2(pl: pin.SE3, t: float) -> np.ndarray:  # m = 2, on the position and the rotation
        x, z = pl.translation, pl.rotation[:, 2]
        return np.array([x[2] - p[2] - 0.05 * np.sin(3.0 * x[0]) + 0.02 * z[0], z[1] - n[1]])

    def h_float(pl: pin.SE3, t: float) -> float:  # stationary, a float, exact drift
        return float(pl.translation[2] - p[2] - 0.05 * np.sin(3.0 * pl.translation[0]))

    def h_float_drift(pl: pin.SE3, t: float, nu: np.ndarray) -> float:
        return float(0.45 * np.sin(3.0 * pl.translation[0]) * nu[0] ** 2)

    def wobble(t: float) -> pin.SE3:  # a surface frame turning and lifting
        return pin.SE3(pin.exp3(np.array([0.1, 0.0, 0.3]) * np.sin(t)),
                       np.array([0.01 * t, 0.0, 0.02 * np.sin(2.0 * t)]))  # fmt: skip

    def lift(t: float) -> pin.SE3:
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.02 * np.sin(2.0 * t)]))

    def lift_velocity(t: float) -> np.ndarray:
        return np.array([0.0, 0.0, 0.04 * np.cos(2.0 * t), 0.0, 0.0, 0.0])

    return {
        "Plane": plane,
        "Sphere": Sphere(p - 0.3 * n, 0.3),
        "Sphere inside": Sphere(p - 0.3 * n, 0.6, side="inside"),
        "Cylinder": Cylinder(p - np.array([0.0, 0.25, 0.0]), (1.0, 0.0, 0.0), 0.25),
        "Circle": Circle(p[:2] - np.array([0.2, 0.0]), 0.2),
        "AxisAlignment": AxisAlignment((0.0, 0.0, 1.0), n),
        "FixedOrientation": FixedOrientation(R),
        "FlatFaceOnPlane": FlatFaceOnPlane(p, -n),
        "Stack": Stack(Plane(p, (0.0, 0.0, 1.0)), Plane(p, (0.0, 1.0, 0.0))),
        "Moving(Oscillation)": Moving(plane, Oscillation((0.0, 0.0, 1.0), 0.02, 3.0)),
        "Moving(Rotation)": Moving(Sphere(p - 0.3 * n, 0.3), Rotation((0, 0, 1), p, 0.5)),
        "FunctionConstraint": FunctionConstraint(h_fn, 1),
        "FunctionConstraint (m=2, stencil=5, stationary)": FunctionConstraint(
            h2, 2, stationary=True, stencil=5
        ),
        "FunctionConstraint (user G and h_t)": FunctionConstraint(
            h_fn, 1, jacobian=h_jacobian, time_derivative=lambda pl, t: np.array([-0.01])
        ),
        "FunctionConstraint (float, user drift)": FunctionConstraint(
            h_float, 1, drift=h_float_drift, stationary=True, step=1e-5
        ),
        "Moving(Plane, FunctionMotion)": Moving(plane, FunctionMotion(wobble)),
        "Moving(Sphere, FunctionMotion with velocity_fn)": Moving(
            Sphere(p - 0.3 * n, 0.3), FunctionMotion(lift, lift_velocity, step=2e-3)
        ),
    }


KINDS = [
    "Plane", "Sphere", "Sphere inside", "Cylinder", "Circle", "AxisAlignment",
    "FixedOrientation", "FlatFaceOnPlane", "Stack", "Moving(Oscillation)", "Moving(Rotation)",
    "FunctionConstraint", "FunctionConstraint (m=2, stencil=5, stationary)",
    "FunctionConstraint (user G and h_t)", "FunctionConstraint (float, user drift)",
    "Moving(Plane, FunctionMotion)", "Moving(Sphere, FunctionMotion with velocity_fn)",
]  # fmt: skip


def _magnitudes(c: Constraint) -> list[float]:
    return [10.0 if u else 0.0 for u in c.unilateral]


@pytest.mark.parametrize("kind", KINDS)
def test_every_constraint_kind_agrees_on_1000_states(panda: mf.Robot, kind: str) -> None:
    c = _kinds(panda)[kind]
    n = 1000
    rtol = RTOL_FD if "stencil=5" in kind else RTOL
    ok = _run(panda, c, mf.ConstraintForce(_magnitudes(c), ramp_time=0.5), n, seed=11, rtol=rtol)
    assert ok >= 0.9 * n


def _wrench_fn(M: pin.SE3, t: float) -> np.ndarray:
    return np.array([0.0, 0.0, -8.0 - M.translation[2], 0.1 * t, 0.0, 0.0])


@pytest.mark.parametrize(
    "kind", ["Moving(Oscillation)", "Moving(Rotation)", "Sphere", "Cylinder", "Stack"]
)
def test_the_frozen_surface_drift_agrees_on_1000_states(panda: mf.Robot, kind: str) -> None:
    """``surface_motion_terms=False``: the kernel's ``(c(nu) + c(-nu)) / 2 - c(0)`` and the
    Python law's :meth:`ConstraintManifold.frozen_gamma` give the same torques, and the
    record keeps the full drift (``manifold.gamma``, ``accel_drift``)."""
    c = _kinds(panda)[kind]
    force = mf.ConstraintForce(_magnitudes(c), ramp_time=0.5)
    ok = _run(panda, c, force, 1000, seed=13, surface_motion_terms=False)
    assert ok >= 0.9 * 1000


def test_the_frozen_surface_drops_only_the_surface_terms_of_the_law(panda: mf.Robot) -> None:
    """On a moving plane the frozen kernel's command differs from the full one by
    ``J_g``'s dependent rows times the dropped time terms, and the record's drift is the
    full one in both."""
    c = _kinds(panda)["Moving(Oscillation)"]
    force = mf.ConstraintForce(_magnitudes(c), ramp_time=0.5)
    frozen = _pair(panda, c, force, surface_motion_terms=False)[0]
    full = _pair(panda, c, force)[0]
    q = pin.integrate(panda.model, panda.q_ref, 0.05 * np.ones(panda.nv))
    v, t = np.linspace(-0.3, 0.3, panda.nv), 0.4
    a, b = frozen.evaluate(t, q, v, np.zeros(panda.nv)), full.evaluate(t, q, v, np.zeros(panda.nv))
    assert frozen.compiled_kernel is not None and full.compiled_kernel is not None
    _close(a.manifold.gamma, b.manifold.gamma, "manifold.gamma")
    _close(a.manifold.accel_drift, b.manifold.accel_drift, "manifold.accel_drift")
    # the plane z = z0 + 0.02 sin(3 t) (Moving(Plane, Oscillation((0, 0, 1), 0.02, 3.0))):
    # h = z - z0 - 0.02 sin(3 t) is linear in the pose, so its drift is the time term alone,
    # c = 0.02 * 9 sin(3 t), and the frozen drift is 0: gamma - gamma_frozen = c
    ms = b.manifold
    dep = list(ms.partition.dependent)
    expect = np.zeros(panda.nv)  # qdd_frozen - qdd_full = [0; A2^-1 (gamma - gamma_frozen)]
    expect[dep] = np.linalg.solve(ms.A[:, dep], [0.02 * 9.0 * np.sin(3.0 * t)])
    _close(a.qdd_command - b.qdd_command, expect, "qdd difference")
    assert np.max(np.abs(expect)) > 1e-3  # the option changes the command here


@pytest.mark.parametrize("kind", ["Plane", "Sphere", "FlatFaceOnPlane", "Moving(Rotation)"])
def test_a_wrench_function_agrees(panda: mf.Robot, kind: str) -> None:
    c = _kinds(panda)[kind]
    with pytest.warns(mf.errors.ForceReferenceWarning):
        _run(panda, c, mf.WrenchFunction(_wrench_fn), 200, seed=12)


def test_a_wrench_function_returning_a_list_agrees(panda: mf.Robot) -> None:
    """A value that is not a float64 array goes through the reference's own check."""
    fn = mf.WrenchFunction(lambda M, t: _wrench_fn(M, t).tolist())
    with pytest.warns(mf.errors.ForceReferenceWarning):
        _run(panda, _kinds(panda)["Plane"], fn, 50, seed=13)


BAD_WRENCHES: dict[str, Any] = {
    "wrong shape": lambda M, t: np.zeros(5),
    "NaN": lambda M, t: np.full(6, np.nan),
    "not numbers": lambda M, t: ["a"] * 6,
}


@pytest.mark.parametrize("bad", list(BAD_WRENCHES))
def test_a_bad_wrench_function_value_raises_and_keeps_the_state(panda: mf.Robot, bad: str) -> None:
    """The kernel declines and the Python law raises InvalidReferenceError; the state (the
    integrals, the step count) is as it was."""
    fast, slow = _pair(panda, _kinds(panda)["Plane"], mf.WrenchFunction(BAD_WRENCHES[bad]))
    q, v, w = panda.q_ref, np.full(panda.nv, 0.1), np.zeros(6)
    before = (fast.integral_state.copy(), fast.compiled_steps)
    for ctrl in (fast, slow):
        with pytest.raises(mf.errors.InvalidReferenceError, match="wrench"):
            ctrl.compute(0.01, q, v, w)
    np.testing.assert_array_equal(fast.integral_state, before[0])
    assert fast.compiled_steps == before[1]


OPTIONS: dict[str, dict[str, Any]] = {
    "no force": {"force": None},
    "vector K_F and a force integral": {
        "gains": None,  # built per constraint below
    },
    "wrench filter": {"wrench_filter": LowPassWrenchFilter(0.4)},
    "no friction compensation": {"friction": None},
    "friction all, unfiltered": {"friction": MeasuredFriction("all", force_cutoff=None)},
    "friction contact point": {
        "friction": MeasuredFriction(contact_point=(0.01, -0.02, 0.05), force_cutoff=3.0)
    },
    "torque limits": {"torque_limits": np.full(7, 12.0)},
}


@pytest.mark.parametrize("kind", ["Plane", "FlatFaceOnPlane"])
@pytest.mark.parametrize("option", list(OPTIONS))
def test_every_option_agrees(panda: mf.Robot, kind: str, option: str) -> None:
    c = _kinds(panda)[kind]
    opts = dict(OPTIONS[option])
    force = opts.pop("force", mf.ConstraintForce(_magnitudes(c)))
    if "gains" in opts:
        l = panda.nv - c.dim  # noqa: E741
        opts["gains"] = mf.Gains(
            kp=80.0, kd=np.linspace(10.0, 20.0, l).tolist(), ki=1.0,
            kf=[0.3, 0.4, 0.5, 0.2, 0.1, 0.6], kfi=[20.0, 10.0, 30.0, 5.0, 5.0, 5.0],
            kfi_limit=2.0,
        )  # fmt: skip
    ok = _run(panda, c, force, 300, seed=13, **opts)
    assert ok >= 270


@pytest.mark.parametrize("continuous", [False, True])
def test_the_planar_workspace_and_continuous_joints_agree(continuous: bool) -> None:
    robot = _planar(continuous)
    p = robot.state_at(robot.q_ref).position
    line = Plane(np.array([p[0], p[1], 0.0]), (0.0, 1.0, 0.0))
    ok = _run(robot, line, mf.ConstraintForce(5.0), 1000, seed=14, spread=0.3)
    assert ok >= 900


def test_last_output_is_a_read(panda: mf.Robot) -> None:
    """Reading the record does not re-run the law: the record is the same object on the
    second read, and a later evaluate() does not change it."""
    c = _kinds(panda)["Sphere"]
    fast, _ = _pair(panda, c, mf.ConstraintForce(10.0))
    q, v, w = panda.q_ref, np.full(panda.nv, 0.1), np.zeros(6)
    fast.compute(0.0, q, v, w)
    rec = fast.last_output
    tau_free = rec.tau_free.copy()
    fast.evaluate(0.0, q, 2.0 * v)
    assert fast.last_output is rec
    np.testing.assert_array_equal(rec.tau_free, tau_free)


def test_a_step_after_the_python_law_continues_its_state(panda: mf.Robot) -> None:
    """A declined step (here: time given as an int) runs the Python law; the next kernel
    step starts from the state that law left (integrals, friction filter)."""
    c = _kinds(panda)["Plane"]
    fast, slow = _pair(panda, c, mf.ConstraintForce(10.0))
    rng = np.random.default_rng(5)
    for i in range(30):
        q = pin.integrate(panda.model, panda.q_ref, 0.1 * rng.standard_normal(panda.nv))
        v, w = rng.standard_normal(panda.nv), rng.standard_normal(6)
        t: Any = i if i % 3 == 0 else float(i) + 0.5  # an int goes to the Python law
        _close(fast.compute(t, q, v, w), slow.compute(t, q, v, w), f"step {i}")
    _close(fast.integral_state, slow.integral_state, "integral_state")
