"""Closed-loop tests of :class:`motionforce.Simulator` against the paper's predictions.

* Continuous mode, exact model: every independent coordinate's error obeys
  ``e'' + K_D e' + K_P e + K_I int e = 0`` (eqn 4.20), solved here with
  ``lti_error_solution`` (itself checked against closed forms in ``test_lti.py``), and the
  contact wrench equals the desired one (eqn 4.23); the end-effector stays on the surface,
  checked from its logged position with the surface equation written here.
* Sampled mode (docs/method.md Remark 4.3): the force error is multiplied by ``-K_F`` each period;
  with a low-pass ``alpha`` by ``1 - alpha (1 + K_F)``.
* Model mismatch, continuous mode: the motion does not depend on ``K_F`` and the force
  error scales exactly by ``1 / (1 + K_F)`` (derivation in the test's docstring).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from _block import MX, block

from motionforce import (
    ConstraintForce,
    ConstraintManifold,
    FixedJoint,
    Gains,
    JointFunction,
    LowPassWrenchFilter,
    MotionForceController,
    Robot,
    SampledForceLoopWarning,
    SimulationLog,
    Simulator,
    WrenchFunction,
    ZeroForce,
    lti_error_solution,
    planar_arm_urdf,
)
from motionforce.constraints import Circle, Moving, Oscillation, Plane, Sphere
from motionforce.contact_models import CompliantContact, Friction
from motionforce.errors import (
    ContactLostError,
    ContactWarning,
    NonFiniteError,
    SaturationWarning,
    ShapeError,
    SimulationOptionError,
)

PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
GRAVITY = (0.0, -9.81, 0.0)
L = 1.0  # the paper's link length
# RK4 at dt = 1 ms on poles of magnitude <= 10 s^-1: local error ~ (10 dt)^5 / 120 ~ 1e-12
# per step relative to e ~ 0.05; 1e-7 rad leaves a margin of several thousand.
LTI_ATOL = 1e-7
FORCE_ATOL = 1e-7  # N, on a 10 N contact force
SURFACE_ATOL = 1e-10  # m


def _sinusoid_ref(qc: np.ndarray, amp: float, seed: int) -> JointFunction:
    """``q_D = qc + amp sin(w t + phi)`` per joint, with its exact derivatives."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(1.0, 2.0, qc.size)
    ph = rng.uniform(0.0, 2 * np.pi, qc.size)

    def fn(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, c = np.sin(w * t + ph), np.cos(w * t + ph)
        return qc + amp * s, amp * w * c, -amp * w * w * s

    return JointFunction(fn, qc.size)


def _lti_errors(
    log: SimulationLog, ref: JointFunction, gains: Gains, q0: Any, v0: Any, field: str
) -> np.ndarray:
    """|logged - LTI solution| per independent coordinate, from the same e(0), e'(0)."""
    dep = [int(i) for i in log.dependent[0]]
    ind = [i for i in range(log.v.shape[1]) if i not in dep]
    s = ref.sample(0.0)
    e0 = (s.q - q0)[ind]  # revolute joints: q_D (-) q is a plain difference
    ed0 = (s.v - v0)[ind]
    kp, kd, ki = np.broadcast_arrays(gains.kp, gains.kd, gains.ki)
    out = []
    for j in range(len(ind)):
        sol = lti_error_solution(kp[j], kd[j], ki[j], e0[j], ed0[j], log.t - log.t[0])
        out.append(getattr(log, field)[:, j] - getattr(sol, field))
    return np.array(out)


# ---------------------------------------------------------------------- Panda on a sphere
@pytest.fixture(scope="module")
def panda_run() -> dict[str, Any]:
    robot = Robot.from_example("panda", "panda_hand", locked_joints=PANDA_FINGERS)
    p_hand = robot.state_at(robot.q_ref).position
    radius = 0.3
    center = p_hand - np.array([0.0, 0.0, radius])  # the hand rests on top of the ball
    sphere = Sphere(center, radius)
    ref = _sinusoid_ref(robot.q_ref, 0.05, seed=1)
    rng = np.random.default_rng(2)
    s0 = ref.sample(0.0)
    q0, v0 = ConstraintManifold(robot, sphere).project(
        s0.q + rng.uniform(-0.05, 0.05, 7), 0.0, s0.v + rng.uniform(-0.1, 0.1, 7)
    )
    gains = Gains.from_poles([[-4 - i, -5 - 0.5 * i, -7 + 0.2 * i] for i in range(6)], kf=0.5)
    ctrl = MotionForceController(robot, sphere, ref, ConstraintForce(10.0), gains)
    log = Simulator(ctrl, dt=1e-3).run(q0, v0, 0.5)
    return {
        "log": log,
        "ref": ref,
        "gains": gains,
        "q0": q0,
        "v0": v0,
        "center": center,
        "radius": radius,
    }


@pytest.mark.parametrize("field", ["e", "e_dot", "integral"])
def test_panda_sphere_error_follows_the_lti_solution(panda_run: dict[str, Any], field: str) -> None:
    r = panda_run
    assert np.abs(r["log"].e[0]).max() > 1e-3  # a non-trivial initial error
    err = _lti_errors(r["log"], r["ref"], r["gains"], r["q0"], r["v0"], field)
    np.testing.assert_allclose(err, 0.0, rtol=0, atol=LTI_ATOL)


def test_panda_sphere_contact_force_is_ten_newtons_along_the_inward_normal(
    panda_run: dict[str, Any],
) -> None:
    log = panda_run["log"]
    d = log.position - panda_run["center"]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    expected = np.hstack([-10.0 * n, np.zeros((len(n), 3))])
    np.testing.assert_allclose(log.wrench, expected, rtol=0, atol=FORCE_ATOL)


def test_panda_sphere_hand_stays_on_the_sphere(panda_run: dict[str, Any]) -> None:
    log = panda_run["log"]
    dist = np.linalg.norm(log.position - panda_run["center"], axis=1)
    np.testing.assert_allclose(dist, panda_run["radius"], rtol=0, atol=SURFACE_ATOL)


def test_panda_sphere_partition_is_constant(panda_run: dict[str, Any]) -> None:
    dep = panda_run["log"].dependent
    np.testing.assert_allclose(dep, np.broadcast_to(dep[0], dep.shape), rtol=0, atol=0)


# ---------------------------------------------------------------------- UR5, moving plane
UR5_Q = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.2])
AMP, OMEGA = 0.05, 2.0


