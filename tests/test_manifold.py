"""The constraint manifold of Section 3: partition, g(q1, t), J_g, gbar, drift, projectors.

Every property is checked against a reference built here, independently of
``motionforce.manifold``: forward kinematics with a private ``pinocchio.Data``, finite
differences (FD) in configuration (``pinocchio.integrate``) and in time, closed forms
(the paper's planar example of Section 5), and the paper's formula ``J (J'J)^-1 J'``.

Scenarios (built once per module): (a) the paper's planar arm on the circle
``x^2 + y^2 = 1``; (b) the UR5 on a tilted plane; (c) the Panda on a sphere; (d) the Panda
with a flat face on a plane (m = 3); (e) the UR5 on a plane oscillating
``0.05 sin(2 t)`` along its normal; (f) the UR5 on a user sine-wave floor
``z = z0 + a sin(k x)`` (FunctionConstraint); plus the Panda on a plane, where ``J'J`` is
singular (7-DOF arm, redundant).

Error budget of the references (double precision, ``eps = 2.2e-16``; positions, lengths
and joint angles of order 1, so ``|h^(n)| ~ 1`` in configuration and time):

* ``A = dh/dq`` by the 5-point stencil with step ``DQ = 1e-3``: truncation
  ``DQ^4 |h^(5)| / 30 ~ 3e-14``, round-off ``1.5 eps |p| / DQ ~ 3e-13`` (FK positions
  ``|p| ~ 1`` m), so ``TOL_A = 1e-11`` relative to ``|A|`` (also for ``A J_g``: ~1e-12
  relative, as the paper's identity allows at this FD accuracy) leaves a 30x margin.
* ``grad g`` and ``dg/dt`` by the 5-point stencil on ``solve`` with step ``DQ``: the
  solves stop at ``|h| <= 1e-13`` (Newton is quadratic, so usually ~1e-16), an error of
  ``~1e-13 / |A2|`` in ``q2``, amplified by ``1.5 / DQ``: ``~2e-10``; ``TOL_G = 2e-9``.
* Trajectories: RK4 with ``DT = 2e-3`` over 0.5 s; the global RK4 error is
  ``~ DT^4 ~ 1e-11`` per unit of the fifth derivative, far below ``TOL_H = 1e-9``. The
  time FD use the samples themselves (step ``DT``): the round-off of ``h`` (~1e-15) gives
  ``~1e-15 / DT ~ 5e-13`` in ``hdot`` and ``4e-15 / DT^2 ~ 1e-9`` in ``hddot``; an error
  ``e(t)`` of the trajectory that is smooth (RK4's is) contributes its own derivatives.
  At the other extreme, a non-smooth error as large as ``TOL_H`` would give
  ``TOL_H / DT = 5e-7`` and ``4 TOL_H / DT^2 = 1e-3``. ``TOL_HD = 1e-7`` and
  ``TOL_HDD = 1e-4`` sit between the two; the negative controls show that a missing
  ``accel_drift`` or ``gbar`` violates them (``gamma`` ~ 1e-2 m/s^2, ``h_t`` ~ 1e-1 m/s).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from motionforce.constraints import (
    Circle,
    FlatFaceOnPlane,
    FunctionConstraint,
    Moving,
    Oscillation,
    Plane,
    Sphere,
    Stack,
)
from motionforce.constraints.base import Constraint
from motionforce.errors import (
    ConstraintError,
    ConstraintOutputError,
    ConvergenceError,
    FrameNotFoundError,
    MotionForceError,
    NonFiniteError,
    PartitionError,
    SingularPartitionError,
)
from motionforce.manifold import (
    ConstraintManifold,
    ManifoldState,
    Partition,
    choose_partition,
    projectors_from_motion_jacobian,
)
from motionforce.robot import Robot

ROOT = Path(__file__).resolve().parents[1]
PLANAR_URDF = ROOT / "urdf" / "planar_2dof.urdf"
PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

# finite-difference steps and tolerances (see the module docstring for the error budget)
DQ = 1e-3
TOL_A = 1e-11
TOL_G = 2e-9
TOL_SOLVE = 1e-12
DT = 2e-3
T_END = 0.5
TOL_H = 1e-9
TOL_HD = 1e-7
TOL_HDD = 1e-4
TOL_PROJ = 1e-12  # algebraic identities of the projectors
TOL_PROJ_REF = 1e-9  # projectors against references built from FD of h (TOL_A, amplified)

# 5-point stencil: (offset in steps, weight of f in step * f')
STENCIL5 = ((-2.0, 1.0 / 12.0), (-1.0, -8.0 / 12.0), (1.0, 8.0 / 12.0), (2.0, -1.0 / 12.0))

# the UR5's reference posture (all zeros) is a stretched, singular arm: use a bent one
UR5_Q = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.3])


# ---------------------------------------------------------------------- references
_DATA: dict[int, pin.Data] = {}


def _data(robot: Robot) -> pin.Data:
    key = id(robot.model)
    if key not in _DATA:
        _DATA[key] = robot.model.createData()
    return _DATA[key]


def fk(robot: Robot, q: np.ndarray) -> pin.SE3:
    """End-effector placement by pinocchio, with a Data private to the tests."""
    data = _data(robot)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateFramePlacement(robot.model, data, robot.ee_frame_id)
    return pin.SE3(data.oMf[robot.ee_frame_id])


def jacobian_E(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Workspace rows of the LOCAL_WORLD_ALIGNED frame Jacobian, by pinocchio."""
    J6 = pin.computeFrameJacobian(robot.model, _data(robot), q, robot.ee_frame_id, LWA)
    return np.reshape(J6, (6, robot.nv))[robot.workspace_rows]


def moved(placement: pin.SE3, twist: np.ndarray, s: float) -> pin.SE3:
    """The placement after ``s`` along a LOCAL_WORLD_ALIGNED twist (see constraints.base)."""
    return pin.SE3(
        pin.exp3(s * twist[3:]) @ placement.rotation, placement.translation + s * twist[:3]
    )


