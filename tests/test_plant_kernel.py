"""The compiled plant and Simulator step (``_ext/plant.hpp``, ``motionforce._compiled_plant``)
against the Python plant (``ContactDynamics``) and the Python Simulator path.

``ContactDynamics`` is the reference implementation (held to the KKT system, closed forms
and energy in test_plants_contact_dynamics.py). Here the compiled plant solves the same
seeded random states ``(t, q, v)`` with a random affine torque ``tau_free + B omega_c``, for
each contact model (rigid, compliant, with and without friction, a moving surface, mixed
rigid and compliant rows, no surface), with a plant model other than the controller's
(scaled inertias), and must agree to 1e-10 relative on ``qdd``, ``lambda``, the wrench and
the torque. Then whole Simulator runs, compiled and ``compiled=False``, must log the same
``q``, ``v`` and wrench to round-off.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import motionforce as mf
from motionforce._compiled import compiled_step_module
from motionforce._compiled_plant import make_plant_kernel
from motionforce.apps import paper
from motionforce.constraints import Circle, FlatFaceOnPlane, Moving, Oscillation, Plane, Sphere
from motionforce.contact_models import CompliantContact, Friction, RigidContact
from motionforce.plants.contact_dynamics import ContactDynamics

if compiled_step_module() is None:
    pytest.skip("motionforce._cstep is not built here", allow_module_level=True)

LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
RTOL = 1e-10
N_STATES = 1000


@pytest.fixture(scope="module")
def panda() -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=LOCK)


def _planar() -> mf.Robot:
    return mf.Robot.from_urdf(mf.planar_arm_urdf(2), "ee", workspace="xy", gravity=(0, -9.81, 0))


def _close(a: Any, b: Any, what: str) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    if not b.size:
        return
    scale = max(1.0, float(np.max(np.abs(b))))
    err = float(np.max(np.abs(a - b)))
    assert err <= RTOL * scale, f"{what}: {err:.3g} > {RTOL} x {scale:.3g}"


RIGID, FRICTION = RigidContact(), Friction(0.3, viscous=2.0, slip_velocity=1e-2)
SOFT = CompliantContact(2e4, 150.0)


def _surfaces(robot: mf.Robot) -> dict[str, Any]:
    """Surfaces through the hand at ``q_ref`` (the random states straddle them)."""
    p = robot.state_at(robot.q_ref).position
    if robot.nv == 2:
        return {"circle": Circle(p[:2] + np.array([0.0, -0.3]), 0.3)}
    up = np.array([0.0, 0.0, 1.0])
    return {
        "sphere": Sphere(p - 0.3 * up, 0.3),
        "moving plane": Moving(Plane(p, up), Oscillation(up, 0.01, 3.0)),
        "flat face": FlatFaceOnPlane(p, up),
        "none": None,
    }


CONTACTS = {
    "rigid": (RIGID, None),
    "rigid + friction": (RIGID, FRICTION),
    "compliant": (SOFT, None),
    "compliant + friction": (SOFT, FRICTION),
}


SURFACES = {"panda": ("sphere", "moving plane", "flat face", "none"), "planar": ("circle",)}
CASES = [
    (robot, surface, contact)
    for robot, names in SURFACES.items()
    for surface in names
    for contact in CONTACTS
    if surface != "none" or contact == "rigid + friction"
]


def _random_states(robot: mf.Robot, seed: int) -> Any:
    """``(t, q, v, tau_free, B)``: configurations within 0.05 rad of ``q_ref`` (the hand
    within about a centimetre of the surfaces, above or below), any velocity and torque."""
    rng = np.random.default_rng(seed)
    nv, k = robot.nv, robot.workspace_dim
    for _ in range(N_STATES):
        q = robot.q_ref + rng.uniform(-0.05, 0.05, nv)
        v = rng.uniform(-1.0, 1.0, nv)
        tau = rng.uniform(-20.0, 20.0, nv)
        B = rng.uniform(-0.2, 0.2, (nv, k))
        yield float(rng.uniform(0.0, 2.0)), q, v, tau, B


@pytest.mark.parametrize(("robot_name", "surface_name", "contact_name"), CASES)
def test_compiled_plant_matches_contact_dynamics(
    panda: mf.Robot, robot_name: str, surface_name: str, contact_name: str
) -> None:
    robot = panda if robot_name == "panda" else _planar()
    surface = _surfaces(robot)[surface_name]
    contact, friction = CONTACTS[contact_name]
    name = f"{robot_name} {surface_name} {contact_name}"
    case = CASES.index((robot_name, surface_name, contact_name))
    plant = robot.with_scaled_inertias(1.3)  # not the controller's model
    dyn = ContactDynamics(plant, surface, contact=contact, friction=friction, baumgarte=15.0)
    fast = make_plant_kernel(dyn, np.full(robot.nv, np.inf), False)
    assert fast is not None, name
    pressing = 0
    for t, q, v, tau, B in _random_states(robot, case):
        P = dyn.terms(q, v, t)
        for gain in (B, None):
            sol = dyn.solve(P, tau, gain)
            code = fast.solve(t, q, v, tau, B if gain is not None else np.zeros_like(B),
                              gain is not None)  # fmt: skip
            assert code == 0, name
            for what, a, b in (
                ("qdd", fast.qdd(), sol.qdd), ("lam", fast.lam(), sol.lam),
                ("wrench", fast.wrench(), sol.wrench), ("tau", fast.tau(), sol.tau),
            ):  # fmt: skip
                _close(a, b, f"{name}: {what}")
        pressing += bool(dyn.m and np.any(sol.lam < 0.0))
    # the states are not all free flight: the contact carries force in many of them
    assert surface is None or pressing > N_STATES // 10, (name, pressing)


def test_compiled_plant_clips_like_the_simulator(panda: mf.Robot) -> None:
    """With effort limits, the plant re-solves with the clipped torque and no gain (the
    Simulator's rule: ``solve(P, clip(tau), None)``)."""
    surface = _surfaces(panda)["sphere"]
    dyn = ContactDynamics(panda, surface, contact=RIGID, friction=FRICTION)
    limit = np.full(panda.nv, 5.0)
    fast = make_plant_kernel(dyn, limit, True)
    clipped = 0
    for t, q, v, tau, B in _random_states(panda, 99):
        P = dyn.terms(q, v, t)
        sol = dyn.solve(P, tau, B)
        if np.any(np.abs(sol.tau) > limit):
            sol = dyn.solve(P, np.clip(sol.tau, -limit, limit), None)
            clipped += 1
        assert fast.solve(t, q, v, tau, B, True) == 0
        _close(fast.qdd(), sol.qdd, "qdd")
        _close(fast.wrench(), sol.wrench, "wrench")
        _close(fast.tau(), sol.tau, "tau")
    assert clipped > N_STATES // 2


def test_python_surface_has_no_compiled_plant(panda: mf.Robot) -> None:
    c = mf.constraints.FunctionConstraint(lambda M, t: np.array([M.translation[2]]), 1)
    assert make_plant_kernel(ContactDynamics(panda, c), np.full(panda.nv, np.inf), True) is None


# ---------------------------------------------------------------------- Simulator runs
def _compare_runs(make: Any, steps_run: int) -> dict[bool, Any]:
    logs = {}
    for compiled in (True, False):
        sim, q0, v0, t_final = make(compiled)
        logs[compiled] = sim.run(q0, v0, t_final)
        assert sim.compiled_steps == (steps_run if compiled else 0)
    a, b = logs[True], logs[False]
    for field in ("t", "q", "v", "wrench", "wrench_measured", "tau", "lam", "e", "e_dot",
                  "integral", "wrench_desired", "h", "hdot", "position", "normal_force",
                  "penetration", "motion_leak", "friction"):  # fmt: skip
        x, y = getattr(a, field), getattr(b, field)
        if y is None:  # (friction: not kept without a friction model)
            assert x is None, field
            continue
        scale = max(1.0, float(np.max(np.abs(y))))
        assert np.max(np.abs(x - y)) <= 1e-9 * scale, field
    for field in ("in_contact", "dependent", "saturated"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    return logs


def test_paper_run_compiled_matches_python() -> None:
    """The paper's planar arm (circle, WrenchFunction, a plant with other inertias)."""
    config = paper.PaperConfig(t_final=0.3)

    def make(compiled: bool) -> Any:
        plant, model = paper.build_robots(config)
        ctrl = paper.make_controller(config, model)
        q0, v0 = paper.initial_state(config, ctrl)
        sim = mf.Simulator(ctrl, plant=plant, dt=config.dt, baumgarte=config.baumgarte,
                           compiled=compiled)  # fmt: skip
        return sim, q0, v0, config.t_final

    _compare_runs(make, 301)


@pytest.mark.parametrize("kind", ["rigid", "compliant + friction"])
def test_panda_sphere_run_compiled_matches_python(panda: mf.Robot, kind: str) -> None:
    sphere = _surfaces(panda)["sphere"]
    man = mf.ConstraintManifold(panda, sphere)
    q0, v0 = man.project(panda.q_ref + 0.02, 0.0, np.full(panda.nv, 0.05))
    contact, friction = CONTACTS[kind]

    def make(compiled: bool) -> Any:
        ref = mf.FixedJoint(q0, panda.nv)
        gains = mf.Gains.from_poles([-10, -10, -10], kf=0.5)
        ctrl = mf.MotionForceController(panda, sphere, ref, mf.ConstraintForce(10.0), gains)
        sim = mf.Simulator(ctrl, plant=panda.with_scaled_inertias(1.1), dt=1e-3,
                           contact=contact, friction=friction, compiled=compiled)  # fmt: skip
        return sim, q0, v0, 0.2

    _compare_runs(make, 201)


def _wavy_reference(q0: np.ndarray, as_lists: bool, bad_after: float = np.inf) -> Any:
    w = np.linspace(1.0, 2.0, q0.size)

    def fn(t: float) -> Any:
        q, v, a = q0 + 0.02 * np.sin(w * t), 0.02 * w * np.cos(w * t), -0.02 * w * w * np.sin(w * t)
        if t > bad_after:
            a = np.full(q0.size, np.nan)
        return (q.tolist(), v.tolist(), a.tolist()) if as_lists else (q, v, a)

    return fn


@pytest.mark.parametrize("as_lists", [False, True], ids=["arrays", "lists"])
def test_a_joint_function_run_compiled_matches_python(panda: mf.Robot, as_lists: bool) -> None:
    """The stage calls the JointFunction's function itself (arrays read in C++, anything
    else through JointFunction.checked): every step compiled, the same log."""
    sphere = _surfaces(panda)["sphere"]
    q0, v0 = mf.ConstraintManifold(panda, sphere).project(panda.q_ref, 0.0, np.zeros(panda.nv))

    def make(compiled: bool) -> Any:
        ref = mf.JointFunction(_wavy_reference(q0, as_lists), panda.nq)
        gains = mf.Gains.from_poles([-10, -10, -10], kf=0.5)
        ctrl = mf.MotionForceController(panda, sphere, ref, mf.ConstraintForce(10.0), gains)
        return mf.Simulator(ctrl, dt=1e-3, compiled=compiled), q0, v0, 0.1

    _compare_runs(make, 101)


def test_a_bad_joint_function_sample_raises_the_python_message(panda: mf.Robot) -> None:
    sphere = _surfaces(panda)["sphere"]
    q0, v0 = mf.ConstraintManifold(panda, sphere).project(panda.q_ref, 0.0, np.zeros(panda.nv))
    messages = []
    for compiled in (True, False):
        ref = mf.JointFunction(_wavy_reference(q0, False, bad_after=0.02), panda.nq)
        ctrl = mf.MotionForceController(
            panda, sphere, ref, mf.ConstraintForce(10.0), mf.Gains.from_poles([-10, -10, -10])
        )
        with pytest.raises(mf.errors.InvalidReferenceError) as info:
            mf.Simulator(ctrl, dt=1e-3, compiled=compiled).run(q0, v0, 0.05)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert "qdd_D" in messages[0]


def test_lost_contact_raises_the_python_message(panda: mf.Robot) -> None:
    """A pull on the surface: the compiled step declines and the Python path raises."""
    sphere = _surfaces(panda)["sphere"]
    q0, v0 = mf.ConstraintManifold(panda, sphere).project(panda.q_ref, 0.0, np.zeros(panda.nv))
    messages = []
    for compiled in (True, False):
        ctrl = mf.MotionForceController(
            panda, sphere, mf.FixedJoint(q0, panda.nv), mf.ConstraintForce(-5.0),
            mf.Gains.from_poles([-10, -10, -10], kf=0.5),
        )  # fmt: skip
        with pytest.raises(mf.errors.ContactLostError) as info:
            mf.Simulator(ctrl, compiled=compiled).run(q0, v0, 0.05)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert "pull" in messages[0]


@pytest.mark.filterwarnings("ignore::motionforce.errors.ForceReferenceWarning")
def test_lift_off_is_counted_as_in_python(panda: mf.Robot) -> None:
    """A compliant contact that the controller pulls off the surface after 50 ms: the same
    lift-offs, warnings and contact flags, compiled and in Python."""
    sphere = _surfaces(panda)["sphere"]
    q0, v0 = mf.ConstraintManifold(panda, sphere).project(panda.q_ref, 0.0, np.zeros(panda.nv))

    def wrench(M: Any, t: float) -> np.ndarray:
        return np.array([0.0, 0.0, -10.0 if t < 0.05 else 30.0, 0.0, 0.0, 0.0])

    def make(compiled: bool) -> Any:
        ctrl = mf.MotionForceController(
            panda, sphere, mf.FixedJoint(q0, panda.nv), mf.WrenchFunction(wrench),
            mf.Gains.from_poles([-10, -10, -10], kf=0.5),
        )  # fmt: skip
        sim = mf.Simulator(ctrl, dt=1e-3, contact=SOFT, contact_check="warn", compiled=compiled)
        return sim, q0, v0, 0.15

    with pytest.warns(mf.errors.ContactWarning, match="lifted off"):
        logs = _compare_runs(make, 151)
    assert logs[True].lift_offs == logs[False].lift_offs >= 1


@pytest.mark.parametrize("kind", ["rigid", "compliant + friction"])
def test_sampled_run_compiled_matches_python(panda: mf.Robot, kind: str) -> None:
    """Sampled mode: the plant's substeps in C++ (``PinocchioPlant(compiled=True)``)."""
    sphere = _surfaces(panda)["sphere"]
    q0, v0 = mf.ConstraintManifold(panda, sphere).project(panda.q_ref + 0.02, 0.0, np.zeros(7))
    contact, friction = CONTACTS[kind]
    logs = {}
    for compiled in (True, False):
        ctrl = mf.MotionForceController(
            panda, sphere, mf.FixedJoint(q0, panda.nv), mf.ConstraintForce(10.0),
            mf.Gains.from_poles([-10, -10, -10], kf=0.5),
        )  # fmt: skip
        sim = mf.Simulator(
            ctrl, plant=panda.with_scaled_inertias(1.1), mode="sampled", control_period=1e-3,
            substeps=4, contact=contact, friction=friction, compiled=compiled,
        )  # fmt: skip
        logs[compiled] = sim.run(q0, v0, 0.1)
    for field in ("q", "v", "wrench", "tau", "lam", "normal_force"):
        x, y = getattr(logs[True], field), getattr(logs[False], field)
        assert np.max(np.abs(x - y)) <= 1e-9 * max(1.0, float(np.max(np.abs(y)))), field


def test_plant_advance_compiled_matches_python(panda: mf.Robot) -> None:
    """``PinocchioPlant.advance`` under random held torques about gravity's, compliant with
    friction; the tool slides, presses and may lift off (counted the same)."""
    sphere = _surfaces(panda)["sphere"]
    q0, _ = mf.ConstraintManifold(panda, sphere).project(panda.q_ref, 0.0, np.zeros(7))
    gravity = pin.computeGeneralizedGravity(panda.model, panda.model.createData(), q0)
    states = []
    for compiled in (True, False):
        plant = mf.plants.PinocchioPlant(
            panda, sphere, contact=SOFT, friction=FRICTION, step=2.5e-4,
            contact_check="ignore", compiled=compiled,
        )  # fmt: skip
        plant.reset(q0, np.zeros(7))
        rng = np.random.default_rng(3)
        for _ in range(100):
            plant.advance(gravity + rng.uniform(-3.0, 3.0, 7), 1e-3)
        states.append((*plant.state(), plant.contact_wrench(), plant.time, plant.lift_offs))
    for a, b in zip(states[0], states[1], strict=True):
        _close(a, b, "state")