@pytest.fixture(scope="module")
def ur5_run() -> dict[str, Any]:
    robot = Robot.from_example("ur5", "tool0")
    p0 = robot.state_at(UR5_Q).position
    n = np.array([0.0, 0.0, 1.0])
    surface = Moving(Plane(p0, n), Oscillation(n, AMP, OMEGA))
    ref = _sinusoid_ref(UR5_Q, 0.05, seed=3)
    rng = np.random.default_rng(4)
    s0 = ref.sample(0.0)
    q0, v0 = ConstraintManifold(robot, surface).project(
        s0.q + rng.uniform(-0.05, 0.05, 6), 0.0, s0.v + rng.uniform(-0.1, 0.1, 6)
    )
    gains = Gains.from_poles(
        [[-5, -5, -5], [-4, -6, -8], [-3 + 2j, -3 - 2j, -6], [-5, -6, -7], [-10, -4, -3]],
        kf=0.5,
    )
    ctrl = MotionForceController(robot, surface, ref, ConstraintForce(10.0), gains)
    log = Simulator(ctrl, dt=1e-3).run(q0, v0, 1.0)
    return {"log": log, "ref": ref, "gains": gains, "q0": q0, "v0": v0, "p0": p0, "n": n}


@pytest.mark.parametrize("field", ["e", "e_dot", "integral"])
def test_ur5_moving_plane_error_follows_the_lti_solution(
    ur5_run: dict[str, Any], field: str
) -> None:
    r = ur5_run
    assert np.abs(r["log"].e[0]).max() > 1e-3
    err = _lti_errors(r["log"], r["ref"], r["gains"], r["q0"], r["v0"], field)
    np.testing.assert_allclose(err, 0.0, rtol=0, atol=LTI_ATOL)


def test_ur5_moving_plane_contact_force_is_ten_newtons_into_the_plane(
    ur5_run: dict[str, Any],
) -> None:
    log, n = ur5_run["log"], ur5_run["n"]
    expected = np.broadcast_to(np.concatenate([-10.0 * n, np.zeros(3)]), log.wrench.shape)
    np.testing.assert_allclose(log.wrench, expected, rtol=0, atol=FORCE_ATOL)


def test_ur5_tool_follows_the_oscillating_plane(ur5_run: dict[str, Any]) -> None:
    log, n = ur5_run["log"], ur5_run["n"]
    height = (log.position - ur5_run["p0"]) @ n
    np.testing.assert_allclose(height, AMP * np.sin(OMEGA * log.t), rtol=0, atol=SURFACE_ATOL)


def test_ur5_moving_plane_partition_is_constant(ur5_run: dict[str, Any]) -> None:
    dep = ur5_run["log"].dependent
    np.testing.assert_allclose(dep, np.broadcast_to(dep[0], dep.shape), rtol=0, atol=0)


# ---------------------------------------------------------------------- planar arm helpers
@pytest.fixture(scope="module")
def planar() -> Robot:
    return Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xy", gravity=GRAVITY)


