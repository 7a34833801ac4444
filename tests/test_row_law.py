"""The float form of the Python law for one-equation constraints (``motionforce._row_law``)
against the array form (``motionforce._python_law``).

``compute()`` of a controller with ``compiled=False`` and a one-equation constraint runs
:class:`~motionforce._row_law.RowLaw`. A twin controller with torque limits too large to
act (1e12 N m) takes the array law and forms its torque from the record, the affine form
``tau_free + wrench_gain omega_c`` of :class:`~motionforce.ControlOutput`: a different
formula for the same torque. For every one-equation kind (the built-ins that give their
terms as floats, and the others, whose arrays the manifold reads) and every option of the
law, both run the same seeded random states ``(t, q, v, omega_c)`` (off the manifold: the
law is defined everywhere) and must agree to 1e-10 relative on the torque, every field of
``last_output`` and of its ``ManifoldState``, and the integral states. Where one raises,
the other raises the same error. (Both are also held to the compiled kernel in
test_compiled_kernel.py and to eqn 4.24 written out in test_lean_law.py.)
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from _agree import FIELDS as ALL_FIELDS
from _agree import close, same_output

import motionforce as mf
from motionforce.constraints import (
    Circle,
    Constraint,
    Cylinder,
    FunctionConstraint,
    FunctionMotion,
    Moving,
    Oscillation,
    Plane,
    Rotation,
    Sphere,
)
from motionforce.errors import MotionForceError
from motionforce.filters import LowPassWrenchFilter
from motionforce.friction import MeasuredFriction

LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
RTOL = 1e-10
BIG = 1e12  # torque limits that never act: the twin takes the array law
#: every field of ``ControlOutput`` but those of the (inactive) torque limits
FIELDS = tuple(f for f in ALL_FIELDS if f not in ("tau_motion", "saturation", "clipped"))


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


def _close(a: Any, b: Any, what: str) -> None:
    close(a, b, what, RTOL)


def _same_output(a: mf.ControlOutput, b: mf.ControlOutput) -> None:
    same_output(a, b, RTOL, FIELDS)


def _kinds(robot: mf.Robot) -> dict[str, Constraint]:
    state = robot.state_at(robot.q_ref)
    p, R = state.position, state.rotation
    n = R[:, 2]
    plane = Plane(p - 0.01 * n, n)

    def h_fn(pl: pin.SE3, t: float) -> np.ndarray:
        x, _, z = pl.translation
        return np.array([z - p[2] + 0.02 * np.sin(8.0 * x) - 0.01 * np.cos(t)])

    def wobble(t: float) -> pin.SE3:
        return pin.SE3(pin.exp3(np.array([0.1 * np.sin(t), 0.05 * t, 0.0])), np.zeros(3))

    return {
        "Plane": plane,
        "Sphere": Sphere(p - 0.3 * n, 0.3),
        "Sphere inside": Sphere(p - 0.3 * n, 0.6, side="inside"),
        "Cylinder": Cylinder(p - np.array([0.0, 0.25, 0.0]), (1.0, 0.0, 0.0), 0.25),
        "Circle": Circle(p[:2] - np.array([0.2, 0.0]), 0.2),
        "Moving(Oscillation)": Moving(plane, Oscillation((0.0, 0.0, 1.0), 0.02, 3.0)),
        "Moving(Rotation)": Moving(Sphere(p - 0.3 * n, 0.3), Rotation((0, 0, 1), p, 0.5)),
        "Moving(Plane, FunctionMotion)": Moving(plane, FunctionMotion(wobble)),
        "FunctionConstraint": FunctionConstraint(h_fn, 1),
    }


def _pair(
    robot: mf.Robot, constraint: Constraint, force: Any, **options: Any
) -> tuple[mf.MotionForceController, mf.MotionForceController]:
    l = robot.nv - constraint.dim  # noqa: E741
    gains = options.pop(
        "gains", mf.Gains(kp=np.linspace(90.0, 60.0, l).tolist(), kd=15.0, ki=2.0, kf=0.5)
    )
    qD = pin.integrate(robot.model, robot.q_ref, np.full(robot.nv, 0.05))
    vD, aD = np.linspace(-0.2, 0.2, robot.nv), np.linspace(0.3, -0.1, robot.nv)

    def motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return pin.integrate(robot.model, qD, 0.1 * np.sin(t) * vD), vD * np.cos(t), aD

    def make(limits: np.ndarray | None) -> mf.MotionForceController:
        opts = dict(options)
        if opts.get("wrench_filter") is not None:  # a filter of its own per controller
            opts["wrench_filter"] = LowPassWrenchFilter(opts["wrench_filter"].alpha)
        return mf.MotionForceController(
            robot, constraint, mf.JointFunction(motion, robot.nq, robot.nv), force, gains,
            compiled=False, torque_limits=limits, **opts,
        )  # fmt: skip

    return make(None), make(np.full(robot.nv, BIG))


def _run(
    robot: mf.Robot, constraint: Constraint, force: Any, n: int, seed: int, **opts: Any
) -> int:
    """``n`` random steps on the float law and its array twin; how many succeeded."""
    rows, arrays = _pair(robot, constraint, force, **opts)
    rng = np.random.default_rng(seed)
    t, ok = 0.0, 0
    for i in range(n):
        t += float(rng.uniform(1e-4, 3e-3))
        q = pin.integrate(robot.model, robot.q_ref, 0.15 * rng.standard_normal(robot.nv))
        v = rng.standard_normal(robot.nv)
        w = 5.0 * rng.standard_normal(robot.workspace_dim)
        try:
            tau_ref = arrays.compute(t, q, v, w)
        except MotionForceError as exc:
            with pytest.raises(type(exc)):
                rows.compute(t, q, v, w)
            continue
        tau = rows.compute(t, q, v, w)
        assert not arrays.last_output.saturated
        _close(tau, tau_ref, f"tau at step {i}")
        _same_output(rows.last_output, arrays.last_output)
        if i % 10 == 0:
            _close(rows.integral_state, arrays.integral_state, "integral_state")
            _close(rows.force_integral_state, arrays.force_integral_state, "force_integral")
        ok += 1
    return ok


@pytest.mark.parametrize(
    "kind",
    ["Plane", "Sphere", "Sphere inside", "Cylinder", "Circle", "Moving(Oscillation)",
     "Moving(Rotation)", "Moving(Plane, FunctionMotion)", "FunctionConstraint"],
)  # fmt: skip
def test_every_one_equation_kind_agrees_on_1000_states(panda: mf.Robot, kind: str) -> None:
    ok = _run(panda, _kinds(panda)[kind], mf.ConstraintForce(10.0, ramp_time=0.5), 1000, seed=31)
    assert ok >= 900


def _wrench_fn(M: pin.SE3, t: float) -> np.ndarray:
    return np.array([0.0, 0.0, -8.0 - M.translation[2], 0.1 * t, 0.0, 0.0])


OPTIONS: dict[str, dict[str, Any]] = {
    "no force": {"force": None},
    "a wrench function (projected)": {"force": mf.WrenchFunction(_wrench_fn)},
    "vector K_F and a clamped force integral": {
        "gains": mf.Gains(
            kp=80.0,
            kd=np.linspace(10.0, 20.0, 6).tolist(),
            ki=1.0,
            kf=[0.3, 0.4, 0.5, 0.2, 0.1, 0.6],
            kfi=[20.0, 10.0, 30.0, 5.0, 5.0, 5.0],
            kfi_limit=2.0,
        )
    },
    "scalar K_F and a force integral": {
        "gains": mf.Gains(kp=80.0, kd=15.0, ki=0.0, kf=0.4, kfi=25.0, kfi_limit=1.5)
    },
    "wrench filter": {"wrench_filter": LowPassWrenchFilter(0.4)},
    "no friction compensation": {"friction": None},
    "friction all, unfiltered": {"friction": MeasuredFriction("all", force_cutoff=None)},
    "friction contact point": {
        "friction": MeasuredFriction(contact_point=(0.01, -0.02, 0.05), force_cutoff=3.0)
    },
}


@pytest.mark.parametrize("kind", ["Sphere", "Moving(Oscillation)"])
@pytest.mark.parametrize("option", list(OPTIONS))
def test_every_option_agrees(panda: mf.Robot, kind: str, option: str) -> None:
    opts = dict(OPTIONS[option])
    force = opts.pop("force", mf.ConstraintForce(10.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mf.ForceReferenceWarning)  # the projected wrench
        ok = _run(panda, _kinds(panda)[kind], force, 300, seed=32, **opts)
    assert ok >= 270


def test_the_frozen_surface_agrees(panda: mf.Robot) -> None:
    # surface_motion_terms=False: the drift without the surface's time terms (eqn 16')
    c = _kinds(panda)["Moving(Oscillation)"]
    ok = _run(panda, c, mf.ConstraintForce(10.0), 300, seed=33, surface_motion_terms=False)
    assert ok >= 270


@pytest.mark.parametrize("continuous", [False, True])
def test_the_planar_workspace_and_continuous_joints_agree(continuous: bool) -> None:
    # k = 3 workspace rows (x, y, rz): the gradient's workspace entries; nq != nv
    path = str(mf.__path__[0]) + "/data/planar_2dof.urdf"
    text = open(path).read()
    if continuous:
        text = text.replace('type="revolute"', 'type="continuous"')
    robot = mf.Robot.from_urdf(text, "ee", workspace="xy", gravity=(0, -9.81, 0))
    p = robot.state_at(robot.q_ref).position
    for c in (Plane(np.array([p[0], p[1], 0.0]), (0.0, 1.0, 0.0)), Circle(radius=1.0)):
        gains = mf.Gains(kp=50.0, kd=10.0, ki=1.0, kf=0.5)
        ok = _run(robot, c, mf.ConstraintForce(5.0), 500, seed=34, gains=gains)
        assert ok >= 400


def test_a_wrench_function_warns_once_at_the_users_call(panda: mf.Robot) -> None:
    rows, _ = _pair(panda, _kinds(panda)["Sphere"], mf.WrenchFunction(_wrench_fn))
    q, v, w = panda.q_ref, np.zeros(panda.nv), np.zeros(6)
    with pytest.warns(mf.ForceReferenceWarning) as record:
        rows.compute(0.0, q, v, w)
        rows.compute(1e-3, q, v, w)
    assert len(record) == 1 and record[0].filename == __file__