@dataclass(frozen=True)
class Scenario:
    name: str
    robot: Robot
    constraint: Constraint
    q0: np.ndarray  # on the manifold at t0 (from ConstraintManifold.project)
    t0: float
    jtj_invertible: bool  # False for the redundant Panda

    def manifold(self, **options: Any) -> ConstraintManifold:
        return ConstraintManifold(self.robot, self.constraint, **options)

    def h(self, q: np.ndarray, t: float) -> np.ndarray:
        """``h(f(q), t)``: the constraint's value at the pinocchio FK pose."""
        return np.asarray(self.constraint.value(fk(self.robot, q), t), dtype=float)


def fd_A(sc: Scenario, q: np.ndarray, t: float) -> np.ndarray:
    """``dh/dq`` (m x nv) by the 5-point stencil along each joint (pin.integrate)."""
    nv = sc.robot.nv
    cols = []
    for j in range(nv):
        e = np.zeros(nv)
        e[j] = DQ
        col = sum(c * sc.h(pin.integrate(sc.robot.model, q, k * e), t) for k, c in STENCIL5)
        cols.append(np.asarray(col) / DQ)
    return np.column_stack(cols)


def fd_G_w(sc: Scenario, q: np.ndarray, t: float) -> np.ndarray:
    """Workspace columns of ``dh/dchi`` by the 5-point stencil along unit twists."""
    M = fk(sc.robot, q)
    cols = []
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        col = sum(c * sc.constraint.value(moved(M, e, k * DQ), t) for k, c in STENCIL5)
        cols.append(np.asarray(col) / DQ)
    return np.column_stack(cols)[:, sc.robot.workspace_rows]


def J_g_from_A(A: np.ndarray, part: Partition) -> np.ndarray:
    """``[I; -A2^-1 A1]`` in the model's joint order, from a reference ``A``."""
    ind, dep = list(part.independent), list(part.dependent)
    J_g = np.zeros((A.shape[1], len(ind)))
    J_g[ind, np.arange(len(ind))] = 1.0
    J_g[dep] = -np.linalg.solve(A[:, dep], A[:, ind])
    return J_g


def la(x: np.ndarray) -> float:
    """Euclidean / Frobenius norm."""
    return float(np.linalg.norm(x))


def svd_projector(J: np.ndarray, rank: int) -> np.ndarray:
    U = np.linalg.svd(J)[0]
    return U[:, :rank] @ U[:, :rank].T


def evaluate(
    sc: Scenario, man: ConstraintManifold, q: np.ndarray, v: np.ndarray, t: float
) -> ManifoldState:
    return man.evaluate(sc.robot.state_at(q, v), t)


# ---------------------------------------------------------------------- scenarios
@pytest.fixture(scope="module")
def robots() -> dict[str, Robot]:
    return {
        "panda": Robot.from_example("panda", "panda_hand", locked_joints=PANDA_FINGERS),
        "ur5": Robot.from_example("ur5", "tool0"),
        "planar": Robot.from_urdf(
            str(PLANAR_URDF), "ee", workspace="xy", gravity=(0.0, -9.81, 0.0)
        ),
    }


def _sine_floor(z0: float, a: float, k: float) -> Callable[[pin.SE3, float], np.ndarray]:
    def sine_floor(placement: pin.SE3, t: float) -> np.ndarray:
        x, _, z = placement.translation
        return np.array([z - z0 - a * math.sin(k * x)])

    return sine_floor


def _build(
    name: str, robot: Robot, constraint: Constraint, q_guess: np.ndarray, t0: float, inv: bool
) -> Scenario:
    q0, _ = ConstraintManifold(robot, constraint).project(q_guess, t0)
    assert robot.nq == robot.nv  # revolute joints only: RK4 below adds tangent vectors
    return Scenario(name, robot, constraint, q0, t0, inv)


@pytest.fixture(scope="module")
def scenarios(robots: dict[str, Robot]) -> dict[str, Scenario]:
    panda, ur5, planar = robots["panda"], robots["ur5"], robots["planar"]
    p_panda = fk(panda, panda.q_ref).translation
    p_ur5 = fk(ur5, UR5_Q).translation
    n_ur5 = np.array([0.1, 0.2, 1.0]) / np.linalg.norm([0.1, 0.2, 1.0])
    u_sph = np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0])
    z0 = p_ur5[2] - 0.01 - 0.03 * math.sin(5.0 * p_ur5[0])
    out = [
        _build("circle", planar, Circle(radius=1.0), np.array([0.3, -2.0]), 0.0, True),
        _build("ur5_plane", ur5, Plane(p_ur5 - 0.02 * n_ur5, n_ur5), UR5_Q, 0.0, True),
        _build("panda_sphere", panda, Sphere(p_panda - 0.3 * u_sph, 0.31), panda.q_ref, 0.0, False),
        _build(
            "panda_flat",
            panda,
            FlatFaceOnPlane(p_panda - (0.0, 0.0, 0.02), (0.1, -0.05, 1.0)),
            panda.q_ref,
            0.0,
            False,
        ),
        _build(
            "ur5_moving_plane",
            ur5,
            Moving(
                Plane(p_ur5 - (0.0, 0.0, 0.02), (0.0, 0.0, 1.0)),
                Oscillation((0.0, 0.0, 1.0), 0.05, 2.0),
            ),
            UR5_Q,
            0.3,
            True,
        ),
        _build(
            "ur5_sine_floor",
            ur5,
            FunctionConstraint(_sine_floor(z0, 0.03, 5.0), 1, stationary=True),
            UR5_Q,
            0.0,
            True,
        ),
        _build(
            "panda_plane",
            panda,
            Plane(p_panda - (0.0, 0.0, 0.02), (0.0, 0.0, 1.0)),
            panda.q_ref,
            0.0,
            False,
        ),
    ]
    return {sc.name: sc for sc in out}


SCENARIOS = [
    "circle",
    "ur5_plane",
    "panda_sphere",
    "panda_flat",
    "ur5_moving_plane",
    "ur5_sine_floor",
    "panda_plane",
]


@pytest.fixture(scope="module", params=SCENARIOS)
def sc(request: pytest.FixtureRequest, scenarios: dict[str, Scenario]) -> Scenario:
    return scenarios[request.param]