def _paper_ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Section 5: y_D = 0.5 l sin t on the circle, q2 = -2 pi / 3 (docs/method.md 5.5-5.8)."""
    y, yd, ydd = 0.5 * L * np.sin(t), 0.5 * L * np.cos(t), -0.5 * L * np.sin(t)
    q1 = np.pi / 3 + np.arcsin(y / L)
    c = np.cos(q1 - np.pi / 3)
    q1d = yd / (L * c)
    q1dd = (ydd / L + np.sin(q1 - np.pi / 3) * q1d**2) / c
    return np.array([q1, -2 * np.pi / 3]), np.array([q1d, 0.0]), np.array([q1dd, 0.0])


def _radial(p: np.ndarray) -> np.ndarray:
    return p / np.linalg.norm(p, axis=-1, keepdims=True)


# ---------------------------------------------------------------------- sampled mode
T_STEP = 0.0205  # between the samples at 20 ms and 21 ms
F_BEFORE, F_AFTER = 5.0, 50.0  # N, radial (outward: the tool presses on the ring)


def _step_force(M: pin.SE3, t: float) -> np.ndarray:
    p = M.translation[:2]
    return (F_BEFORE if t < T_STEP else F_AFTER) * p / np.linalg.norm(p)


def _sampled_normal_error(
    planar: Robot, kf: float, filt: LowPassWrenchFilter | None, t_final: float = 0.045
) -> tuple[np.ndarray, int]:
    """Normal force error per period, and the index of the first sample after the step.

    Torque limits are off: the divergent loop (K_F = 1.5) passes the 1000 N m limit of the
    URDF about 8 periods after the step, and clipping would end the linear growth measured.
    """
    ctrl = MotionForceController(
        planar,
        Circle(radius=L),
        JointFunction(_paper_ref, 2),
        WrenchFunction(_step_force),
        Gains.from_poles([-5, -5, -5], kf=kf),
        wrench_filter=filt,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SampledForceLoopWarning)
        sim = Simulator(
            ctrl,
            mode="sampled",
            control_period=1e-3,
            substeps=2,
            contact_check="ignore",
            torque_limits="ignore",
        )
    q0, v0, _ = _paper_ref(0.0)
    with warnings.catch_warnings():
        if kf >= 1.0 and filt is None:  # saturation is flagged (SaturationWarning): expected
            warnings.simplefilter("ignore", SaturationWarning)
        log = sim.run(q0, v0, t_final)
    eps = np.einsum("ij,ij->i", log.force_error, _radial(log.position[:, :2]))
    return eps, int(np.searchsorted(log.t, T_STEP))


@pytest.fixture(scope="module")
def sampled_runs(planar: Robot) -> dict[str, tuple[np.ndarray, int]]:
    return {
        "kf0.5": _sampled_normal_error(planar, 0.5, None),
        "kf1.5": _sampled_normal_error(planar, 1.5, None),
        "deadbeat": _sampled_normal_error(planar, 1.5, LowPassWrenchFilter.deadbeat(1.5)),
        "alpha0.6": _sampled_normal_error(planar, 1.5, LowPassWrenchFilter(0.6)),
    }


def test_sampled_kf_half_first_error_is_kf_times_the_step(sampled_runs: Any) -> None:
    # the first sample after the step measures the old force: w = w_D + K_F (w_D - w_old)
    eps, k = sampled_runs["kf0.5"]
    np.testing.assert_allclose(eps[k], 0.5 * (F_BEFORE - F_AFTER), rtol=1e-3)


def test_sampled_kf_half_error_ratio_is_minus_kf(sampled_runs: Any) -> None:
    eps, k = sampled_runs["kf0.5"]
    ratios = eps[k + 1 : k + 6] / eps[k : k + 5]  # |eps| from 22 N down to 0.7 N
    np.testing.assert_allclose(ratios, -0.5, rtol=2e-2)


def test_sampled_kf_half_error_decays(sampled_runs: Any) -> None:
    eps, k = sampled_runs["kf0.5"]
    assert np.abs(eps[k + 15 :]).max() < 1e-3 * abs(eps[k])


def test_sampled_kf_above_one_error_ratio_is_minus_kf(sampled_runs: Any) -> None:
    eps, k = sampled_runs["kf1.5"]
    # periods where |eps| is far above the per-period excitation (~3 mN), except the one
    # where the step in the desired force adds its own jump
    i = np.flatnonzero(np.abs(eps[:-1]) > 10.0)
    i = i[i + 1 != k]
    assert i.size > 15
    np.testing.assert_allclose(eps[i + 1] / eps[i], -1.5, rtol=2e-3)


def test_sampled_kf_above_one_diverges(sampled_runs: Any) -> None:
    eps, _ = sampled_runs["kf1.5"]
    assert abs(eps[-1]) > 1e5 * np.abs(eps[:3]).max()


def test_deadbeat_filter_first_error_is_kf_times_the_step(sampled_runs: Any) -> None:
    # the filter was at the old force: eps_0 = K_F (w_old - w_D) = -67.5 N
    eps, k = sampled_runs["deadbeat"]
    np.testing.assert_allclose(eps[k], 1.5 * (F_BEFORE - F_AFTER), rtol=1e-3)


def test_deadbeat_filter_cancels_the_error_after_one_period(sampled_runs: Any) -> None:
    # the pole at 0 leaves only the per-period excitation (~4 mN) from the next period on
    eps, k = sampled_runs["deadbeat"]
    np.testing.assert_allclose(eps[k + 1 :], 0.0, rtol=0, atol=1e-2)


def test_filtered_loop_ratio_is_one_minus_alpha_one_plus_kf(sampled_runs: Any) -> None:
    eps, k = sampled_runs["alpha0.6"]
    ratios = eps[k + 1 : k + 7] / eps[k : k + 6]
    np.testing.assert_allclose(ratios, 1.0 - 0.6 * (1.0 + 1.5), rtol=2e-2)


@pytest.mark.parametrize(("kf", "word"), [(1.5, "diverges"), (1.0, "does not decay")])
def test_sampled_simulator_warns_for_kf_at_least_one(planar: Robot, kf: float, word: str) -> None:
    ctrl = MotionForceController(
        planar,
        Circle(radius=L),
        JointFunction(_paper_ref, 2),
        WrenchFunction(_step_force),
        Gains.from_poles([-5, -5, -5], kf=kf),
    )
    with pytest.warns(SampledForceLoopWarning, match=word):
        Simulator(ctrl, mode="sampled", control_period=1e-3)


def test_sampled_simulator_with_deadbeat_filter_does_not_warn(planar: Robot) -> None:
    ctrl = MotionForceController(
        planar,
        Circle(radius=L),
        JointFunction(_paper_ref, 2),
        WrenchFunction(_step_force),
        Gains.from_poles([-5, -5, -5], kf=1.5),
        wrench_filter=LowPassWrenchFilter.deadbeat(1.5),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Simulator(ctrl, mode="sampled", control_period=1e-3)


# ---------------------------------------------------------------------- model mismatch
@pytest.fixture(scope="module")
def mismatch_runs(planar: Robot) -> dict[float, SimulationLog]:
    """Plant with m2 = 1.2 kg, controller on the nominal 1 kg model (continuous mode).

    With ``D_p, H_p`` the plant's terms, ``tau = D qdd_c + H + (1 + K_F) J_E' w_D -
    K_F J_E' w_c`` and ``w_c = G_w' lambda``, the plant's equations read
    ``D_p qdd + J_E' (1 + K_F)(w_c - w_D) = D qdd_c + H - H_p`` with ``A qdd = -gamma``:
    a KKT system whose unknowns ``qdd`` and ``(1 + K_F)(w_c - w_D)`` do not depend on
    ``K_F``. So the trajectory is the same for every ``K_F`` and the force error is
    ``1 / (1 + K_F)`` times the ``K_F = 0`` one, at every instant.
    """
    plant = Robot.from_urdf(
        planar_arm_urdf(2, masses=[1.0, 1.2]), "ee", workspace="xy", gravity=GRAVITY
    )
    force = WrenchFunction(lambda M, t: 5.0 * (1 + M.translation[1] ** 2) * M.translation[:2])
    logs = {}
    for kf in (0.0, 1.5):
        ctrl = MotionForceController(
            planar,
            Circle(radius=L),
            JointFunction(_paper_ref, 2),
            force,
            Gains.from_poles([-5, -5, -5], kf=kf),
        )
        q0, v0, _ = _paper_ref(0.0)
        logs[kf] = Simulator(ctrl, plant=plant, dt=2e-3).run(q0 + np.array([0.1, 0.0]), v0, 0.6)
    return logs


def test_mismatch_force_error_scales_by_one_over_one_plus_kf(mismatch_runs: Any) -> None:
    e0, e15 = mismatch_runs[0.0].force_error, mismatch_runs[1.5].force_error
    assert np.linalg.norm(e0, axis=1).min() > 1e-2  # the mass error is visible
    np.testing.assert_allclose(e15, e0 / 2.5, rtol=1e-8, atol=1e-12)


def test_mismatch_motion_does_not_depend_on_kf(mismatch_runs: Any) -> None:
    np.testing.assert_allclose(mismatch_runs[1.5].q, mismatch_runs[0.0].q, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------- contact checks, log
def _planar_ctrl(planar: Robot, force: Any) -> MotionForceController:
    return MotionForceController(
        planar,
        Circle(radius=L),
        JointFunction(_paper_ref, 2),
        force,
        Gains.from_poles([-5, -5, -5], kf=0.5),
    )


def test_off_surface_start_raises_contact_lost(planar: Robot) -> None:
    sim = Simulator(_planar_ctrl(planar, ConstraintForce(5.0)), dt=1e-3)
    q0, v0, _ = _paper_ref(0.0)
    with pytest.raises(ContactLostError, match=r"initial state is not on the surface.*project"):
        sim.run(q0 + np.array([0.0, 0.05]), v0, 0.01)


def test_pulling_controller_raises_contact_lost(planar: Robot) -> None:
    sim = Simulator(_planar_ctrl(planar, ConstraintForce(-5.0)), dt=1e-3)
    q0, v0, _ = _paper_ref(0.0)
    with pytest.raises(ContactLostError, match=r"contact lost at t = 0 s.*pull of 5 N"):
        sim.run(q0, v0, 0.01)


@pytest.fixture(scope="module")
def short_log(planar: Robot) -> SimulationLog:
    q0, v0, _ = _paper_ref(0.0)
    sim = Simulator(_planar_ctrl(planar, ConstraintForce(5.0)), dt=1e-3)
    return sim.run(q0 + np.array([0.05, 0.0]), v0, 0.02)  # e(0) = -0.05 rad, still on the circle


CSV_HEADER = [
    "t",
    "q1",
    "q2",
    "dq1",
    "dq2",
    "tau1",
    "tau2",
    "fx",
    "fy",
    "fdx",
    "fdy",
    "e",
    "de",
    "int_e",
    "h",
    "lambda",
    "motion_leak",
]


def test_csv_header_names_the_columns(short_log: SimulationLog, tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    short_log.to_csv(path)
    assert path.read_text().splitlines()[0].split(",") == CSV_HEADER


def test_csv_rows_read_back_equal_to_the_arrays(short_log: SimulationLog, tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    short_log.to_csv(path)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    log = short_log
    expected = np.column_stack(
        [
            log.t,
            log.q,
            log.v,
            log.tau,
            log.wrench_measured,
            log.wrench_desired,
            log.e,
            log.e_dot,
            log.integral,
            log.h,
            log.lam,
            log.motion_leak,
        ]
    )
    assert data.shape == (len(log.t), len(CSV_HEADER))
    np.testing.assert_allclose(data, expected, rtol=0, atol=0)  # repr() round-trips exactly


def test_log_every_keeps_every_nth_step_and_the_last(planar: Robot) -> None:
    # 10 steps of 1 ms, one row in 3: steps 0, 3, 6, 9 and the last one, 10
    q0, v0, _ = _paper_ref(0.0)
    sim = Simulator(_planar_ctrl(planar, ConstraintForce(5.0)), dt=1e-3)
    log = sim.run(q0, v0, 0.01, log_every=3)
    np.testing.assert_allclose(log.t, [0.0, 3e-3, 6e-3, 9e-3, 1e-2], rtol=0, atol=1e-15)


# ---------------------------------------------------------------------- default start state
def test_run_without_a_state_starts_at_the_reference_on_the_surface(planar: Robot) -> None:
    # the paper's reference lies on the circle, so the projected start is the reference
    ref = JointFunction(_paper_ref, 2)
    ctrl = MotionForceController(
        planar, Circle(radius=L), ref, ConstraintForce(5.0), Gains.from_poles([-5, -5, -5])
    )
    log = Simulator(ctrl, dt=1e-3).run(t_final=0.002)
    q_d, v_d, _ = _paper_ref(0.0)
    np.testing.assert_allclose(log.q[0], q_d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.v[0], v_d, rtol=0, atol=1e-12)


def _offset_ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's reference with q2 off by 0.1 rad: off the circle."""
    q, v, a = _paper_ref(t)
    return q + np.array([0.0, 0.1]), v + np.array([0.0, 0.3]), a


