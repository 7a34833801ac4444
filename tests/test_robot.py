"""Tests of :mod:`motionforce.robot` against independent references.

Every expected value comes from outside the code under test: the paper's closed forms for
the 2-link planar arm (Section 5), central finite differences of the end-effector pose
computed with plain Pinocchio forward kinematics, or ``pinocchio.rnea``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from motionforce.errors import (
    FloatingBaseError,
    FrameNotFoundError,
    NonFiniteError,
    RobotModelError,
    ShapeError,
    URDFNotFoundError,
    URDFParseError,
)
from motionforce.robot import Robot
from motionforce.urdf_tools import planar_arm_urdf

ROOT = Path(__file__).resolve().parents[1]
PLANAR_2DOF = ROOT / "urdf" / "planar_2dof.urdf"
PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
FIVE_LENGTHS = [0.7, 0.5, 0.9, 0.4, 0.6]
FIVE_MASSES = [1.5, 1.2, 0.8, 0.6, 0.3]

# The paper's arm: l = 1 m, m1 = m2 = 1 kg, gravity 9.81 m/s^2 along -y.
L_ARM, M1, M2, G = 1.0, 1.0, 1.0, 9.81
N_CLOSED_FORM_STATES = 120


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def planar() -> Robot:
    """The paper's arm, loaded from the shipped URDF file."""
    return Robot.from_urdf(PLANAR_2DOF, "ee", workspace="xy", gravity=(0.0, -G, 0.0))


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.from_example("panda", "panda_hand", locked_joints=PANDA_FINGERS)


@pytest.fixture(scope="module")
def panda_full() -> Robot:
    """The Panda with its fingers (nq = 9), the reference for locked-joint tests."""
    return Robot.from_example("panda", "panda_hand")


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_example("ur5", "tool0")


@pytest.fixture(scope="module")
def planar5() -> Robot:
    urdf = planar_arm_urdf(5, lengths=FIVE_LENGTHS, masses=FIVE_MASSES)
    return Robot.from_urdf(urdf, "ee", gravity=(0.0, -G, 0.0))


@pytest.fixture(scope="module")
def arms(panda: Robot, ur5: Robot, planar5: Robot) -> dict[str, Robot]:
    return {"panda": panda, "ur5": ur5, "planar5": planar5}


ARM_NAMES = ["panda", "ur5", "planar5"]


# ---------------------------------------------------------------------- references
def paper_D(q: np.ndarray) -> np.ndarray:
    c2 = np.cos(q[1])
    l2 = L_ARM**2
    return np.array(
        [
            [M2 * l2 * (1 + 2 * c2) + (M1 + M2) * l2, M2 * l2 * (1 + c2)],
            [M2 * l2 * (1 + c2), M2 * l2],
        ]
    )