def _ms0(sc: Scenario, man: ConstraintManifold | None = None) -> ManifoldState:
    return evaluate(sc, man or sc.manifold(), sc.q0, np.zeros(sc.robot.nv), sc.t0)


# ---------------------------------------------------------------------- solve: q2 = g(q1, t)
def test_project_lands_on_surface(sc: Scenario) -> None:
    np.testing.assert_allclose(sc.h(sc.q0, sc.t0), 0.0, rtol=0, atol=TOL_SOLVE)


def test_solve_lands_on_surface(sc: Scenario) -> None:
    rng = np.random.default_rng(1)
    man = sc.manifold()
    q = sc.q0 + rng.uniform(-0.03, 0.03, sc.robot.nv)
    t = sc.t0 + 0.1
    q_on = man.solve(q, t)
    np.testing.assert_allclose(sc.h(q_on, t), 0.0, rtol=0, atol=TOL_SOLVE)


def test_solve_keeps_q1(sc: Scenario) -> None:
    rng = np.random.default_rng(2)
    man = sc.manifold()
    q = sc.q0 + rng.uniform(-0.03, 0.03, sc.robot.nv)
    q_on = man.solve(q, sc.t0)
    ind = list(man.partition.independent)
    np.testing.assert_array_equal(q_on[ind], q[ind])


# ---------------------------------------------------------------------- A, J_g, gbar
def test_A_matches_finite_differences(sc: Scenario) -> None:
    ms = _ms0(sc)
    A_ref = fd_A(sc, sc.q0, sc.t0)
    np.testing.assert_allclose(ms.A, A_ref, rtol=0, atol=TOL_A * np.linalg.norm(A_ref))


def test_A_times_J_g_is_zero(sc: Scenario) -> None:
    ms = _ms0(sc)
    A_ref = fd_A(sc, sc.q0, sc.t0)
    scale = np.linalg.norm(A_ref) * np.linalg.norm(ms.J_g)
    np.testing.assert_allclose(A_ref @ ms.J_g, 0.0, rtol=0, atol=TOL_A * scale)


def test_J_g_matches_finite_differences_of_solve(sc: Scenario) -> None:
    man = sc.manifold()
    ms = _ms0(sc, man)
    cols = []
    for i in ms.partition.independent:
        col = np.zeros(sc.robot.nv)
        for k, c in STENCIL5:
            q = sc.q0.copy()
            q[i] += k * DQ
            col += c * man.solve(q, sc.t0, partition=ms.partition)
        cols.append(col / DQ)
    np.testing.assert_allclose(ms.J_g, np.column_stack(cols), rtol=0, atol=TOL_G)


def test_gbar_matches_time_derivative_of_solve(sc: Scenario) -> None:
    man = sc.manifold()
    ms = _ms0(sc, man)
    dq_dt = sum(c * man.solve(sc.q0, sc.t0 + k * DQ, partition=ms.partition) for k, c in STENCIL5)
    np.testing.assert_allclose(ms.gbar, np.asarray(dq_dt) / DQ, rtol=0, atol=TOL_G)


def test_moving_plane_gbar_closed_form(scenarios: dict[str, Scenario]) -> None:
    # z_tool = z_plane(t) on the manifold: the normal tool speed is the plane's,
    # 0.05 * 2 cos(2 t), whatever the joint split.
    sc = scenarios["ur5_moving_plane"]
    ms = _ms0(sc)
    vz = jacobian_E(sc.robot, sc.q0)[2] @ ms.gbar
    np.testing.assert_allclose(vz, 0.1 * math.cos(2.0 * sc.t0), rtol=1e-12, atol=1e-14)


# ---------------------------------------------------------------------- trajectories
@dataclass(frozen=True)
class Rollout:
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray

    def h(self, sc: Scenario) -> np.ndarray:
        return np.array([sc.h(q, t) for q, t in zip(self.q, self.t, strict=True)])