@pytest.mark.parametrize("t0", [0.0, 0.7])
def test_run_without_a_state_projects_an_off_surface_reference(planar: Robot, t0: float) -> None:
    ref = JointFunction(_offset_ref, 2)
    ctrl = MotionForceController(
        planar, Circle(radius=L), ref, ConstraintForce(5.0), Gains.from_poles([-5, -5, -5])
    )
    log = Simulator(ctrl, dt=1e-3).run(t_final=t0 + 0.002, t0=t0)
    assert log.t[0] == t0
    p = log.position[0, :2]
    # on the circle |p| = L, and the velocity is tangent: p . J v = 0
    np.testing.assert_allclose(np.linalg.norm(p), L, rtol=0, atol=1e-10)
    J = planar.state_at(log.q[0], log.v[0]).J_E
    pdot = J @ log.v[0]
    assert abs(p @ pdot) < 1e-9
    assert np.abs(log.q[0] - _offset_ref(t0)[0]).max() > 1e-2  # it did move onto the circle


def test_run_without_a_state_in_free_motion_starts_at_the_reference(planar: Robot) -> None:
    ref = JointFunction(_paper_ref, 2)
    ctrl = MotionForceController(planar, None, ref, ZeroForce(), Gains.from_poles([-5, -5, -5]))
    log = Simulator(ctrl, dt=1e-3).run(t_final=0.502, t0=0.5)
    q_d, v_d, _ = _paper_ref(0.5)
    np.testing.assert_allclose(log.q[0], q_d, rtol=0, atol=0)
    np.testing.assert_allclose(log.v[0], v_d, rtol=0, atol=0)


