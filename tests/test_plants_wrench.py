"""The MuJoCo contact wrench in the package's convention: a static press under gravity.

The Panda holds its tool sphere on a tilted, rough plane with the torque
``tau = g(q) + J6' w`` (gravity compensation plus a commanded wrench ``w`` at the
end-effector origin). ``w`` is a force ``F`` (10 N into the plane and 2 N along it, inside
the friction cone) applied at the contact point, i.e. ``w = [F; (c - p) x F]``. Once the arm
is at rest, the arm's balance says by hand that the wrench it exerts on the surface is
``omega_c = w``; and at every instant MuJoCo's own joint-space contact force is
``qfrc_constraint = -J6' omega_c`` (the reaction ``-omega_c`` on the robot, eqn 2.6).
The plane's tilt, the tangential force and the moment arm make a wrong sign, a wrong
frame (``C`` for ``C'``) or a wrong reference point fail both checks.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from motionforce import Robot
from motionforce.constraints import Constraint, Moving, Oscillation, Plane, Sphere
from motionforce.plants import ContactSettings, ToolSphere

mujoco = pytest.importorskip("mujoco")

from motionforce.plants.mujoco import MujocoPlant  # noqa: E402
from motionforce.plants.wrench import contact_wrench  # noqa: E402

RADIUS = 0.015


def _setup(surface: str = "plane") -> tuple[Robot, MujocoPlant, np.ndarray, np.ndarray, np.ndarray]:
    robot = Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    q = robot.q_ref
    st = robot.state_at(q)
    p = st.position
    normal = np.array([0.0, np.sin(0.3), np.cos(0.3)])  # tilted 0.3 rad about x
    # MuJoCo puts a plane, and a static geom, before the tool (the tool is geom2); a ball on
    # a (still) moving body comes after it (the tool is geom1): both signs are exercised
    if surface == "plane":
        plane: Constraint = Plane(p, normal)
    else:
        plane = Moving(Sphere(p - 0.4 * normal, 0.4), Oscillation(normal, 0.0, 1.0))
    contact = ContactSettings(friction=0.8, solimp=(0.95, 0.99, 0.001, 0.5, 2.0))
    plant = MujocoPlant(robot, plane, ToolSphere(RADIUS), contact=contact, integrator="Euler")
    tangent = np.cross(normal, [1.0, 0.0, 0.0])
    force = -10.0 * normal + 2.0 * tangent  # pushes into the plane, and along it
    arm = -RADIUS * normal  # contact point c - p
    w = np.concatenate([force, np.cross(arm, force)])
    return robot, plant, q, normal, w


def _settle(robot: Robot, plant: MujocoPlant, q: np.ndarray, w: np.ndarray) -> None:
    """Hold ``tau = g(q) + J6' w`` (recomputed at the current q) for 0.3 s at 1 ms."""
    plant.set_state(q, np.zeros(robot.nv), 0.0)
    for _ in range(300):
        qk, vk = plant.state()
        plant.set_state(qk, vk, 0.0)  # re-prescribes the (still) moving surface body
        st = robot.state_at(qk, np.zeros(robot.nv))
        g = pin.computeGeneralizedGravity(robot.model, st.data, qk)
        plant.data.qfrc_applied[: robot.nv] = g + st.J6.T @ w
        mujoco.mj_step(plant.model, plant.data)
    qk, _ = plant.state()
    st = robot.state_at(qk, np.zeros(robot.nv))
    g = pin.computeGeneralizedGravity(robot.model, st.data, qk)
    plant.data.qfrc_applied[: robot.nv] = g + st.J6.T @ w
    mujoco.mj_forward(plant.model, plant.data)


def test_the_wrench_of_a_static_press_is_the_commanded_one() -> None:
    robot, plant, q, _, w = _setup("plane")
    _settle(robot, plant, q, w)
    qk, vk = plant.state()
    assert np.max(np.abs(vk)) < 1e-3  # at rest (friction holds)
    p = robot.state_at(qk).position
    reading = contact_wrench(plant.model, plant.data, plant.model.geom("mf_tool").id, p)
    assert reading.active >= 1
    # hand computation: the balance of the arm at rest gives omega_c = w
    assert reading.wrench[:3] == pytest.approx(w[:3], abs=2e-3)
    assert reading.wrench[3:] == pytest.approx(w[3:], abs=1e-4)


@pytest.mark.parametrize("surface", ["plane", "ball"])
def test_the_wrench_maps_to_mujocos_joint_contact_force(surface: str) -> None:
    robot, plant, q, _, w = _setup(surface)
    _settle(robot, plant, q, w)
    qk, _ = plant.state()
    st = robot.state_at(qk)
    reading = plant.reading()
    tool = plant.model.geom("mf_tool").id
    con = plant.data.contact[0]
    assert (con.geom1 == tool) == (surface == "ball")  # both branches of the conversion
    qfrc = np.array(plant.data.qfrc_constraint[: robot.nv])
    expected = -st.J6.T @ reading.wrench  # the surface pushes the robot with -omega_c
    assert np.max(np.abs(qfrc - expected)) < 1e-9 * max(1.0, float(np.max(np.abs(qfrc))))
    assert float(np.max(np.abs(qfrc))) > 1.0  # a real press, not a vacuous zero


def test_a_tool_that_does_not_touch_measures_nothing() -> None:
    robot, plant, q, normal, _ = _setup()
    lifted = robot.state_at(q)
    plant.set_state(q, np.zeros(robot.nv))
    # lift the tool 1 cm: move the arm along the normal with the Jacobian's pseudo-inverse
    dq = np.linalg.pinv(lifted.J6[:3]) @ (0.01 * normal)
    plant.set_state(pin.integrate(robot.model, q, dq), np.zeros(robot.nv))
    reading = plant.reading()
    assert reading.active == 0
    assert np.all(reading.wrench == 0.0)