def rollout(
    sc: Scenario,
    *,
    seed: int = 3,
    t_end: float = T_END,
    use_drift: bool = True,
    use_gbar: bool = True,
) -> Rollout:
    """RK4 on ``qd = v``, ``vdot = J_g q1dd(t) + accel_drift`` from ``v0 = J_g q1d0 + gbar``.

    ``q1dd(t)`` is a smooth chosen input (a sum of sines); ``use_drift`` / ``use_gbar``
    drop a term for the negative controls.
    """
    rng = np.random.default_rng(seed)
    man = sc.manifold()
    robot = sc.robot
    state = robot.create_state()
    amp = rng.uniform(-1.0, 1.0, man.l)
    freq = rng.uniform(2.0, 6.0, man.l)
    phase = rng.uniform(0.0, 2.0 * math.pi, man.l)

    def q1dd(t: float) -> np.ndarray:
        return amp * np.sin(freq * t + phase)

    def f(t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ms = man.evaluate(state.update(q, v), t)
        return v, ms.J_g @ q1dd(t) + (ms.accel_drift if use_drift else 0.0)

    ms0 = _ms0(sc, man)
    q = sc.q0.copy()
    v = ms0.J_g @ rng.uniform(-0.3, 0.3, man.l) + (ms0.gbar if use_gbar else 0.0)
    n = round(t_end / DT)
    ts, qs, vs = [sc.t0], [q], [v]
    model = robot.model
    for i in range(n):
        t = sc.t0 + i * DT
        k1q, k1v = f(t, q, v)
        k2q, k2v = f(t + DT / 2, pin.integrate(model, q, DT / 2 * k1q), v + DT / 2 * k1v)
        k3q, k3v = f(t + DT / 2, pin.integrate(model, q, DT / 2 * k2q), v + DT / 2 * k2v)
        k4q, k4v = f(t + DT, pin.integrate(model, q, DT * k3q), v + DT * k3v)
        q = pin.integrate(model, q, DT / 6 * (k1q + 2 * k2q + 2 * k3q + k4q))
        v = v + DT / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        ts.append(sc.t0 + (i + 1) * DT)
        qs.append(q)
        vs.append(v)
    return Rollout(np.array(ts), np.array(qs), np.array(vs))


_ROLLOUTS: dict[str, Rollout] = {}


@pytest.fixture(scope="module")
def trajectory(sc: Scenario) -> Rollout:
    if sc.name not in _ROLLOUTS:
        _ROLLOUTS[sc.name] = rollout(sc)
    return _ROLLOUTS[sc.name]


def test_trajectory_moves(sc: Scenario, trajectory: Rollout) -> None:
    # the checks below are not vacuous: the arm travels a good fraction of a radian
    assert np.max(np.abs(trajectory.q[-1] - trajectory.q[0])) > 0.05


def test_trajectory_stays_on_surface(sc: Scenario, trajectory: Rollout) -> None:
    np.testing.assert_allclose(trajectory.h(sc), 0.0, rtol=0, atol=TOL_H)


def test_trajectory_hdot_is_zero(sc: Scenario, trajectory: Rollout) -> None:
    h = trajectory.h(sc)
    hdot = (h[2:] - h[:-2]) / (2.0 * DT)
    np.testing.assert_allclose(hdot, 0.0, rtol=0, atol=TOL_HD)


def test_trajectory_hddot_is_zero(sc: Scenario, trajectory: Rollout) -> None:
    h = trajectory.h(sc)
    hddot = (h[2:] - 2.0 * h[1:-1] + h[:-2]) / DT**2
    np.testing.assert_allclose(hddot, 0.0, rtol=0, atol=TOL_HDD)


@pytest.mark.parametrize(
    ("name", "drop", "fd_order", "tol"),
    [
        ("panda_sphere", "drift", 2, TOL_HDD),
        ("ur5_sine_floor", "drift", 2, TOL_HDD),
        ("ur5_moving_plane", "gbar", 1, TOL_HD),
    ],
)
def test_negative_control_missing_term_leaves_surface(
    scenarios: dict[str, Scenario], name: str, drop: str, fd_order: int, tol: float
) -> None:
    # the same FD checks catch a trajectory built without accel_drift or gbar
    sc = scenarios[name]
    traj = rollout(sc, t_end=0.05, use_drift=drop != "drift", use_gbar=drop != "gbar")
    h = traj.h(sc)
    if fd_order == 1:
        deriv = (h[2:] - h[:-2]) / (2.0 * DT)
    else:
        deriv = (h[2:] - 2.0 * h[1:-1] + h[:-2]) / DT**2
    assert np.max(np.abs(deriv)) > 10.0 * tol


# ---------------------------------------------------------------------- paper example (a)
@pytest.fixture(scope="module")
def circle(scenarios: dict[str, Scenario]) -> Scenario:
    return scenarios["circle"]


def test_paper_partition_puts_joint2_in_q2(circle: Scenario) -> None:
    ms = _ms0(circle)
    assert ms.partition == Partition(independent=(0,), dependent=(1,))


@pytest.mark.parametrize("q1", [-1.0, 0.0, 0.4, 2.5])
def test_paper_g_is_minus_two_pi_over_three_near_it(circle: Scenario, q1: float) -> None:
    q = circle.manifold().solve([q1, -1.9])
    np.testing.assert_allclose(q, [q1, -2.0 * math.pi / 3.0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("q1", [-1.0, 0.0, 0.4, 2.5])
def test_paper_g_is_plus_two_pi_over_three_on_other_branch(circle: Scenario, q1: float) -> None:
    q = circle.manifold().solve([q1, 1.9])
    np.testing.assert_allclose(q, [q1, 2.0 * math.pi / 3.0], rtol=0, atol=1e-12)


def test_paper_A_closed_form(circle: Scenario) -> None:
    # h = 1 - x^2 - y^2 = -1 - 2 cos q2: A = [0, 2 sin q2] = [0, -sqrt(3)] on the branch
    ms = _ms0(circle)
    np.testing.assert_allclose(ms.A, [[0.0, -math.sqrt(3.0)]], rtol=0, atol=1e-14)


def test_paper_J_g_is_one_zero(circle: Scenario) -> None:
    ms = _ms0(circle)
    np.testing.assert_allclose(ms.J_g, [[1.0], [0.0]], rtol=0, atol=1e-14)


def test_paper_accel_drift_is_zero_for_any_qd1(circle: Scenario) -> None:
    rng = np.random.default_rng(4)
    man = circle.manifold()
    for qd1 in rng.normal(scale=3.0, size=5):
        ms = evaluate(circle, man, circle.q0, np.array([qd1, 0.0]), 0.0)
        np.testing.assert_allclose(ms.accel_drift, 0.0, rtol=0, atol=1e-13 * (1 + qd1**2))


# ---------------------------------------------------------------------- projectors
def test_projectors_are_symmetric(sc: Scenario) -> None:
    ms = _ms0(sc)
    np.testing.assert_allclose(ms.Pi_m, ms.Pi_m.T, rtol=0, atol=TOL_PROJ)
    np.testing.assert_allclose(ms.Pi_f, ms.Pi_f.T, rtol=0, atol=TOL_PROJ)


def test_projectors_are_idempotent(sc: Scenario) -> None:
    ms = _ms0(sc)
    np.testing.assert_allclose(ms.Pi_m @ ms.Pi_m, ms.Pi_m, rtol=0, atol=TOL_PROJ)
    np.testing.assert_allclose(ms.Pi_f @ ms.Pi_f, ms.Pi_f, rtol=0, atol=TOL_PROJ)


def test_projectors_are_mutually_orthogonal_and_complementary(sc: Scenario) -> None:
    ms = _ms0(sc)
    k = sc.robot.workspace_dim
    np.testing.assert_allclose(ms.Pi_m @ ms.Pi_f, 0.0, rtol=0, atol=TOL_PROJ)
    np.testing.assert_allclose(ms.Pi_m + ms.Pi_f, np.eye(k), rtol=0, atol=TOL_PROJ)


def test_pi_m_keeps_admissible_twists(sc: Scenario) -> None:
    rng = np.random.default_rng(5)
    ms = _ms0(sc)
    J_E = jacobian_E(sc.robot, sc.q0)
    for _ in range(3):
        qd = ms.J_g @ rng.normal(size=ms.J_g.shape[1])
        if sc.constraint.is_stationary:
            qd = qd + ms.gbar  # zero here, but the full eqn 3.5' velocity
        nu = J_E @ qd
        np.testing.assert_allclose(ms.Pi_m @ nu, nu, rtol=0, atol=TOL_PROJ_REF * (1 + la(nu)))


def test_pi_f_keeps_constraint_wrenches(sc: Scenario) -> None:
    rng = np.random.default_rng(6)
    ms = _ms0(sc)
    G_w = fd_G_w(sc, sc.q0, sc.t0)
    omega = G_w.T @ rng.normal(size=G_w.shape[0])
    np.testing.assert_allclose(ms.Pi_f @ omega, omega, rtol=0, atol=TOL_PROJ_REF * la(omega))


def test_constraint_wrenches_do_no_work_on_motion_subspace(sc: Scenario) -> None:
    # eqn 3.7: J' omega_c = 0 with J = J_E J_g and omega_c = G_w' lambda
    rng = np.random.default_rng(7)
    ms = _ms0(sc)
    J = jacobian_E(sc.robot, sc.q0) @ ms.J_g
    omega_c = fd_G_w(sc, sc.q0, sc.t0).T @ rng.normal(size=ms.h.shape[0])
    np.testing.assert_allclose(J.T @ omega_c, 0.0, rtol=0, atol=TOL_PROJ_REF * la(J) * la(omega_c))


def _reference_J(sc: Scenario, ms: ManifoldState) -> np.ndarray:
    """``J = J_E J_g`` with J_E from pinocchio and J_g from the FD ``A`` (eqn 3.6)."""
    return jacobian_E(sc.robot, sc.q0) @ J_g_from_A(fd_A(sc, sc.q0, sc.t0), ms.partition)


def test_pi_m_equals_paper_formula_or_svd_projector(sc: Scenario) -> None:
    ms = _ms0(sc)
    J = _reference_J(sc, ms)
    k, m = sc.robot.workspace_dim, ms.h.shape[0]
    s = np.linalg.svd(J, compute_uv=False)
    if sc.jtj_invertible:
        assert s[-1] > 1e-3 * s[0]
        ref = J @ np.linalg.inv(J.T @ J) @ J.T  # eqn 3.8
    else:
        # redundant Panda: J is k x l with l > k - m = rank, so J'J is singular
        assert J.shape[1] > k - m
        assert s[k - m - 1] > 1e-3 * s[0] and s[k - m :].max(initial=0.0) < 1e-9 * s[0]
        ref = svd_projector(J, k - m)
    np.testing.assert_allclose(ms.Pi_m, ref, rtol=0, atol=TOL_PROJ_REF)


def test_projectors_from_motion_jacobian_match_reference(sc: Scenario) -> None:
    ms = _ms0(sc)
    J = _reference_J(sc, ms)
    k, m = sc.robot.workspace_dim, ms.h.shape[0]
    Pm, Pf, rank = projectors_from_motion_jacobian(J)
    if sc.jtj_invertible:
        ref = J @ np.linalg.inv(J.T @ J) @ J.T
    else:
        ref = svd_projector(J, k - m)
    assert rank == k - m
    np.testing.assert_allclose(Pm, ref, rtol=0, atol=TOL_PROJ_REF)
    np.testing.assert_allclose(Pf, np.eye(k) - ref, rtol=0, atol=TOL_PROJ_REF)


# ---------------------------------------------------------------------- re-partition
# The planar arm on the line y = Y_LINE, along the closed-form path
# q1(phi) = pi - asin(Y_LINE - sin phi), q2 = phi - q1 (phi = q1 + q2, the angle of link 2).
# A = [c1 + c12, c12]: the initial partition (q2 dependent, since |c12| > |c1 + c12| at
# phi = 0.2) degrades as link 2 turns vertical (c12 -> 0 at phi = pi/2).
Y_LINE = 1.1
PHI = np.linspace(0.2, math.pi / 2 + 0.2, 400)


def line_path(phi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``q(phi)``, ``dq/dphi``, ``d2q/dphi2`` of the path (closed form)."""
    u = Y_LINE - math.sin(phi)
    s = math.sqrt(1.0 - u * u)
    q1 = math.pi - math.asin(u)
    d1 = math.cos(phi) / s
    dd1 = -math.sin(phi) / s - math.cos(phi) ** 2 * u / s**3
    return np.array([q1, phi - q1]), np.array([d1, 1.0 - d1]), np.array([dd1, -dd1])


@dataclass(frozen=True)
class Walk:
    states: list[ManifoldState]
    v: list[np.ndarray]
    a: list[np.ndarray]
    switch: int  # index of the first state of the new partition


@pytest.fixture(scope="module")
def line_walk(robots: dict[str, Robot]) -> Walk:
    robot = robots["planar"]
    man = ConstraintManifold(robot, Plane((0.0, Y_LINE, 0.0), (0.0, 1.0, 0.0)))
    states, vs, accs = [], [], []
    for phi in PHI:
        q, v, a = line_path(phi)  # unit phi-rate, zero phi-acceleration: admissible
        states.append(man.evaluate(robot.state_at(q, v), 0.0))
        vs.append(v)
        accs.append(a)
    flags = [ms.repartitioned for ms in states]
    assert sum(flags) == 1, f"expected exactly one re-partition, got {sum(flags)}"
    return Walk(states, vs, accs, flags.index(True))


def test_line_path_is_on_the_line(robots: dict[str, Robot]) -> None:
    robot = robots["planar"]
    for phi in PHI[::40]:
        np.testing.assert_allclose(fk(robot, line_path(phi)[0]).translation[1], Y_LINE, atol=1e-14)


def test_repartition_changes_dependent_joint(line_walk: Walk) -> None:
    before = line_walk.states[line_walk.switch - 1].partition
    after = line_walk.states[line_walk.switch].partition
    assert (before.dependent, after.dependent) == ((1,), (0,))


def test_initial_partition_conditioning_degrades_along_path(robots: dict[str, Robot]) -> None:
    robot = robots["planar"]
    fixed = ConstraintManifold(
        robot, Plane((0.0, Y_LINE, 0.0), (0.0, 1.0, 0.0)), partition=[1], auto_repartition=False
    )
    conds = [
        fixed.evaluate(robot.state_at(line_path(phi)[0], np.zeros(2)), 0.0).conditioning
        for phi in np.linspace(1.0, math.pi / 2 - 1e-4, 20)
    ]
    assert np.all(np.diff(conds) > 0.0) and conds[-1] > 1e3


def test_repartition_keeps_full_joint_velocity_continuous(line_walk: Walk) -> None:
    k = line_walk.switch
    full = []
    for i in (k - 1, k):
        ms, v = line_walk.states[i], line_walk.v[i]
        full.append(ms.J_g @ ms.q1(v))  # J_g qd1 reproduces the admissible qd
        np.testing.assert_allclose(full[-1], v, rtol=0, atol=1e-9)
    dphi = PHI[1] - PHI[0]
    np.testing.assert_allclose(full[1], full[0], rtol=0, atol=5.0 * dphi)


def test_repartition_keeps_full_joint_acceleration_continuous(line_walk: Walk) -> None:
    # qdd = J_g qdd1 + accel_drift for the path's own (admissible) acceleration
    k = line_walk.switch
    full = []
    for i in (k - 1, k):
        ms, a = line_walk.states[i], line_walk.a[i]
        full.append(ms.J_g @ ms.q1(a) + ms.accel_drift)
        np.testing.assert_allclose(full[-1], a, rtol=0, atol=1e-9 * (1 + la(ms.accel_drift)))
    dphi = PHI[1] - PHI[0]
    np.testing.assert_allclose(full[1], full[0], rtol=0, atol=5.0 * dphi)


def test_repartition_changes_accel_drift_only_within_the_motion_directions(
    robots: dict[str, Robot], line_walk: Walk
) -> None:
    # accel_drift is the particular solution with zero q1 components, so its value
    # depends on the split; at ONE state the two splits differ by a null(A) vector
    # (J_g times something): the admissible accelerations are the same set.
    robot = robots["planar"]
    k = line_walk.switch
    q, v, _ = line_path(PHI[k])
    line = Plane((0.0, Y_LINE, 0.0), (0.0, 1.0, 0.0))
    drifts = []
    for dep in ([1], [0]):
        man = ConstraintManifold(robot, line, partition=dep, auto_repartition=False)
        drifts.append(man.evaluate(robot.state_at(q, v), 0.0).accel_drift)
    sc = Scenario("line", robot, line, q, 0.0, True)
    A_ref = fd_A(sc, q, 0.0)
    jump = drifts[1] - drifts[0]
    np.testing.assert_allclose(A_ref @ jump, 0.0, rtol=0, atol=TOL_A * la(A_ref) * la(jump))


# ---------------------------------------------------------------------- errors
def _raises(exc: type[Exception], match: str, fn: Callable[[], object]) -> None:
    with pytest.raises(exc, match=match) as info:
        fn()
    assert isinstance(info.value, MotionForceError)


@pytest.fixture(scope="module")
def planar(robots: dict[str, Robot]) -> Robot:
    return robots["planar"]


@pytest.mark.parametrize("method", ["project", "solve"])
def test_plane_out_of_reach_planar_raises_convergence_error(planar: Robot, method: str) -> None:
    man = ConstraintManifold(planar, Plane((0.0, 3.0, 0.0), (0.0, 1.0, 0.0)))
    match = "out of reach" if method == "project" else "did not converge"
    _raises(ConvergenceError, match, lambda: getattr(man, method)([0.3, 0.2], 0.0))


@pytest.mark.parametrize("method", ["project", "solve"])
def test_plane_out_of_reach_ur5_raises_convergence_error(
    robots: dict[str, Robot], method: str
) -> None:
    man = ConstraintManifold(robots["ur5"], Plane((0.0, 0.0, 2.0), (0.0, 0.0, 1.0)))
    match = "out of reach" if method == "project" else "did not converge"
    _raises(ConvergenceError, match, lambda: getattr(man, method)(UR5_Q, 0.0))


@pytest.mark.parametrize(
    "constraint",
    [
        Stack(Plane((0, 0, 0), (1, 0, 0)), Plane((0, 0, 0), (0, 1, 0))),
        FlatFaceOnPlane((0, 0, 0), (0, 1, 0)),
    ],
    ids=["two_planes", "flat_face_m3"],
)
def test_too_many_equations_raises_constraint_error(planar: Robot, constraint: Constraint) -> None:
    _raises(ConstraintError, "no motion is left", lambda: ConstraintManifold(planar, constraint))


def _wrong_shape(placement: pin.SE3, t: float) -> np.ndarray:
    return np.zeros(2)


def _nan(placement: pin.SE3, t: float) -> np.ndarray:
    return np.array([np.nan])


@pytest.mark.parametrize("method", ["evaluate", "solve", "project"])
def test_function_constraint_wrong_shape_raises_output_error(planar: Robot, method: str) -> None:
    man = ConstraintManifold(planar, FunctionConstraint(_wrong_shape, 1, stationary=True))
    calls = {
        "evaluate": lambda: man.evaluate(planar.state_at([0.3, 0.2]), 0.0),
        "solve": lambda: man.solve([0.3, 0.2], 0.0),
        "project": lambda: man.project([0.3, 0.2], 0.0),
    }
    _raises(
        ConstraintOutputError, r"_wrong_shape.*shape \(2,\).*expected shape \(1,\)", calls[method]
    )


@pytest.mark.parametrize("method", ["evaluate", "solve"])
def test_function_constraint_nan_raises_output_error(planar: Robot, method: str) -> None:
    # FunctionConstraint checks its user function itself and raises ConstraintOutputError
    man = ConstraintManifold(planar, FunctionConstraint(_nan, 1, stationary=True))
    calls = {
        "evaluate": lambda: man.evaluate(planar.state_at([0.3, 0.2]), 0.0),
        "solve": lambda: man.solve([0.3, 0.2], 0.0),
    }
    _raises(ConstraintOutputError, "_nan.*non-finite", calls[method])


class _RawConstraint(Constraint):
    """A hand-written Constraint (no FunctionConstraint checks): the manifold's own checks."""

    def __init__(self, mode: str) -> None:
        self.mode = mode

    @property
    def dim(self) -> int:
        return 1

    def value(self, placement: pin.SE3, t: float = 0.0) -> np.ndarray:
        y = placement.translation[1] - 0.5
        return {"nan": np.array([np.nan]), "shape": np.array([y, y])}.get(self.mode, [y])

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> np.ndarray:
        return np.array([[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]])

    def drift(self, placement: pin.SE3, t: float, twist: np.ndarray) -> np.ndarray:
        return np.zeros(1)


@pytest.mark.parametrize(
    ("mode", "method", "match"),
    [
        ("nan", "evaluate", "non-finite h"),
        ("nan", "solve", r"value returned \[nan\]"),
        ("shape", "evaluate", r"h has shape \(2,\), expected \(1,\)"),
        ("shape", "solve", r"shape \(2,\).*expected 1 finite"),
    ],
)
def test_raw_constraint_bad_output_raises_output_error(
    planar: Robot, mode: str, method: str, match: str
) -> None:
    man = ConstraintManifold(planar, _RawConstraint(mode))
    calls = {
        "evaluate": lambda: man.evaluate(planar.state_at([0.3, 0.2]), 0.0),
        "solve": lambda: man.solve([0.3, 0.2], 0.0),
    }
    _raises(ConstraintOutputError, match, calls[method])


def test_singular_partition_at_full_reach_exact_zero_raises(planar: Robot) -> None:
    # stretched straight (q2 = 0) on the circle of radius 2 through the tip: A = 0 exactly
    man = ConstraintManifold(planar, Circle(radius=2.0))
    _raises(
        SingularPartitionError,
        "has rank 0 < m = 1",
        lambda: man.evaluate(planar.state_at([0.0, 0.0]), 0.0),
    )


@pytest.mark.parametrize("partition", [None, ["joint2"]], ids=["auto", "user"])
def test_singular_partition_at_full_reach_raises(
    planar: Robot, partition: list[str] | None
) -> None:
    man = ConstraintManifold(planar, Circle(radius=2.0), partition=partition)
    _raises(
        SingularPartitionError,
        "singular|rank",
        lambda: man.evaluate(planar.state_at([0.3, 0.0]), 0.0),
    )


def test_singular_user_partition_raises(planar: Robot) -> None:
    # on the line y = Y_LINE with link 2 vertical, dh/dq2 = cos(q1 + q2) = 0 (to round-off)
    man = ConstraintManifold(
        planar,
        Plane((0.0, Y_LINE, 0.0), (0.0, 1.0, 0.0)),
        partition=["joint2"],
        auto_repartition=False,
    )
    q, v, _ = line_path(math.pi / 2)
    _raises(
        SingularPartitionError,
        "A2 = dh/dq2 is singular",
        lambda: man.evaluate(planar.state_at(q, v), 0.0),
    )


def test_choose_partition_rejects_rank_deficient_A() -> None:
    A = np.array([[1.0, 2.0, 0.5], [2.0, 4.0, 1.0]])  # two parallel rows
    _raises(SingularPartitionError, "has rank 1 < m = 2", lambda: choose_partition(A))


def test_constraint_outside_workspace_raises_constraint_error(planar: Robot) -> None:
    man = ConstraintManifold(planar, Plane((0.0, 0.5, 0.0), (0.0, 1.0, 1.0)))
    _raises(
        ConstraintError,
        r"depends on pose coordinates \['z'\] outside the robot's workspace",
        lambda: man.evaluate(planar.state_at([0.3, 0.5]), 0.0),
    )


@pytest.mark.parametrize(
    ("partition", "exc", "match"),
    [
        (["joint1", "joint2"], PartitionError, "exactly m = 1 distinct"),
        ([], PartitionError, "exactly m = 1 distinct"),
        ([5], PartitionError, r"neither a joint name nor a velocity index in \[0, 2\)"),
        (["jointX"], FrameNotFoundError, "'jointX' is not in"),
    ],
    ids=["too_many", "empty", "index_out_of_range", "unknown_name"],
)
def test_bad_user_partition_raises(
    planar: Robot, partition: list[object], exc: type[Exception], match: str
) -> None:
    _raises(exc, match, lambda: ConstraintManifold(planar, Circle(radius=1.0), partition=partition))


def test_repeated_user_partition_entry_raises(robots: dict[str, Robot]) -> None:
    two_planes = Stack(Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 0), (1, 0, 0)))
    _raises(
        PartitionError,
        "exactly m = 2 distinct",
        lambda: ConstraintManifold(robots["ur5"], two_planes, partition=[1, 1]),
    )


def test_set_partition_unknown_name_raises(planar: Robot) -> None:
    man = ConstraintManifold(planar, Circle(radius=1.0))
    _raises(FrameNotFoundError, "'nope' is not in", lambda: man.set_partition(["nope"]))


# ---------------------------------------------------------------------- transactional state
def _ur5_plane_manifold() -> tuple[Robot, ConstraintManifold, np.ndarray, np.ndarray]:
    """A UR5 on a plane, its partition fixed to joint 1, and a configuration on the plane
    where A[1] = dh/dq_1 is zero, so that evaluate() must re-partition there."""
    robot = Robot.from_example("ur5", "tool0")
    q_a = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.2])
    plane = Plane(robot.state_at(q_a).position.copy(), (0.0, 0.0, 1.0))
    man = ConstraintManifold(robot, plane, partition=[1])
    # joint 0 (the base yaw) never moves the end-effector along z: dh/dq_0 = 0 everywhere
    # and a partition on it is singular; choose_partition never picks it.
    q_b = q_a.copy()
    q_b[0] = 1.0
    return robot, man, q_a, q_b