# ---------------------------------------------------------------------- rejected options
def _bad(planar: Robot) -> tuple[MotionForceController, np.ndarray, np.ndarray]:
    q0, v0, _ = _paper_ref(0.0)
    return _planar_ctrl(planar, ConstraintForce(5.0)), q0, v0


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"dt": 0.0}, r"dt must be > 0 .*got 0\.0.*dt=1e-3"),
        ({"dt": -1e-3}, r"dt must be > 0 .*got -0\.001"),
        ({"dt": float("nan")}, r"dt must be a finite number.*got nan"),
        ({"dt": float("inf")}, r"dt must be a finite number.*got inf"),
        ({"dt": "1e-3"}, r"dt must be a real number.*'1e-3'.*type str.*dt=1e-3"),
        ({"dt": True}, r"dt must be a real number.*True.*type bool"),
        ({"dt": 1e-3 + 0j}, r"dt must be a real number.*type complex"),
        ({"dt": None}, r"dt must be a real number.*None"),
        ({"control_period": 0}, r"control_period must be > 0.*got 0\.0"),
        ({"control_period": "1ms"}, r"control_period must be a real number.*'1ms'"),
        ({"substeps": 0}, r"substeps must be an integer >= 1.*got 0.*substeps=4"),
        ({"substeps": 2.0}, r"substeps must be an integer >= 1.*2\.0.*type float"),
        ({"substeps": True}, r"substeps must be an integer.*type bool"),
        ({"baumgarte": -1.0}, r"baumgarte must be >= 0.*got -1\.0.*baumgarte=20\.0"),
        ({"baumgarte": "20"}, r"baumgarte must be a real number.*'20'"),
        ({"residual_limit": 0.0}, r"residual_limit must be > 0.*got 0\.0"),
        ({"residual_limit": float("nan")}, r"residual_limit must be a finite.*nan"),
        ({"pull_tolerance": -1e-9}, r"pull_tolerance must be >= 0.*-1e-09"),
        ({"mode": "rk4"}, r"mode must be one of 'continuous', 'sampled', got 'rk4'"),
        ({"mode": 1}, r"mode must be one of .*got 1\."),
        ({"contact_check": "loud"}, r"contact_check must be one of 'raise', 'warn', 'ignore'"),
        ({"torque_limits": "saturate"}, r"torque_limits must be one of 'clip', 'ignore'"),
        ({"constraint": "circle"}, r"constraint must be a motionforce Constraint.*'circle'"),
        ({"plant": "planar"}, r"plant must be a motionforce Robot.*'planar'"),
    ],
)
def test_simulator_rejects_a_bad_option(planar: Robot, options: dict[str, Any], match: str) -> None:
    ctrl = _bad(planar)[0]
    with pytest.raises(SimulationOptionError, match=match):
        Simulator(ctrl, **options)


def test_simulator_rejects_a_non_controller() -> None:
    with pytest.raises(SimulationOptionError, match=r"controller must be a MotionForceController"):
        Simulator("ctrl")  # type: ignore[arg-type]


def test_simulator_rejects_a_plant_with_other_joints(planar: Robot) -> None:
    three = Robot.from_urdf(planar_arm_urdf(3), "ee", workspace="xy", gravity=GRAVITY)
    with pytest.raises(SimulationOptionError, match=r"plant .* has joints .*nq=3.*same joints"):
        Simulator(_bad(planar)[0], plant=three)


def test_simulator_rejects_a_plant_with_another_workspace(planar: Robot) -> None:
    other = Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xyz", gravity=GRAVITY)
    with pytest.raises(SimulationOptionError, match=r"workspace \('x', 'y', 'z'\)"):
        Simulator(_bad(planar)[0], plant=other)


def test_simulator_option_errors_are_value_errors(planar: Robot) -> None:
    with pytest.raises(ValueError, match="dt"):
        Simulator(_bad(planar)[0], dt=0.0)


RUN_CASES: list[tuple[dict[str, Any], type[Exception], str]] = [
    ({"t_final": None}, SimulationOptionError, r"run\(\) needs t_final.*run\(t_final=2\.0\)"),
    ({"t_final": 0.0}, SimulationOptionError, r"t_final = 0\.0 s must be after t0 = 0\.0 s"),
    ({"t_final": 1.0, "t0": 2.0}, SimulationOptionError, r"must be after t0 = 2\.0.*t_final=3\.0"),
    ({"t_final": "2"}, SimulationOptionError, r"t_final must be a real number.*'2'"),
    ({"t_final": float("nan")}, SimulationOptionError, r"t_final must be a finite number"),
    ({"t0": True}, SimulationOptionError, r"t0 must be a real number.*True"),
    ({"dt": 10.0}, SimulationOptionError, r"dt = 10\.0 s is longer than .* span.*= 2\.0 s"),
    ({"dt": 2.5e-3, "t_final": 2e-3}, SimulationOptionError, r"smaller dt \(e\.g\. dt=2e-05\)"),
    ({"log_every": 0}, SimulationOptionError, r"log_every must be an integer >= 1.*got 0"),
    ({"log_every": -2}, SimulationOptionError, r"log_every must be an integer >= 1.*got -2"),
    ({"log_every": 1.5}, SimulationOptionError, r"log_every must be an integer.*type float"),
    ({"log_every": True}, SimulationOptionError, r"log_every must be an integer.*type bool"),
    ({"progress": "yes"}, SimulationOptionError, r"progress must be True, False or None"),
    ({"q0": np.zeros(3)}, ShapeError, r"q0 must have shape \(2,\), got shape \(3,\)"),
    ({"v0": [[0.0, 0.0]]}, ShapeError, r"v0 must have shape \(2,\), got shape \(1, 2\)"),
    ({"q0": ["1.0", "-2.0"]}, ShapeError, r"q0 must be a real numeric vector .*got text.*Pass a"),
    ({"q0": np.array([1.0 + 1j, -2.0])}, ShapeError, r"q0 must be a real .*got complex"),
    ({"v0": [True, False]}, ShapeError, r"v0 must be a real numeric vector .*got booleans"),
    ({"v0": [0.0, [1.0, 2.0]]}, ShapeError, r"v0 must be a real numeric vector.*omit q0 and v0"),
    ({"v0": [0.0, float("nan")]}, NonFiniteError, r"v0 contains a non-finite value"),
    ({"v0": None}, SimulationOptionError, r"q0 was given but v0 is None; pass both"),
    ({"v0": [1e200, 0.0]}, SimulationOptionError, r"not finite at the initial state.*1e\+200"),
    ({"q0": "off"}, ContactLostError, r"initial state is not on the surface"),
]


def _run_case(planar: Robot, case: dict[str, Any]) -> tuple[MotionForceController, Any]:
    ctrl, q0, v0 = _bad(planar)
    case = dict(case)
    sim = Simulator(ctrl, dt=case.pop("dt", 1e-3))
    kwargs: dict[str, Any] = {"q0": q0, "v0": v0, "t_final": 2.0, **case}
    if isinstance(kwargs["q0"], str) and kwargs["q0"] == "off":
        kwargs["q0"] = q0 + np.array([0.0, 0.05])
    return ctrl, lambda: sim.run(**kwargs)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy overflow for |v0| = 1e200
