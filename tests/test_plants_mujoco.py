"""MujocoPlant: the controller's loop against MuJoCo (tracking, contact loss, sensor, options).

The tracking case is the issue's must-show (``benchmarks/bench_mujoco.py``, loaded here so
the benchmark and the test run the same case), over a shorter time: the force ramp and
the acceleration phase of the circle.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from _bench import load_benchmark

from motionforce import SimulationLog
from motionforce.constraints import Plane
from motionforce.errors import ContactLostError, ContactWarning, PlantOptionError

mujoco = pytest.importorskip("mujoco")

from motionforce.plants import ContactSettings  # noqa: E402
from motionforce.plants.mujoco import MujocoLog, MujocoPlant, run_on_mujoco  # noqa: E402


def _bench() -> Any:
    return load_benchmark("bench_mujoco")


BENCH = _bench()
#: the notes' setting for moving surfaces: solimp dmin 0.95
BENCH_CONTACT_MOVING = ContactSettings(solimp=(0.95, 0.99, 0.001, 0.5, 2.0))


@pytest.fixture(scope="module")
def panda() -> Any:
    return BENCH.circle_case("panda")


@pytest.fixture(scope="module")
def ur5() -> Any:
    return BENCH.circle_case("ur5")


def _run(case: Any, t_final: float, **options: Any) -> MujocoLog:
    plant = MujocoPlant(case.robot, options.pop("constraint", case.plane), **options)
    q0, v0 = case.start()
    return plant.run(case.controller(), case.reference.t0 + t_final, q0=q0, v0=v0)


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_frictionless_stiff_contact_meets_the_must_show_figures(
    name: str, request: pytest.FixtureRequest
) -> None:
    case = request.getfixturevalue(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ContactWarning)  # no lift-off after the start
        log = _run(case, 0.3)
    f = BENCH.figures(case, log, wall=1.0, after=0.15)
    assert f.tangential_rms <= 20e-6
    assert f.force_rms <= 10e-3
    assert log.contact_loss_steps == 0
    assert bool(np.all(log.in_contact[log.t >= 0.01]))
    # the contact is stiff: the tool sits micrometres deep (positive penetration), and the
    # controller's h at the measured pose is minus that depth (the surface at the tool offset)
    w = log.t >= 0.15
    assert 0.0 < float(np.mean(log.penetration[w])) < 5e-6
    assert -log.h[w, 0] == pytest.approx(log.penetration[w], abs=1e-8)


def test_the_log_is_a_simulation_log_that_exports(panda: Any, tmp_path: Path) -> None:
    log = _run(panda, 0.01)
    assert isinstance(log, SimulationLog)
    assert log.t.shape == (11,) and log.q.shape == (11, 7) and log.wrench.shape == (11, 6)
    log.to_csv(tmp_path / "run.csv")
    header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "q1"] and "fz" in header and "motion_leak" in header


def test_a_surface_below_the_controllers_is_a_reported_contact_loss(panda: Any) -> None:
    # the real table is 5 mm lower than the controller believes: the tool never touches
    low = Plane(panda.plane.point - np.array([0.0, 0.0, 0.005]), panda.plane.normal)
    with pytest.warns(ContactWarning, match="lost contact"):
        log = _run(panda, 0.02, constraint=low)
    assert log.contact_loss_steps > 0 and log.lost_contact
    assert 0.0 < log.first_contact_loss < 0.02
    with pytest.raises(ContactLostError, match="lost contact"):
        _run(panda, 0.02, constraint=low, contact_check="raise")


@pytest.mark.filterwarnings("ignore::motionforce.errors.ContactWarning")
def test_the_sensor_noise_is_seeded_and_of_the_given_size(panda: Any) -> None:
    sigma = 0.2
    # (noise on a force ramping from 0 N lifts the tool for a few steps: warnings ignored)
    a = _run(panda, 0.05, wrench_noise=sigma, noise_seed=7)
    b = _run(panda, 0.05, wrench_noise=sigma, noise_seed=7)
    c = _run(panda, 0.05, wrench_noise=sigma, noise_seed=8)
    assert np.array_equal(a.wrench_measured, b.wrench_measured)
    assert not np.array_equal(a.wrench_measured, c.wrench_measured)
    # the moments are far from the contact dynamics' reach: their noise is the noise itself
    moments = a.wrench_measured[1:, 3:] - a.wrench[:-1, 3:]
    assert float(np.std(moments)) == pytest.approx(sigma, rel=0.15)


def test_a_sensor_delay_gives_the_controller_the_first_sample_meanwhile(panda: Any) -> None:
    log = _run(panda, 0.01, sensor_delay=3e-3)
    assert np.array_equal(log.wrench_measured[:4], np.repeat(log.wrench_measured[:1], 4, 0))
    assert np.any(log.wrench_measured[4:] != log.wrench_measured[0])


def test_a_loop_latency_holds_the_previous_torque(panda: Any) -> None:
    log = _run(panda, 0.005, latency=2e-3)
    # the torque logged at t is the one applied then: zero until the first command arrives
    assert np.all(log.tau[:2] == 0.0) and np.any(log.tau[2] != 0.0)


def test_run_on_mujoco_runs_a_worked_examples_pieces(panda: Any) -> None:
    q0, v0 = panda.start()
    log = run_on_mujoco(
        panda.robot, panda.plane, panda.controller(), 0.01, tool_radius=0.01, q0=q0, v0=v0
    )
    assert isinstance(log, MujocoLog) and log.t[-1] == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"contact_check": "maybe"}, "contact_check"),
        ({"torque_limits": "soft"}, "torque_limits"),
        ({"latency": 1.5e-3}, "latency"),
        ({"latency": -1.0}, "latency"),
        ({"wrench_noise": -0.1}, "wrench_noise"),
        ({"wrench_noise": [0.1, 0.2]}, "wrench_noise"),
        ({"noise_seed": 1.5}, "noise_seed"),
        ({"loss_force": math.nan}, "loss_force"),
        ({"timestep": -1e-3}, "timestep"),
    ],
)
def test_bad_plant_options_are_refused(panda: Any, kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(PlantOptionError, match=match):
        MujocoPlant(panda.robot, panda.plane, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"control_period": 1.5e-3}, "control_period"),
        ({"control_period": 0.0}, "control_period"),
        ({"t_final": -1.0}, "t_final"),
        ({"log_every": 0}, "log_every"),
    ],
)
def test_bad_run_options_are_refused(panda: Any, kwargs: dict[str, Any], match: str) -> None:
    plant = MujocoPlant(panda.robot, panda.plane)
    args = {"t_final": 0.01, **kwargs}
    with pytest.raises(PlantOptionError, match=match):
        plant.run(panda.controller(), **args)


def test_a_sensor_delay_that_is_not_whole_periods_is_refused(panda: Any) -> None:
    plant = MujocoPlant(panda.robot, panda.plane, sensor_delay=1.5e-3)
    with pytest.raises(PlantOptionError, match="sensor_delay"):
        plant.run(panda.controller(), 0.01)


def test_a_moving_surface_body_keeps_to_its_motion_within_a_step(panda: Any) -> None:
    # the prescribed acceleration is applied too: one free step from the motion's state at
    # t lands on the motion at t + dt (to the step's O(dt^3) error), not on a straight line
    from motionforce.constraints import Moving, Oscillation

    motion = Oscillation((0.0, 0.0, 1.0), 0.02, math.pi)
    far = Plane(panda.plane.point - np.array([0.0, 0.0, 0.5]), panda.plane.normal)  # no contact
    plant = MujocoPlant(panda.robot, Moving(far, motion))
    q_far = panda.robot.q_ref.copy()
    plant.set_state(q_far, np.zeros(panda.robot.nv), 0.3)
    z0 = float(plant.data.body("mf_surface").xpos[2])
    assert z0 == pytest.approx(float(motion.placement(0.3).translation[2]), abs=1e-15)
    plant.data.qfrc_applied[: panda.robot.nv] = 0.0
    mujoco.mj_step(plant.model, plant.data)
    mujoco.mj_kinematics(plant.model, plant.data)
    z1 = float(plant.data.body("mf_surface").xpos[2])
    exact = float(motion.placement(0.3 + plant.timestep).translation[2])
    straight = z0 + plant.timestep * float(motion.velocity(0.3)[2])
    assert abs(z1 - exact) < 1e-9 < abs(straight - exact)  # jerk term: a w^3 dt^3 / 6


def test_a_moving_plane_is_tracked_without_contact_loss(panda: Any) -> None:
    from motionforce import JointFunction, MotionForceController
    from motionforce.constraints import Moving, Oscillation

    moving = Moving(panda.plane, Oscillation((0.0, 0.0, 1.0), 0.005, math.pi))

    def joints(t: float) -> tuple[Any, Any, Any]:
        # the fixed plane's joint path: on the moving plane q2 follows the surface (q1 only
        # is tracked), so the task reference of the fixed plane is used as joint reference
        s = panda.reference.sample(t)
        return s.q, s.v, s.a

    motion = JointFunction(joints, panda.robot.nq)
    ctrl = MotionForceController(
        panda.robot, moving, motion, panda.force, panda.gains, control_period=1e-3
    )
    plant = MujocoPlant(panda.robot, moving, contact=BENCH_CONTACT_MOVING, contact_check="raise")
    q0, v0 = panda.start()
    log = plant.run(ctrl, 0.3, q0=q0, v0=v0)
    w = log.t >= 0.15
    normal_error = (log.wrench_desired - log.wrench)[w, 2]
    assert log.contact_loss_steps == 0
    assert float(np.sqrt(np.mean(normal_error**2))) < 0.1  # N; 10 N pressed


# ---------------------------------------------------------------------- the Plant protocol
def test_mujoco_plant_implements_the_plant_protocol(panda: Any) -> None:
    from motionforce.plants import Plant

    plant = MujocoPlant(panda.robot, panda.plane)
    assert isinstance(plant, Plant)
    q0, v0 = panda.start()
    plant.reset(q0, v0, 0.25)
    q, v = plant.state()
    assert plant.time == 0.25 and np.allclose(q, q0) and np.allclose(v, v0)


def test_advance_from_rest_follows_the_free_dynamics(panda: Any) -> None:
    """One 1 ms step without torque from rest, far from the table: v = aba(q, 0, 0) dt to
    first order (Pinocchio's articulated-body algorithm, an independent engine)."""
    import pinocchio as pin

    r = panda.robot
    plant = MujocoPlant(r, None)
    q0 = r.q_ref
    plant.reset(q0, np.zeros(r.nv))
    dt = 1e-3
    plant.advance(np.zeros(r.nv), dt)
    qdd = pin.aba(r.model, r.model.createData(), q0, np.zeros(r.nv), np.zeros(r.nv))
    _, v = plant.state()
    assert plant.time == pytest.approx(dt)
    assert np.allclose(v, qdd * dt, rtol=1e-3, atol=1e-6)


def test_advance_rejects_bad_torques_and_durations(panda: Any) -> None:
    from motionforce.errors import ShapeError

    plant = MujocoPlant(panda.robot, panda.plane)
    q0, v0 = panda.start()
    plant.reset(q0, v0)
    with pytest.raises(ShapeError, match="tau"):
        plant.advance(np.zeros(3), 1e-3)
    with pytest.raises(PlantOptionError, match="whole number"):
        plant.advance(np.zeros(panda.robot.nv), 1.5e-3)
    assert plant.time == 0.0  # unchanged


def test_contact_wrench_balances_the_pressing_torque(panda: Any) -> None:
    """At rest on the table with tau = H - J' F (a push F down), the contact gives back F."""
    r = panda.robot
    plant = MujocoPlant(r, panda.plane, contact=ContactSettings(solref=(0.02, 1.0)))
    q0, _ = panda.start()
    st = r.state_at(q0)
    push = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])  # the tool pushes down with 10 N
    tau = st.H + st.J_E.T @ push
    plant.reset(q0, np.zeros(r.nv))
    plant.advance(tau, 2e-3)
    assert plant.in_contact()
    assert plant.contact_wrench()[2] == pytest.approx(-10.0, rel=0.05)


def test_remove_surface_takes_the_table_away_until_reset(panda: Any) -> None:
    r = panda.robot
    plant = MujocoPlant(r, panda.plane, contact=ContactSettings(solref=(0.02, 1.0)))
    q0, _ = panda.start()
    st = r.state_at(q0)
    tau = st.H + st.J_E.T @ np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    plant.reset(q0, np.zeros(r.nv))
    plant.advance(tau, 2e-3)
    plant.remove_surface()
    assert not plant.in_contact() and np.all(plant.contact_wrench() == 0.0)
    plant.advance(tau, 5e-3)
    assert plant.surface_removed and not plant.in_contact()
    plant.reset(q0, np.zeros(r.nv))
    plant.advance(tau, 2e-3)
    assert not plant.surface_removed and plant.in_contact()