def test_a_failed_evaluate_keeps_the_partition() -> None:
    robot, man, q, _ = _ur5_plane_manifold()
    man.set_partition([0])  # dh/dq_0 = 0: evaluate must re-partition
    huge_v = np.full(robot.nv, 1e200)  # the drift overflows: evaluate raises
    with pytest.raises(NonFiniteError, match="velocity measurement"):
        man.evaluate(robot.state_at(q, huge_v), 0.0)
    assert man.partition == Partition((1, 2, 3, 4, 5), (0,))
    ms = man.evaluate(robot.state_at(q), 0.0, commit=False)
    assert ms.repartitioned and ms.partition.dependent != (0,)
    assert man.partition.dependent == (0,)  # commit=False: the caller decides
    ms = man.evaluate(robot.state_at(q), 0.0)
    assert man.partition == ms.partition and ms.partition.dependent != (0,)


def test_public_thresholds_and_indices() -> None:
    _, man, _, _ = _ur5_plane_manifold()
    assert (man.repartition_threshold, man.singular_threshold) == (1e3, 1e10)
    ind, dep = man.partition_indices(Partition((0, 2, 3, 4, 5), (1,)))
    assert ind.tolist() == [0, 2, 3, 4, 5] and dep.tolist() == [1]
    with pytest.raises(ValueError, match="read-only"):
        dep[0] = 3