@pytest.mark.parametrize(("case", "error", "match"), RUN_CASES)
def test_run_rejects_a_bad_argument(
    planar: Robot, case: dict[str, Any], error: type[Exception], match: str
) -> None:
    _, call = _run_case(planar, case)
    with pytest.raises(error, match=match):
        call()


def _drive(ctrl: MotionForceController, steps: int) -> None:
    """A few compute() calls off the reference, so that integrals and time are non-trivial."""
    q, v, _ = _paper_ref(0.0)
    for i in range(steps):
        ctrl.compute(1e-3 * i, q + 0.01 * i, v, np.array([3.0, 4.0]))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy overflow for |v0| = 1e200
@pytest.mark.parametrize(("case", "error", "match"), RUN_CASES)
def test_a_rejected_run_leaves_the_controller_untouched(
    planar: Robot, case: dict[str, Any], error: type[Exception], match: str
) -> None:
    ctrl, call = _run_case(planar, case)
    twin = _planar_ctrl(planar, ConstraintForce(5.0))
    _drive(ctrl, 5)
    _drive(twin, 5)
    with pytest.raises(error):
        call()
    q, v, _ = _paper_ref(0.0)
    args = (6e-3, q + 0.06, v, np.array([3.0, 4.0]))
    np.testing.assert_allclose(ctrl.compute(*args), twin.compute(*args), rtol=0, atol=0)
    np.testing.assert_allclose(ctrl.integral_state, twin.integral_state, rtol=0, atol=0)


def test_sampled_run_rejects_a_control_period_longer_than_the_span(planar: Robot) -> None:
    ctrl, q0, v0 = _bad(planar)
    sim = Simulator(ctrl, mode="sampled", control_period=0.5)
    with pytest.raises(SimulationOptionError, match=r"control_period = 0\.5 s is longer"):
        sim.run(q0, v0, 0.2)


# ---------------------------------------------------------------------- the plant is its own
@pytest.fixture(scope="module")
def heavy_plant_run(planar: Robot) -> dict[str, Any]:
    """Controller on the nominal arm, plant with both link masses +20 % (continuous mode)."""
    heavy = Robot.from_urdf(
        planar_arm_urdf(2, masses=[1.2, 1.2]), "ee", workspace="xy", gravity=GRAVITY
    )
    ctrl = _planar_ctrl(planar, ConstraintForce(5.0))
    q0, v0, _ = _paper_ref(0.0)
    log = Simulator(ctrl, plant=heavy, dt=1e-3).run(q0 + np.array([0.05, 0.0]), v0, 0.3)
    return {"log": log, "heavy": heavy}


def _newton_residual(log: SimulationLog, robot: Robot) -> np.ndarray:
    """``ID(q, v, a) - tau + J_E' omega_c`` by RNEA on ``robot``, ``a`` by central differences.

    The surface pushes the arm with ``-omega_c``, so the plant's law is ``D a + H = tau -
    J_E' omega_c``. Central differences of ``v`` at dt = 1 ms err by ``dt^2/6 v'''``
    (~1e-6 rad/s^2 here), far below the 1e-3 N m tolerance.
    """
    dt = log.t[1] - log.t[0]
    model = robot.model
    data = model.createData()
    res = []
    for i in range(1, len(log.t) - 1):
        a = (log.v[i + 1] - log.v[i - 1]) / (2 * dt)
        tau_id = pin.rnea(model, data, log.q[i], log.v[i], a)
        J = robot.state_at(log.q[i], log.v[i]).J_E
        res.append(tau_id - log.tau[i] + J.T @ log.wrench[i])
    return np.array(res)


def test_heavier_plant_obeys_its_own_equations_of_motion(heavy_plant_run: dict[str, Any]) -> None:
    res = _newton_residual(heavy_plant_run["log"], heavy_plant_run["heavy"])
    np.testing.assert_allclose(res, 0.0, rtol=0, atol=1e-3)


def test_heavier_plant_does_not_obey_the_controller_model(
    planar: Robot, heavy_plant_run: dict[str, Any]
) -> None:
    # 20 % of the gravity torque of the outer link alone is ~0.2 * 9.81 * 0.5 N m ~ 1 N m
    res = _newton_residual(heavy_plant_run["log"], planar)
    assert np.abs(res).max() > 0.5


def test_heavier_plant_leaves_a_force_error(heavy_plant_run: dict[str, Any]) -> None:
    # with an exact model the force error is zero to 1e-7 N (eqn 4.23); +20 % mass is visible
    assert np.abs(heavy_plant_run["log"].force_error).max() > 1e-2


def test_simulator_with_the_controller_robot_does_not_write_its_data(planar: Robot) -> None:
    # the plant is the controller's very Robot: the simulator still factorises in its own Data
    ctrl = _planar_ctrl(planar, ConstraintForce(5.0))
    data = ctrl.state.data  # pinocchio's Cholesky factors of D live in data.U and data.D
    before = np.array(data.U, copy=True), np.array(data.D, copy=True)
    q0, v0, _ = _paper_ref(0.0)
    Simulator(ctrl, dt=1e-3).run(q0, v0, 0.005)
    np.testing.assert_array_equal(data.U, before[0])
    np.testing.assert_array_equal(data.D, before[1])


