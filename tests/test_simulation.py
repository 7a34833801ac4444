"""Closed-loop tests of :class:`motionforce.Simulator` against the paper's predictions.

* Continuous mode, exact model: every independent coordinate's error obeys
  ``e'' + K_D e' + K_P e + K_I int e = 0`` (eqn 4.20), solved here with
  ``lti_error_solution`` (itself checked against closed forms in ``test_lti.py``), and the
  contact wrench equals the desired one (eqn 4.23); the end-effector stays on the surface,
  checked from its logged position with the surface equation written here.
* Sampled mode (ERRATA, Remark 4.3): the force error is multiplied by ``-K_F`` each period;
  with a low-pass ``alpha`` by ``1 - alpha (1 + K_F)``.
* Model mismatch, continuous mode: the motion does not depend on ``K_F`` and the force
  error scales exactly by ``1 / (1 + K_F)`` (derivation in the test's docstring).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from motionforce import (
    ConstraintForce,
    ConstraintManifold,
    Gains,
    JointFunction,
    LowPassWrenchFilter,
    MotionForceController,
    Robot,
    SampledForceLoopWarning,
    SimulationLog,
    Simulator,
    WrenchFunction,
    lti_error_solution,
    planar_arm_urdf,
)
from motionforce.constraints import Circle, Moving, Oscillation, Plane, Sphere
from motionforce.errors import ContactLostError, SaturationWarning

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
    """Section 5: y_D = 0.5 l sin t on the circle, q2 = -2 pi / 3 (ERRATA 5.5-5.8)."""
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