def test_conflicting_rows_are_reported_as_such() -> None:
    robot, _, q, _ = _ur5_plane_manifold()
    p = robot.state_at(q).position
    parallel = Stack(Plane(p, (0.0, 0.0, 1.0)), Plane(p + np.array([0, 0, 0.1]), (0.0, 0.0, 1.0)))
    man = ConstraintManifold(robot, parallel)
    with pytest.raises(ConvergenceError, match="constraint rows conflict"):
        man.project(q, 0.0)


# ---------------------------------------------------------------------- evaluate_row (m = 1)
ROW_SCENARIOS = [s for s in SCENARIOS if s != "panda_flat"]  # the one-equation ones
ROW_FIELDS = ("h", "G", "G_w", "h_t", "A", "gamma", "J_g", "gbar", "accel_drift", "Pi_f")


@pytest.mark.parametrize("name", ROW_SCENARIOS)
def test_evaluate_row_equals_evaluate(scenarios: dict[str, Scenario], name: str) -> None:
    # the float form of the m = 1 terms (the Python law's step) against the array form,
    # itself held to finite differences above: 300 random states off the manifold
    sc = scenarios[name]
    rows, arrays = sc.manifold(), sc.manifold()
    rng = np.random.default_rng(21)
    for _ in range(300):
        q = pin.integrate(sc.robot.model, sc.q0, 0.1 * rng.standard_normal(sc.robot.nv))
        state = sc.robot.state_at(q, rng.standard_normal(sc.robot.nv))
        t = sc.t0 + float(rng.uniform(0.0, 1.0))
        row, ms = rows.evaluate_row(state, t), arrays.evaluate(state, t, commit=False)
        assert row.partition == ms.partition and row.repartitioned == ms.repartitioned
        assert row.dep == ms.partition.dependent[0]
        assert math.isclose(row.conditioning, ms.conditioning, rel_tol=1e-12)
        scalars = {"h": row.h, "h_t": row.h_t, "gamma": row.gamma}
        for key, value in scalars.items():
            assert type(value) is float
            ref = float(getattr(ms, key)[0])
            assert abs(value - ref) <= 1e-13 * (1.0 + abs(ref)), key
        np.testing.assert_allclose(row.G, ms.G[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(row.G_w, ms.G_w[0], rtol=0, atol=1e-15)
        assert math.isclose(row.gg, float(ms.G[0] @ ms.G[0]), rel_tol=1e-14)
        np.testing.assert_allclose(row.A, ms.A[0], rtol=0, atol=1e-13 * la(ms.A))
        full = row.manifold_state()
        for key in ROW_FIELDS:
            ref = getattr(ms, key)
            np.testing.assert_allclose(
                getattr(full, key), ref, rtol=0, atol=1e-12 * (1.0 + la(ref)), err_msg=key
            )


def test_evaluate_row_repartitions_as_evaluate(robots: dict[str, Robot]) -> None:
    # the planar arm along the line y = Y_LINE: the same single switch, at the same state
    robot = robots["planar"]
    man = ConstraintManifold(robot, Plane((0.0, Y_LINE, 0.0), (0.0, 1.0, 0.0)))
    flags, parts = [], []
    for phi in PHI:
        q, v, _ = line_path(phi)
        row = man.evaluate_row(robot.state_at(q, v), 0.0)
        man.set_partition(row.partition)  # evaluate_row does not keep it: the caller does
        flags.append(row.repartitioned)
        parts.append(row.partition.dependent)
    assert sum(flags) == 1
    k = flags.index(True)
    assert (parts[k - 1], parts[k]) == ((1,), (0,))


def test_evaluate_row_leaves_the_partition_to_the_caller(scenarios: dict[str, Scenario]) -> None:
    sc = scenarios["panda_sphere"]
    man = sc.manifold()
    row = man.evaluate_row(sc.robot.state_at(sc.q0), sc.t0)
    assert man.partition is None and row.partition.m == 1


def test_evaluate_row_rejects_more_than_one_equation(scenarios: dict[str, Scenario]) -> None:
    sc = scenarios["panda_flat"]
    _raises(
        ConstraintError,
        "one-equation constraints; this one has m = 3",
        lambda: sc.manifold().evaluate_row(sc.robot.state_at(sc.q0), 0.0),
    )


def test_evaluate_row_reports_a_singular_partition(planar: Robot) -> None:
    man = ConstraintManifold(
        planar, Plane((0.0, Y_LINE, 0.0), (0.0, 1.0, 0.0)), partition=["joint2"],
        auto_repartition=False,
    )  # fmt: skip
    q, v, _ = line_path(math.pi / 2)
    _raises(
        SingularPartitionError,
        "A2 = dh/dq2 is singular",
        lambda: man.evaluate_row(planar.state_at(q, v), 0.0),
    )


@pytest.mark.parametrize(("mode", "match"), [("nan", "non-finite h"), ("shape", "h has shape")])
def test_evaluate_row_reports_bad_constraint_output(planar: Robot, mode: str, match: str) -> None:
    man = ConstraintManifold(planar, _RawConstraint(mode))
    _raises(
        ConstraintOutputError, match, lambda: man.evaluate_row(planar.state_at([0.3, 0.2]), 0.0)
    )