def test_shared_terms_equal_the_plants_own_terms(planar: Robot) -> None:
    # the controller's own robot (terms shared with the controller) against an identical
    # arm loaded separately (terms computed by the plant's own state): the same motion
    twin = Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xy", gravity=GRAVITY)
    q0, v0, _ = _paper_ref(0.0)
    q0 = q0 + np.array([0.05, 0.0])
    logs = [
        Simulator(_planar_ctrl(planar, ConstraintForce(5.0)), plant=p, dt=1e-3).run(q0, v0, 0.05)
        for p in (None, twin)
    ]
    np.testing.assert_allclose(logs[0].q, logs[1].q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(logs[0].wrench, logs[1].wrench, rtol=0, atol=1e-11)


# ---------------------------------------------------------------------- real contacts
# The block (tests/_block.py) has a diagonal mass matrix: the force loop and the motion are
# decoupled, so even with friction the normal force is the desired one exactly (eqn 4.23) and
# the friction is the closed form mu F_n v / sqrt(v^2 + v_s^2) + b v of the block's speed.
FLOOR = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
SLIDE = 0.3  # m/s


def _block_ctrl(force: Any = None) -> MotionForceController:
    ref = JointFunction(
        lambda t: (np.array([SLIDE * t, 0.0]), np.array([SLIDE, 0.0]), np.zeros(2)), 2
    )
    # the paper's law (no friction compensation): these tests check the plant's friction
    return MotionForceController(
        block(),
        FLOOR,
        ref,
        force or ConstraintForce(10.0),
        Gains.from_poles([-20] * 3, kf=0.5),
        friction=None,
    )


def _friction_closed_form(log: SimulationLog, fr: Friction) -> np.ndarray:
    v = log.v[:, 0]  # the block's (and the end-effector's) sliding speed, m/s
    fn = -log.wrench[:, 1]
    return fr.mu * fn * v / np.sqrt(v**2 + fr.slip_velocity**2) + fr.viscous * v


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_friction_on_a_sliding_block_is_coulomb_plus_viscous(mode: str) -> None:
    fr = Friction(0.3, viscous=2.0, slip_velocity=1e-3)
    sim = Simulator(_block_ctrl(), mode=mode, friction=fr, dt=1e-3, substeps=2)  # type: ignore[arg-type]
    log = sim.run(np.array([0.0, 0.0]), np.array([0.25, 0.0]), 0.2)
    assert log.friction is not None and np.abs(log.v[:, 0] - SLIDE).max() > 0.01
    # continuous mode: the force loop is closed exactly, friction included
    start = 0 if mode == "continuous" else 20  # sampled: the error shrinks by K_F per period
    np.testing.assert_allclose(log.normal_force[start:], 10.0, rtol=0, atol=FORCE_ATOL)
    np.testing.assert_allclose(log.wrench[start:, 1], -10.0, rtol=0, atol=FORCE_ATOL)
    expected = _friction_closed_form(log, fr)
    np.testing.assert_allclose(log.wrench[:, 0], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(log.friction[:, 0], expected, rtol=1e-12, atol=1e-12)
    assert log.in_contact.all() and log.lift_offs == 0


def test_friction_drives_the_motion_error_as_a_forced_lti() -> None:
    # e = x_D - x obeys e'' + K_D e' + K_P e + K_I int e = F_fr / M_x on the block: check the
    # residual of that ODE from the logged e, e', int e and a central difference of e'
    fr = Friction(0.2, viscous=1.0)
    ctrl = _block_ctrl()
    log = Simulator(ctrl, friction=fr, dt=1e-3).run(np.zeros(2), np.array([0.25, 0.0]), 0.2)
    g = ctrl.gains
    e, ed, ie = log.e[:, 0], log.e_dot[:, 0], log.integral[:, 0]
    edd = (ed[2:] - ed[:-2]) / (2e-3)
    lhs = edd + float(g.kd[0]) * ed[1:-1] + float(g.kp[0]) * e[1:-1] + float(g.ki[0]) * ie[1:-1]
    # the central difference errs by dt^2 e^(4) / 6 ~ 1e-6 * 20^4 * 0.05 / 6 ~ 1e-3 early on
    np.testing.assert_allclose(lhs, log.friction[1:-1, 0] / MX, rtol=0, atol=1e-3)
    assert np.abs(log.friction[:, 0] / MX).min() > 0.5  # the residual bound is meaningful


def test_zero_friction_changes_nothing(planar: Robot) -> None:
    q0, v0, _ = _paper_ref(0.0)
    runs = [
        Simulator(_planar_ctrl(planar, ConstraintForce(5.0)), dt=1e-3, friction=f).run(q0, v0, 0.02)
        for f in (None, Friction(0.0))
    ]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].wrench, runs[1].wrench)
    assert runs[0].friction is None and not runs[0].compliant


def _arm_on_table(planar: Robot, gap: float) -> tuple[Plane, np.ndarray, np.ndarray]:
    q = np.array([0.6, -1.6])
    n = np.array([0.0, 1.0, 0.0])
    p = planar.state_at(q).position
    table = Plane(p - gap * n, n)
    q_on, _ = ConstraintManifold(planar, table).project(q, 0.0, np.zeros(2))
    return table, np.asarray(q_on, dtype=float), q


def _compliant_press(
    planar: Robot, force: Any, t_final: float, check: str = "raise", mode: str = "continuous"
) -> SimulationLog:
    k = 1e5
    table, q_on, q_above = _arm_on_table(planar, gap=2e-3)  # starts 2 mm above the table
    ctrl = MotionForceController(
        planar, table, FixedJoint(q_on), force, Gains.from_poles([-20] * 3, kf=0.5)
    )
    sim = Simulator(
        ctrl,
        contact=CompliantContact(k, damping=600.0),
        contact_check=check,  # type: ignore[arg-type]
        mode=mode,  # type: ignore[arg-type]
        dt=1e-3,
        substeps=4,
    )
    return sim.run(q_above, np.zeros(2), t_final)


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_compliant_approach_settles_at_the_desired_force_and_penetration(
    planar: Robot, mode: str
) -> None:
    log = _compliant_press(planar, ConstraintForce(10.0), 0.5, mode=mode)
    assert not log.in_contact[0] and log.penetration[0] == pytest.approx(-2e-3, rel=1e-9)
    assert log.in_contact[-1] and log.lift_offs == 0 and log.compliant
    # at any equilibrium the law gives omega_c = omega_cD; the spring then sits at F / k
    assert log.normal_force[-1] == pytest.approx(10.0, rel=1e-4)
    assert log.penetration[-1] == pytest.approx(10.0 / 1e5, rel=1e-4)
    assert {"in_contact", "penetration", "normal_force"} <= set(log.columns())


def _push_then_pull(M: pin.SE3, t: float) -> np.ndarray:
    return np.array([0.0, -10.0 if t < 0.15 else 10.0])  # pressing 10 N, then pulling


def test_compliant_lift_off_is_reported_and_counted(planar: Robot) -> None:
    with pytest.raises(ContactLostError, match="lifted off"):
        _compliant_press(planar, WrenchFunction(_push_then_pull), 0.25)
    with pytest.warns(ContactWarning, match="lifted off"):
        log = _compliant_press(planar, WrenchFunction(_push_then_pull), 0.25, check="warn")
    assert log.lift_offs == 1 and log.in_contact[100] and not log.in_contact[-1]
    assert log.penetration[-1] < 0 and log.normal_force[-1] == 0.0


