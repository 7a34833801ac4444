"""The generated MJCF against Pinocchio (dynamics) and against closed forms (geometry)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from motionforce import Robot
from motionforce.constraints import (
    Cylinder,
    FlatFaceOnPlane,
    FunctionConstraint,
    Moving,
    Plane,
    Rotation,
    Sphere,
)
from motionforce.errors import PlantModelError, PlantOptionError
from motionforce.plants.contact import ContactSettings, HeightField, ToolFace, ToolSphere
from motionforce.plants.mjcf import EE_SITE, TOOL_GEOM, JointMap, build_mjcf

mujoco = pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parents[1]
PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


def _robot(name: str) -> Robot:
    if name == "ur5":
        return Robot.from_example("ur5", "tool0")
    if name == "panda":
        return Robot.from_example("panda", "panda_hand", locked_joints=PANDA_FINGERS)
    return Robot.from_urdf(ROOT / "urdf" / "planar_2dof.urdf", "ee", workspace="xy")


def _compile(xml: str) -> tuple[object, object]:
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("name", ["ur5", "panda", "planar"])
def test_mujoco_and_pinocchio_agree_on_the_dynamics_and_kinematics(name: str) -> None:
    robot = _robot(name)
    m, d = _compile(build_mjcf(robot).xml)
    assert m.nv == robot.nv
    site = m.site(EE_SITE).id
    rng = np.random.default_rng(12)
    M = np.zeros((m.nv, m.nv))
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(10):
        q = robot.random_configuration(rng)
        v = rng.uniform(-2.0, 2.0, robot.nv)
        d.qpos[:] = q
        d.qvel[:] = v
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        mujoco.mj_jacSite(m, d, jp, jr, site)
        st = robot.state_at(q, v)
        assert _rel(M, st.D) < 1e-9
        assert _rel(d.qfrc_bias, st.H) < 1e-9
        assert np.max(np.abs(d.site_xpos[site] - st.position)) < 1e-9 * max(
            1.0, float(np.linalg.norm(st.position))
        )
        assert np.max(np.abs(d.site_xmat[site].reshape(3, 3) - st.rotation)) < 1e-9
        assert _rel(np.vstack([jp, jr]), st.J6) < 1e-9


def test_an_unbounded_joint_maps_cos_sin_to_one_angle() -> None:
    jm = JointMap(nq=3, nv=2, unbounded=((1, 1),))
    q = np.array([0.3, math.cos(2.5), math.sin(2.5)])
    qpos = jm.to_mujoco(q)
    assert qpos == pytest.approx([0.3, 2.5], abs=1e-15)
    assert jm.to_pinocchio(qpos) == pytest.approx(q, abs=1e-15)


def _tool_distance(xml: str, robot: Robot, q: np.ndarray, surface: str = "mf_surface_0") -> float:
    m, d = _compile(xml)
    d.qpos[: robot.nv] = q
    mujoco.mj_forward(m, d)
    fromto = np.zeros(6)
    return float(
        mujoco.mj_geomDistance(m, d, m.geom(TOOL_GEOM).id, m.geom(surface).id, 1.0, fromto)
    )


@pytest.mark.parametrize(
    "make",
    [
        lambda p: Plane(p + np.array([0.0, 0.0, -0.01]), (0.2, -0.1, 1.0)),
        lambda p: Sphere(p + np.array([0.05, 0.0, -0.3]), 0.3),
        lambda p: Cylinder(p + np.array([0.0, 0.0, -0.25]), (1.0, 0.3, 0.0), 0.25),
    ],
    ids=["plane", "sphere", "cylinder"],
)
def test_the_tool_sphere_touches_the_geom_where_h_is_zero(make: object) -> None:
    # the MuJoCo distance between the tool sphere and the surface geom is h (the constraint
    # on the tool centre) for these surfaces: h = 0 is the tool touching the geom
    robot = _robot("panda")
    p = robot.state_at(robot.q_ref).position
    c = make(p)  # type: ignore[operator]
    xml = build_mjcf(robot, c, ToolSphere(0.015)).xml
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = robot.q_ref + rng.uniform(-0.05, 0.05, robot.nv)
        h = float(c.value(robot.state_at(q).placement)[0])
        assert abs(h) < 0.05
        assert _tool_distance(xml, robot, q) == pytest.approx(h, abs=1e-9)


def test_a_box_surface_has_its_top_face_at_the_plane() -> None:
    robot = _robot("panda")
    p = robot.state_at(robot.q_ref).position
    c = Plane(p + np.array([0.0, 0.0, -0.004]), (0.0, 0.1, 1.0))
    xml = build_mjcf(robot, c, ToolSphere(0.01), surface_shape="box").xml
    h = float(c.value(robot.state_at(robot.q_ref).placement)[0])
    assert _tool_distance(xml, robot, robot.q_ref) == pytest.approx(h, abs=1e-9)


def test_a_flat_face_lies_on_the_plane_where_h_is_zero() -> None:
    robot = _robot("ur5")
    q = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])
    p = robot.state_at(q).position
    c = FlatFaceOnPlane(p + np.array([0.0, 0.0, -0.003]), (0.0, 0.0, 1.0))
    xml = build_mjcf(robot, c, ToolFace(0.02, 0.03, 0.005), surface_shape="box").xml
    # tool axis z points down here: the face is 3 mm above the plane
    assert _tool_distance(xml, robot, q) == pytest.approx(0.003, abs=1e-9)


def test_a_moving_surface_body_follows_the_motion() -> None:
    from motionforce.plants.mujoco import MujocoPlant

    robot = _robot("panda")
    p = robot.state_at(robot.q_ref).position
    motion = Rotation((0.3, 0.0, 1.0), (0.1, 0.2, 0.0), 0.7)
    c = Moving(Plane(p, (0.0, 0.0, 1.0)), motion)
    plant = MujocoPlant(robot, c)
    for t in (0.0, 0.4, 1.3):
        plant.set_state(robot.q_ref, np.zeros(robot.nv), t)
        body = plant.data.body("mf_surface")
        M = motion.placement(t)
        assert np.asarray(body.xpos) == pytest.approx(np.asarray(M.translation), abs=1e-12)
        assert np.asarray(body.xmat).reshape(3, 3) == pytest.approx(
            np.asarray(M.rotation), abs=1e-12
        )
        # the body's velocity is the motion's twist (world axes, at the frame origin)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(plant.model, plant.data, mujoco.mjtObj.mjOBJ_BODY, body.id, vel, 0)
        twist = motion.velocity(t)
        assert vel[3:] == pytest.approx(twist[:3], abs=1e-12)
        assert vel[:3] == pytest.approx(twist[3:], abs=1e-12)


def test_the_height_field_is_the_rolling_ball_offset_of_a_tilted_floor() -> None:
    # z = a x + b y + c: the solid a sphere of radius r centred on it touches is the floor
    # lowered by r sqrt(1 + a^2 + b^2) (closed form); MuJoCo's ray must hit it there
    a, b, c0, r = 0.2, -0.1, 0.3, 0.015
    hf = HeightField(lambda x, y: a * x + b * y + c0, (0.2, 0.6), (-0.2, 0.1), 2e-3)
    x, y, top = hf.solid_top(r)
    X, Y = np.meshgrid(x, y)
    exact = a * X + b * Y + c0 - r * math.sqrt(1 + a * a + b * b)
    assert np.max(np.abs(top - exact)) < 1e-9
    floor = FunctionConstraint(
        lambda pl, t: pl.translation[2] - (a * pl.translation[0] + b * pl.translation[1] + c0),
        1,
        stationary=True,
    )
    robot = _robot("panda")
    m, d = _compile(build_mjcf(robot, floor, ToolSphere(r), heightfield=hf).xml)
    mujoco.mj_forward(m, d)
    for px, py in ((0.3, -0.1), (0.5, 0.05), (0.41, -0.17)):
        geomid = np.zeros(1, dtype=np.int32)
        dist = mujoco.mj_ray(
            m, d, np.array([px, py, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid
        )
        expected = a * px + b * py + c0 - r * math.sqrt(1 + a * a + b * b)
        assert 2.0 - dist == pytest.approx(expected, abs=5e-6)


def test_a_symbolic_height_surface_gives_the_same_height_field_as_the_function_one() -> None:
    # the same floor written as a CasADi expression: the generated MJCF is identical
    pytest.importorskip("casadi")
    from motionforce.constraints import SymbolicConstraint

    a, b, c0 = 0.2, -0.1, 0.3
    hf = HeightField(lambda x, y: a * x + b * y + c0, (0.2, 0.6), (-0.2, 0.1), 2e-3)
    numeric = FunctionConstraint(
        lambda pl, t: pl.translation[2] - (a * pl.translation[0] + b * pl.translation[1] + c0),
        1,
        stationary=True,
    )
    symbolic = SymbolicConstraint(lambda p, R, t: p[2] - (a * p[0] + b * p[1] + c0))
    robot = _robot("panda")
    xml_numeric = build_mjcf(robot, numeric, ToolSphere(0.015), heightfield=hf).xml
    xml_symbolic = build_mjcf(robot, symbolic, ToolSphere(0.015), heightfield=hf).xml
    assert xml_symbolic == xml_numeric


def test_a_height_field_that_is_not_the_constraint_is_refused() -> None:
    floor = FunctionConstraint(lambda pl, t: pl.translation[2] - 0.3, 1, stationary=True)
    hf = HeightField(lambda x, y: 0.31 + 0 * x, (0.0, 0.1), (0.0, 0.1), 1e-2)
    with pytest.raises(PlantModelError, match="not the height field"):
        build_mjcf(_robot("panda"), floor, heightfield=hf)


def test_a_function_constraint_without_a_height_field_is_refused() -> None:
    floor = FunctionConstraint(lambda pl, t: pl.translation[2] - 0.3, 1, stationary=True)
    with pytest.raises(PlantModelError, match="HeightField"):
        build_mjcf(_robot("panda"), floor)


def test_a_concave_surface_is_refused() -> None:
    with pytest.raises(PlantModelError, match="outside"):
        build_mjcf(_robot("panda"), Sphere((0, 0, 0), 1.0, side="inside"))


def test_orientation_rows_need_a_flat_tool_face() -> None:
    with pytest.raises(PlantModelError, match="ToolFace"):
        build_mjcf(_robot("ur5"), FlatFaceOnPlane((0, 0, 0), (0, 0, 1)), ToolSphere(0.01))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"timestep": 0.0}, "timestep"),
        ({"integrator": "rk4"}, "integrator"),
        ({"surface_shape": "disc"}, "surface_shape"),
    ],
)
def test_bad_model_options_are_refused(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(PlantOptionError, match=match):
        build_mjcf(_robot("planar"), None, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"solref": (-0.002, 1.0)}, "solref"),
        ({"solimp": (0.99, 1.5, 0.001, 0.5, 2.0)}, "solimp"),
        ({"friction": -0.1}, "friction"),
        ({"solreffriction": (0.0, 1.0)}, "solreffriction"),
        ({"cone": "round"}, "cone"),
    ],
)
def test_bad_contact_settings_are_refused(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(PlantOptionError, match=match):
        ContactSettings(**kwargs)  # type: ignore[arg-type]


def test_condim_follows_the_friction() -> None:
    assert ContactSettings().condim == 1
    assert ContactSettings(friction=0.1).condim == 3
    assert ContactSettings(friction=0.1, torsional=0.01).condim == 4


def test_the_end_effector_site_is_the_pinocchio_frame_even_with_offsets() -> None:
    robot = _robot("ur5")
    m, d = _compile(build_mjcf(robot).xml)
    q = robot.random_configuration(np.random.default_rng(5))
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    M = pin.SE3(robot.state_at(q).placement)
    site = m.site("tool0")  # every Pinocchio frame is a site
    assert np.asarray(d.site_xpos[site.id]) == pytest.approx(np.asarray(M.translation), abs=1e-12)


def test_a_circle_of_a_planar_arm_is_a_capsule_at_the_tool_offset() -> None:
    from motionforce.constraints import Circle

    robot = _robot("planar")
    q = np.array([0.3, 0.8])
    p = robot.state_at(q).position
    u = np.array([0.6, -0.8])
    centre = p[:2] + 0.4 * u
    for radius in (0.4, 0.37):  # the tool centre on the circle, then 3 cm outside it
        c = Circle(centre, radius, plane="xy", side="outside")
        xml = build_mjcf(robot, c, ToolSphere(0.02)).xml
        expected = float(np.linalg.norm(p[:2] - centre)) - radius  # closed form
        assert _tool_distance(xml, robot, q) == pytest.approx(expected, abs=1e-9)