def paper_H(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    c1, s2, c12 = np.cos(q[0]), np.sin(q[1]), np.cos(q[0] + q[1])
    l2 = L_ARM**2
    return np.array(
        [
            -M2 * l2 * s2 * qd[1] ** 2
            - 2 * M2 * l2 * s2 * qd[0] * qd[1]
            + M2 * L_ARM * G * c12
            + (M1 + M2) * L_ARM * G * c1,
            M2 * l2 * s2 * qd[0] ** 2 + M2 * L_ARM * G * c12,
        ]
    )


def paper_J(q: np.ndarray) -> np.ndarray:
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array(
        [
            [-L_ARM * s1 - L_ARM * s12, -L_ARM * s12],
            [L_ARM * c1 + L_ARM * c12, L_ARM * c12],
        ]
    )


def paper_tip(q: np.ndarray) -> np.ndarray:
    return L_ARM * np.array(
        [np.cos(q[0]) + np.cos(q[0] + q[1]), np.sin(q[0]) + np.sin(q[0] + q[1])]
    )


def planar_states(seed: int, n: int = N_CLOSED_FORM_STATES) -> Iterator[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3.0, 3.0, 2)


def pose_function(robot: Robot) -> Callable[[np.ndarray], pin.SE3]:
    """End-effector pose by plain Pinocchio forward kinematics on a private Data."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.ee_frame)

    def pose(q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(model, data, q)
        return pin.SE3(data.oMf[fid])

    return pose


def fd_jacobian(robot: Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """LOCAL_WORLD_ALIGNED Jacobian by central differences of the pose (pin.integrate)."""
    model = robot.model
    pose = pose_function(robot)
    J = np.zeros((6, model.nv))
    for i in range(model.nv):
        e = np.zeros(model.nv)
        e[i] = h
        plus, minus = pose(pin.integrate(model, q, e)), pose(pin.integrate(model, q, -e))
        J[:3, i] = (plus.translation - minus.translation) / (2 * h)
        J[3:, i] = pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)
    return J


def _fd_classical_acceleration(robot: Robot, q: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
    model = robot.model
    pose = pose_function(robot)

    def at(t: float) -> pin.SE3:
        return pose(pin.integrate(model, q, t * v))

    m2, m1, m0, p1, p2 = (at(k * h) for k in (-2, -1, 0, 1, 2))
    lin = (p1.translation - 2 * m0.translation + m1.translation) / h**2
    omega_plus = pin.log3(p2.rotation @ m0.rotation.T) / (2 * h)  # omega(+h)
    omega_minus = pin.log3(m0.rotation @ m2.rotation.T) / (2 * h)  # omega(-h)
    ang = (omega_plus - omega_minus) / (2 * h)
    return np.concatenate([lin, ang])


def fd_classical_acceleration(
    robot: Robot, q: np.ndarray, v: np.ndarray, h: float = 1e-3
) -> np.ndarray:
    """Classical acceleration ``[pddot; omegadot]`` along ``q(t) = integrate(q, t v)``.

    Along that curve ``qdd = 0``, so this is the drift ``Jdot_E qd``. Linear part: second
    central difference of the position. Angular part: the world angular velocity at
    ``t = +-h`` from central differences of the rotation (``log3(R(t+h) R(t-h)^T) / 2h``),
    differentiated again. Both are O(h^2); one Richardson step makes them O(h^4).
    """
    coarse = _fd_classical_acceleration(robot, q, v, 2 * h)
    fine = _fd_classical_acceleration(robot, q, v, h)
    return (4 * fine - coarse) / 3


def random_state(robot: Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return robot.random_configuration(rng), rng.uniform(-1.5, 1.5, robot.nv)


# ---------------------------------------------------------------------- paper's arm
def test_planar_mass_matrix_matches_paper(planar: Robot) -> None:
    state = planar.create_state()
    for q, qd in planar_states(1):
        state.update(q, qd)
        np.testing.assert_allclose(state.D, paper_D(q), rtol=0, atol=1e-10)


def test_planar_nonlinear_torques_match_paper(planar: Robot) -> None:
    state = planar.create_state()
    for q, qd in planar_states(2):
        state.update(q, qd)
        np.testing.assert_allclose(state.H, paper_H(q, qd), rtol=0, atol=1e-10)


def test_planar_workspace_jacobian_matches_paper(planar: Robot) -> None:
    state = planar.create_state()
    for q, qd in planar_states(3):
        state.update(q, qd)
        np.testing.assert_allclose(state.J_E, paper_J(q), rtol=0, atol=1e-10)


def test_planar_tip_position_matches_paper(planar: Robot) -> None:
    state = planar.create_state()
    for q, qd in planar_states(4):
        state.update(q, qd)
        np.testing.assert_allclose(state.position[:2], paper_tip(q), rtol=0, atol=1e-10)
        assert state.position[2] == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------------- any arm
@pytest.mark.parametrize("arm", ARM_NAMES)
def test_jacobian_matches_finite_differences(arms: dict[str, Robot], arm: str) -> None:
    robot = arms[arm]
    rng = np.random.default_rng(10)
    state = robot.create_state()
    for _ in range(8):
        q, v = random_state(robot, rng)
        state.update(q, v)
        np.testing.assert_allclose(state.J6, fd_jacobian(robot, q), rtol=0, atol=1e-8)


@pytest.mark.parametrize("arm", ARM_NAMES)
def test_drift_is_classical_acceleration_by_finite_differences(
    arms: dict[str, Robot], arm: str
) -> None:
    robot = arms[arm]
    rng = np.random.default_rng(11)
    state = robot.create_state()
    for _ in range(8):
        q, v = random_state(robot, rng)
        state.update(q, v)
        expected = fd_classical_acceleration(robot, q, v)
        np.testing.assert_allclose(state.drift6, expected, rtol=0, atol=1e-8)


@pytest.mark.parametrize("arm", ARM_NAMES)
def test_fd_reference_tells_spatial_from_classical_acceleration(
    arms: dict[str, Robot], arm: str
) -> None:
    """The spatial acceleration's linear part (no ``omega x v`` term) fails the FD check,
    so the drift test above really discriminates classical from spatial acceleration."""
    robot = arms[arm]
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.ee_frame)
    rng = np.random.default_rng(12)
    q, v = random_state(robot, rng)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    spatial = pin.getFrameAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
    gap = np.linalg.norm(spatial[:3] - fd_classical_acceleration(robot, q, v)[:3])
    assert gap > 1e-2, f"spatial and classical accelerations coincide (gap {gap:.2e})"


@pytest.mark.parametrize("arm", ARM_NAMES)
def test_inverse_dynamics_matches_rnea(arms: dict[str, Robot], arm: str) -> None:
    robot = arms[arm]
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(13)
    state = robot.create_state()
    for _ in range(20):
        q, v = random_state(robot, rng)
        qdd = rng.uniform(-3.0, 3.0, robot.nv)
        state.update(q, v)
        np.testing.assert_allclose(
            state.D @ qdd + state.H, pin.rnea(model, data, q, v, qdd), rtol=1e-12, atol=1e-10
        )


@pytest.mark.parametrize("arm", ARM_NAMES)
def test_mass_matrix_is_symmetric_positive_definite(arms: dict[str, Robot], arm: str) -> None:
    robot = arms[arm]
    rng = np.random.default_rng(14)
    state = robot.create_state()
    for _ in range(20):
        q, v = random_state(robot, rng)
        state.update(q, v)
        np.testing.assert_allclose(state.D, state.D.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(state.D).min() > 0.0


# ---------------------------------------------------------------------- workspace dynamics
def _check_workspace_dynamics(robot: Robot, q: np.ndarray, v: np.ndarray, qdd: np.ndarray) -> None:
    """``M nudot + V == J_E^-T (D qdd + H)`` with the right side from plain Pinocchio."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.ee_frame)
    rows = robot.workspace_rows
    state = robot.create_state().update(q, v)
    nudot = state.J_E @ qdd + state.drift
    wd = state.workspace_dynamics()
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[rows]
    tau = pin.rnea(model, data, q, v, qdd)
    expected = np.linalg.solve(J.T, tau)
    np.testing.assert_allclose(wd.M @ nudot + wd.V, expected, rtol=1e-9, atol=1e-9)


def test_workspace_dynamics_planar(planar: Robot) -> None:
    rng = np.random.default_rng(20)
    checked = 0
    for q, v in planar_states(21, n=60):
        if abs(np.sin(q[1])) < 0.1:  # J_E is singular at q2 = 0, pi
            continue
        _check_workspace_dynamics(planar, q, v, rng.uniform(-3.0, 3.0, 2))
        checked += 1
    assert checked > 40


def test_workspace_dynamics_ur5(ur5: Robot) -> None:
    rng = np.random.default_rng(22)
    state = ur5.create_state()
    checked = 0
    while checked < 15:
        q, v = random_state(ur5, rng)
        if np.linalg.cond(state.update(q, v).J_E) > 1e3:
            continue
        _check_workspace_dynamics(ur5, q, v, rng.uniform(-3.0, 3.0, 6))
        checked += 1


def test_workspace_dynamics_needs_square_jacobian(planar5: Robot) -> None:
    state = planar5.state_at(np.zeros(5))
    with pytest.raises(RobotModelError, match="square J_E"):
        state.workspace_dynamics()


# ---------------------------------------------------------------------- continuous joints
@pytest.fixture(scope="module")
def continuous3() -> Robot:
    urdf = planar_arm_urdf(3, lengths=[0.8, 0.6, 0.5], joint_type="continuous")
    return Robot.from_urdf(urdf, "ee", gravity=(0.0, -G, 0.0))


def test_continuous_joints_sizes(continuous3: Robot) -> None:
    assert (continuous3.nq, continuous3.nv) == (6, 3)


def test_continuous_joints_update_gives_closed_form_tip(continuous3: Robot) -> None:
    rng = np.random.default_rng(30)
    state = continuous3.create_state()
    lengths = np.array([0.8, 0.6, 0.5])
    for _ in range(20):
        angles = rng.uniform(-np.pi, np.pi, 3)
        q = pin.integrate(continuous3.model, pin.neutral(continuous3.model), angles)
        state.update(q, rng.uniform(-2.0, 2.0, 3))
        cum = np.cumsum(angles)
        tip = np.array([lengths @ np.cos(cum), lengths @ np.sin(cum), 0.0])
        np.testing.assert_allclose(state.position, tip, rtol=0, atol=1e-12)


def test_continuous_joints_jacobian_matches_finite_differences(continuous3: Robot) -> None:
    rng = np.random.default_rng(31)
    state = continuous3.create_state()
    for _ in range(10):
        q, v = random_state(continuous3, rng)
        state.update(q, v)
        np.testing.assert_allclose(state.J6, fd_jacobian(continuous3, q), rtol=0, atol=1e-8)


def test_single_joint_arm_jacobian_matches_closed_form() -> None:
    """nv = 1 (also what locking all joints but one gives): J6 is still 6 x 1."""
    robot = Robot.from_urdf(planar_arm_urdf(1, lengths=0.8), "ee")
    for q1 in np.random.default_rng(32).uniform(-np.pi, np.pi, 10):
        J = robot.state_at([q1]).J6
        expected = np.array([[-0.8 * np.sin(q1)], [0.8 * np.cos(q1)], [0], [0], [0], [1]])
        np.testing.assert_allclose(J, expected, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------- errors
def test_missing_file_raises() -> None:
    with pytest.raises(URDFNotFoundError, match=r"does not exist"):
        Robot.from_urdf(ROOT / "urdf" / "no_such_robot.urdf", "ee")


@pytest.mark.parametrize(
    "text",
    [
        "<robot name='broken'><link name='a'>",  # unterminated XML
        "<robot name='empty'></robot>",  # valid XML, no links
    ],
)
def test_malformed_urdf_string_raises(text: str) -> None:
    with pytest.raises(URDFParseError, match=r"could not parse the URDF string"):
        Robot.from_urdf(text, "ee")


def test_malformed_urdf_file_raises(tmp_path: Path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='broken'><link name='a'>< not xml")
    with pytest.raises(URDFParseError, match=r"could not parse URDF file .*broken\.urdf"):
        Robot.from_urdf(path, "ee")


def test_unknown_frame_lists_close_names() -> None:
    with pytest.raises(FrameNotFoundError, match=r"'ee_lnk'.*closest frame names: \[.*'ee'"):
        Robot.from_urdf(PLANAR_2DOF, "ee_lnk")


def test_unknown_example_robot_lists_close_names() -> None:
    with pytest.raises(URDFNotFoundError, match=r"'pandaa'.*closest names: \[.*'panda'"):
        Robot.from_example("pandaa")


def test_free_flyer_model_raises() -> None:
    model = pin.buildModelFromXML(PLANAR_2DOF.read_text(), pin.JointModelFreeFlyer())
    with pytest.raises(FloatingBaseError, match=r"JointModelFreeFlyer.*fixed-base"):
        Robot.from_model(model, "ee")


FLOATING_URDF = """<robot name="floater">
  <link name="world"/>
  <link name="body">
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="float" type="floating"><parent link="world"/><child link="body"/></joint>
</robot>"""


def test_floating_joint_urdf_raises() -> None:
    model = pin.buildModelFromXML(FLOATING_URDF)
    if model.joints[model.getJointId("float")].shortname() != "JointModelFreeFlyer":
        pytest.skip("this Pinocchio does not parse URDF floating joints as free-flyers")
    with pytest.raises(FloatingBaseError, match=r"joint 'float' is a JointModelFreeFlyer"):
        Robot.from_urdf(FLOATING_URDF, "body")


@pytest.mark.parametrize(
    ("q", "v", "match"),
    [
        (np.zeros(3), np.zeros(2), r"q must have shape \(2,\), got shape \(3,\)"),
        (np.zeros((2, 1)), np.zeros(2), r"q must have shape \(2,\), got shape \(2, 1\)"),
        (np.zeros(2), np.zeros(1), r"v must have shape \(2,\), got shape \(1,\)"),
    ],
)
def test_wrong_shapes_raise(planar: Robot, q: np.ndarray, v: np.ndarray, match: str) -> None:
    with pytest.raises(ShapeError, match=match):
        planar.create_state().update(q, v)


@pytest.mark.parametrize(
    ("q", "v", "match"),
    [
        ([0.0, np.nan], [0.0, 0.0], r"q contains a non-finite value .* at index 1"),
        ([np.inf, 0.0], [0.0, 0.0], r"q contains a non-finite value .* at index 0"),
        ([0.0, 0.0], [0.0, -np.inf], r"v contains a non-finite value .* at index 1"),
    ],
)
def test_non_finite_inputs_raise(planar: Robot, q: list[float], v: list[float], match: str) -> None:
    with pytest.raises(NonFiniteError, match=match):
        planar.create_state().update(q, v)


@pytest.mark.parametrize("workspace", ["xw", "xx", "", ["x", "qz"]])
def test_bad_workspace_raises(workspace: str | list[str]) -> None:
    with pytest.raises(RobotModelError, match=r"workspace"):
        Robot.from_urdf(PLANAR_2DOF, "ee", workspace=workspace)


def test_unknown_locked_joint_raises() -> None:
    with pytest.raises(FrameNotFoundError, match=r"locked joint 'joint3'.*\['joint2', 'joint1'\]"):
        Robot.from_urdf(PLANAR_2DOF, "ee", locked_joints=["joint3"])


# ---------------------------------------------------------------------- locked joints
def test_locked_joint_mapping_planar_matches_closed_form() -> None:
    robot = Robot.from_urdf(PLANAR_2DOF, "ee", locked_joints={"joint2": 0.7})
    assert robot.nq == 1
    for q1 in np.random.default_rng(40).uniform(-np.pi, np.pi, 20):
        position = robot.state_at([q1]).position
        np.testing.assert_allclose(position[:2], paper_tip(np.array([q1, 0.7])), atol=1e-12)


def test_locked_joint_mapping_panda_matches_full_model(panda_full: Robot) -> None:
    locked = {"panda_joint4": -1.9, "panda_finger_joint1": 0.02, "panda_finger_joint2": 0.01}
    reduced = Robot.from_example("panda", "panda_hand", locked_joints=locked)
    full_model = panda_full.model
    full_pose = pose_function(panda_full)
    rng = np.random.default_rng(41)
    for _ in range(10):
        q_red = reduced.random_configuration(rng)
        q_full = np.zeros(full_model.nq)
        for jid in range(1, full_model.njoints):
            name = full_model.names[jid]
            iq = full_model.joints[jid].idx_q
            if name in locked:
                q_full[iq] = locked[name]
            else:
                red_joint = reduced.model.joints[reduced.model.getJointId(name)]
                q_full[iq] = q_red[red_joint.idx_q]
        state = reduced.state_at(q_red)
        expected = full_pose(q_full)
        np.testing.assert_allclose(state.position, expected.translation, atol=1e-12)
        np.testing.assert_allclose(state.rotation, expected.rotation, atol=1e-12)


# ---------------------------------------------------------------------- geometry
def test_panda_collision_geometry_loads(panda: Robot) -> None:
    assert panda.geometry_model("collision").ngeoms > 0


def test_panda_collision_geometry_is_cached(panda: Robot) -> None:
    assert panda.geometry_model("collision") is panda.geometry_model("collision")


def test_geometry_from_bare_model_raises() -> None:
    robot = Robot.from_model(pin.buildModelFromUrdf(str(PLANAR_2DOF)), "ee")
    with pytest.raises(RobotModelError, match=r"built from a pinocchio\.Model"):
        robot.geometry_model("collision")


# ---------------------------------------------------------------------- with_scaled_inertias
def test_scaled_inertias_scale_the_dynamics_and_keep_the_kinematics() -> None:
    # D(q) and the gravity torque are linear in the link inertias (mass, first moment m c,
    # rotational inertia): scaling the density by s scales both by s, the kinematics stay
    urdf = ROOT / "motionforce" / "data" / "spatial_6dof.urdf"
    robot = Robot.from_urdf(urdf, "tool", gravity=(0.0, 0.0, -9.81))
    heavy = robot.with_scaled_inertias(1.2)
    rng = np.random.default_rng(7)
    q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
    a, b = robot.state_at(q, v), heavy.state_at(q, v)
    np.testing.assert_allclose(b.D, 1.2 * a.D, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b.H, 1.2 * a.H, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(b.J6, a.J6)
    for i in range(1, robot.model.njoints):
        np.testing.assert_array_equal(heavy.model.inertias[i].lever, robot.model.inertias[i].lever)
    assert heavy.joint_names == robot.joint_names and heavy.ee_frame == robot.ee_frame
    assert heavy.workspace == robot.workspace and "x1.2" in heavy.name
    np.testing.assert_array_equal(robot.state_at(q, v).D, a.D)  # the original is untouched


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf"), "2", True])
def test_scaled_inertias_reject_a_bad_scale(scale: object) -> None:
    robot = Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xy")
    with pytest.raises(RobotModelError, match=r"scale must be a finite number > 0.*e\.g\."):
        robot.with_scaled_inertias(scale)  # type: ignore[arg-type]