@pytest.mark.parametrize(
    ("mode", "match"),
    [("continuous", r"Use dt <= \S+ s"), ("sampled", r"Use substeps >= \d+ \(now 4\)")],
)
def test_compliant_step_beyond_rk4_stability_is_rejected(mode: str, match: str) -> None:
    sim = Simulator(
        _block_ctrl(),
        contact=CompliantContact(1e9),
        mode=mode,
        dt=1e-3,  # type: ignore[arg-type]
    )
    with pytest.raises(SimulationOptionError, match=match):
        sim.run(np.zeros(2), np.zeros(2), 0.01)


def test_bad_contact_options_are_rejected() -> None:
    with pytest.raises(SimulationOptionError, match="contact must be"):
        Simulator(_block_ctrl(), contact="soft")  # type: ignore[arg-type]
    with pytest.raises(SimulationOptionError, match="friction must be"):
        Simulator(_block_ctrl(), friction=0.3)  # type: ignore[arg-type]


@pytest.mark.parametrize("scale", [1.2, 0.8])
def test_mass_error_force_integral_settles_at_the_projected_gravity_mismatch(
    planar: Robot, scale: float
) -> None:
    # the plant's links `scale` times the model's: at rest the controller's gravity torque is
    # off by dtau = g_model - g_plant. The law's torque splits it into the motion range
    # D J_g u and the contact normal A' x (A J_g = 0), so the force integral must hold the
    # normal part x = (A D^-1 dtau) / (A D^-1 A'), computed here with Pinocchio's own
    # gravity and mass matrix of the two models
    table, q_on, _ = _arm_on_table(planar, gap=0.0)
    plant = planar.with_scaled_inertias(scale)
    gains = Gains.from_poles([-20.0] * 3, force="robust")
    ctrl = MotionForceController(
        planar, table, FixedJoint(q_on), ConstraintForce(10.0, ramp_time=0.05), gains,
        control_period=1e-3,
    )  # fmt: skip
    k = 1e5
    sim = Simulator(
        ctrl, plant=plant, mode="sampled", control_period=1e-3, substeps=2,
        contact=CompliantContact(k, damping=600.0), contact_check="ignore",
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the lighter plant lifts off at the start
        log = sim.run(q_on, np.zeros(2), 0.4)
    q = log.q[-1]
    n = np.array([0.0, 1.0, 0.0])
    model, pm = planar.model, plant.model
    dtau = pin.computeGeneralizedGravity(model, model.createData(), q) - (
        pin.computeGeneralizedGravity(pm, pm.createData(), q)
    )
    data = pm.createData()
    D = pin.crba(pm, data, q)
    J = pin.computeFrameJacobian(pm, data, q, pm.getFrameId("ee"), pin.LOCAL_WORLD_ALIGNED)
    A = n @ J[:3]
    lift = float(A @ np.linalg.solve(D, dtau)) / float(A @ np.linalg.solve(D, A))
    assert abs(lift) > 1.0  # the mismatch is not negligible (sign: + lifts the tool)
    pressing = -float(ctrl.force_integral_state[:2] @ n[:2]) * float(gains.kfi[0])
    assert pressing == pytest.approx(lift, rel=1e-3)
    assert log.normal_force[-1] == pytest.approx(10.0, rel=1e-4)
    assert log.penetration[-1] == pytest.approx(10.0 / k, rel=1e-3)


# ---------------------------------------------------------------------- wrench noise
NOISE = 0.2  # N, per axis


def _noisy_run(planar: Robot, seed: int = 3) -> SimulationLog:
    ctrl = MotionForceController(
        planar,
        Circle(radius=L),
        JointFunction(_paper_ref, 2),
        WrenchFunction(lambda M, t: 5.0 * _radial(M.translation[:2])),
        Gains.from_poles([-5, -5, -5], kf=0.5),
        friction=None,
    )
    sim = Simulator(
        ctrl, mode="sampled", control_period=1e-3, substeps=2, wrench_noise=NOISE, noise_seed=seed
    )
    q0, v0, _ = _paper_ref(0.0)
    return sim.run(q0, v0, 1.5)


@pytest.fixture(scope="module")
def noisy_log(planar: Robot) -> SimulationLog:
    return _noisy_run(planar)


def test_noise_force_error_is_kf_sigma_over_sqrt_one_minus_kf_squared(
    noisy_log: SimulationLog,
) -> None:
    # stiff sampled loop: e_k = -K_F (e_{k-1} + n_{k-1}), so var e = K_F^2 s^2 / (1 - K_F^2)
    keep = noisy_log.t > 0.05
    radial = _radial(noisy_log.position[keep, :2])
    e = np.einsum("ij,ij->i", noisy_log.force_error[keep, :2], radial)
    predicted = 0.5 * NOISE / np.sqrt(1.0 - 0.25)
    np.testing.assert_allclose(np.sqrt(np.mean(e**2)), predicted, rtol=0.05)  # 1450 samples: ~2.5%


def test_the_same_noise_seed_gives_the_same_run(planar: Robot, noisy_log: SimulationLog) -> None:
    short = _noisy_run(planar)
    np.testing.assert_array_equal(short.wrench_measured, noisy_log.wrench_measured)


@pytest.mark.parametrize(
    ("options", "word"),
    [
        ({"wrench_noise": 0.2}, "mode='sampled'"),
        ({"wrench_noise": -0.1, "mode": "sampled"}, ">= 0"),
        ({"wrench_noise": [0.1] * 5, "mode": "sampled"}, "per workspace axis"),
        ({"wrench_noise": 0.1, "mode": "sampled", "noise_seed": 1.5}, "noise_seed"),
    ],
)
def test_bad_wrench_noise_is_a_simulation_option_error(
    planar: Robot, options: dict[str, Any], word: str
) -> None:
    ctrl = _planar_ctrl(planar, WrenchFunction(lambda M, t: 5.0 * _radial(M.translation[:2])))
    with pytest.raises(SimulationOptionError, match=re.escape(word)):
        Simulator(ctrl, **options)
