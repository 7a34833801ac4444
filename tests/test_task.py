"""ContactTask and run_task: the phase sequence on the MuJoCo plant (short heights and
times, < 1 s simulated), bumpless transfer, the guarded speed, and bad inputs.

The figures are checked against what the plant measures (the true contact force, the
tool's positions), not against the task's own signals.
"""

from __future__ import annotations

import functools
import itertools
import math
import pickle
from typing import Any

import numpy as np
import pytest

import motionforce as mf
from motionforce.constraints import Moving, Plane
from motionforce.constraints.motion import Oscillation
from motionforce.errors import TaskOptionError
from motionforce.paths import Path
from motionforce.supervision import Supervision
from motionforce.task import (
    Approach,
    ContactTask,
    GuardedApproach,
    LiftOff,
    Phase,
    Press,
    Retract,
    TaskLog,
    run_task,
)

FORCE = 10.0
SPEED = 0.02  # m/s
HEIGHT = 0.004  # m: a short guarded approach (0.3 s at 2 cm/s)
T = 1e-3


def _segment(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    return np.asarray(a + s * (b - a))


@functools.cache
def _case() -> tuple[mf.Robot, Plane, mf.TaskReference]:
    robot = mf.Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    p0 = robot.state_at(robot.q_ref).position.copy()
    table = Plane(point=p0, normal=(0.0, 0.0, 1.0))
    a, b = p0.copy(), p0 + np.array([0.02, 0.0, 0.0])
    line = Path(functools.partial(_segment, a, b), name="2 cm line")  # (pickles)
    ref = mf.TaskReference(robot, table, line, 0.2, orientation="normal")
    return robot, table, ref


def small_task(**options: Any) -> ContactTask:
    """The Panda: 4 mm guarded approach at 2 cm/s, press 10 N, a 2 cm line, lift, retract."""
    _, _, ref = _case()
    settings: dict[str, Any] = {
        "approach": Approach(HEIGHT, 0.02),
        "guarded": GuardedApproach(speed=SPEED, max_depth=0.002, accel_time=0.02),
        "press": Press(0.1, 0.1),
        "lift_off": LiftOff(0.05),
        "retract": Retract(0.005, 0.1),
    }
    settings.update(options)
    return ContactTask(ref, FORCE, mf.Gains.from_poles([-20.0] * 3, kf=0.5), **settings)


def make_plant(task: ContactTask) -> Any:
    """MuJoCo with solref 0.02, a soft contact (benchmarks/bench_contact_task.py)."""
    from motionforce.plants import ContactSettings
    from motionforce.plants.mujoco import MujocoPlant

    return MujocoPlant(task.robot, task.surface, contact=ContactSettings(solref=(0.02, 1.0)))


@pytest.fixture(scope="module")
def full_run() -> tuple[ContactTask, TaskLog]:
    pytest.importorskip("mujoco")
    task = small_task()
    log = run_task(task, make_plant(task), 1.05, q0=task.approach_configuration)
    return task, log


def test_the_phases_run_in_order(full_run: tuple[ContactTask, TaskLog]) -> None:
    task, log = full_run
    order = [p for p, _, _ in log.spans()]
    assert order == [Phase.APPROACH, Phase.GUARDED, Phase.PRESS, Phase.PATH, Phase.LIFT_OFF,
                     Phase.RETRACT, Phase.DONE]  # fmt: skip
    starts = [t for _, t, _ in log.spans()[1:]]
    assert [e.t for e in task.events] == pytest.approx(starts)
    assert [(e.from_phase, e.to_phase) for e in task.events] == list(itertools.pairwise(order))
    assert not task.detections


def test_the_touch_is_declared_at_the_first_sample_of_contact_force(
    full_run: tuple[ContactTask, TaskLog],
) -> None:
    _, log = full_run
    touch = log.event(Phase.PRESS)
    assert touch is not None
    first = log.t[int(np.argmax(log.normal_force >= 1.0))]  # the plant's true force
    assert touch.t == pytest.approx(first)
    # and the tool touched at the height the surface is (h ~ 0 to a tenth of a mm)
    i = int(np.searchsorted(log.t, touch.t))
    assert abs(log.h[i]) < 1e-4


def test_the_guarded_approach_moves_along_the_normal_at_the_set_speed(
    full_run: tuple[ContactTask, TaskLog],
) -> None:
    _, log = full_run
    g = log.mask(Phase.GUARDED) & (log.normal_force <= 0.0)
    t, p = log.t[g], log.position[g]
    cruise = t >= t[0] + 0.05  # after the 20 ms acceleration and the blend
    vz = np.gradient(p[:, 2], t)[cruise]
    assert np.median(vz) == pytest.approx(-SPEED, rel=0.02)
    assert np.max(np.abs(p[cruise, :2] - p[cruise][0, :2])) < 2e-5  # a straight line


def test_the_force_reaches_the_target_within_1_percent(
    full_run: tuple[ContactTask, TaskLog],
) -> None:
    _, log = full_run
    path = log.mask(Phase.PATH)
    assert np.max(np.abs(log.normal_force[path] - FORCE)) <= 0.01 * FORCE


def test_the_peak_at_2_cm_per_s_stays_under_twice_the_target(
    full_run: tuple[ContactTask, TaskLog],
) -> None:
    _, log = full_run
    assert np.max(log.normal_force) <= 2.0 * FORCE


def test_lift_off_and_retract_leave_the_surface_by_the_retract_height(
    full_run: tuple[ContactTask, TaskLog],
) -> None:
    task, log = full_run
    done = log.mask(Phase.DONE)
    assert not np.any(log.in_contact[done])
    p_end = task.path.desired_position(task.path.t0 + task.path.duration)
    assert log.position[done][-1, 2] - p_end[2] == pytest.approx(0.005, abs=3e-4)


def test_the_switch_to_the_constrained_law_is_bumpless() -> None:
    task = small_task()
    free, law = task.controllers
    q = task.approach_configuration
    v = np.zeros(task.robot.nv)
    task.compute(0.0, q, v, np.zeros(6))
    task.compute(0.03, q, v, np.zeros(6))  # into the guarded approach
    assert task.phase is Phase.GUARDED
    rng = np.random.default_rng(1)
    v_touch = 0.01 * rng.standard_normal(task.robot.nv)
    press = np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0])  # 3 N pressing: a touch
    task.compute(0.031, task.touch_configuration, v_touch, press)
    assert task.phase is Phase.PRESS
    out = law.last_output
    assert np.max(np.abs(out.e)) < 1e-9 and np.max(np.abs(out.e_dot)) < 1e-9
    assert np.array_equal(law.integral_state, free.integral_state)  # carried over
    # the force ramps from the measured 3 N, not from 0
    assert task.signals.force_desired == pytest.approx(3.0)


def test_describe_lists_the_sequence() -> None:
    text = small_task().describe()
    for phase in ("approach", "guarded approach", "press", "path", "lift-off", "retract"):
        assert phase in text
    assert "10 N" in text and "20 mm/s" in text and "reaction: retract" in text


def test_bad_inputs_are_package_errors() -> None:
    robot, table, ref = _case()
    gains = mf.Gains.from_poles([-20.0] * 3, kf=0.5)
    with pytest.raises(TaskOptionError, match="TaskReference"):
        ContactTask("path", FORCE, gains)  # type: ignore[arg-type]
    with pytest.raises(TaskOptionError, match="force"):
        ContactTask(ref, -1.0, gains)
    with pytest.raises(TaskOptionError, match="speed"):
        GuardedApproach(speed=0.0)
    with pytest.raises(TaskOptionError, match="guarded must be a GuardedApproach"):
        ContactTask(ref, FORCE, gains, guarded=Press())  # type: ignore[arg-type]
    moving = Moving(table, Oscillation((0.0, 0.0, 1.0), 0.005, math.pi))
    p0 = robot.state_at(robot.q_ref).position
    moving_ref = mf.TaskReference(robot, moving, Path(lambda s: p0), 0.1)
    with pytest.raises(TaskOptionError, match="fixed surface"):
        ContactTask(moving_ref, FORCE, gains)


def test_time_going_back_and_a_non_plant_are_refused() -> None:
    task = small_task()
    q, v = task.approach_configuration, np.zeros(task.robot.nv)
    task.compute(0.01, q, v)
    with pytest.raises(TaskOptionError, match="time must not go back"):
        task.compute(0.0, q, v)
    with pytest.raises(TaskOptionError, match="Plant"):
        run_task(task, object(), 1.0)


def test_no_contact_is_a_detection() -> None:
    pytest.importorskip("mujoco")
    from motionforce.errors import NoContactWarning

    task = small_task(supervision=Supervision(reaction="hold"))
    plant = make_plant(task)
    with pytest.warns(NoContactWarning, match="without a touch"):
        log = run_task(task, plant, 0.5, q0=task.approach_configuration, remove_surface_at=0.0)
    assert task.phase is Phase.HOLD
    assert math.isclose(log.surface_removed_at, 0.0)


def test_the_wrench_filter_carries_over_the_switch_updated_once() -> None:
    flt = mf.LowPassWrenchFilter(0.5)
    task = small_task(wrench_filter=flt)
    q, v = task.approach_configuration, np.zeros(task.robot.nv)
    quiet = np.array([0.0, 0.0, -0.2, 0.0, 0.0, 0.0])  # below the 1 N touch
    task.compute(0.0, q, v, quiet)
    task.compute(0.03, q, v, quiet)
    y0 = flt.state
    press = np.array([0.0, 0.0, -4.0, 0.0, 0.0, 0.0])  # a touch (the raw reading decides)
    task.compute(0.031, task.touch_configuration, v, press)
    assert task.phase is Phase.PRESS
    np.testing.assert_allclose(flt.state, y0 + 0.5 * (press - y0), rtol=0, atol=1e-15)


def test_the_reference_after_the_touch_is_c2_and_joins_the_path_start() -> None:
    """The restarted reference: its velocity and acceleration are the finite differences of
    its position (C2), and it ends at rest at the path's start."""
    task = small_task()
    _, law = task.controllers
    q, v = task.approach_configuration, np.zeros(task.robot.nv)
    task.compute(0.0, q, v, np.zeros(6))
    task.compute(0.03, q, v, np.zeros(6))
    rng = np.random.default_rng(2)
    v_touch = 0.01 * rng.standard_normal(task.robot.nv)
    task.compute(0.031, task.touch_configuration, v_touch, np.array([0, 0, -3.0, 0, 0, 0]))
    ref, h = law.motion, 1e-5
    for t in (0.031 + 1e-4, 0.05, 0.1, 0.2, 0.2305):
        lo, mid, hi = ref.sample(t - h), ref.sample(t), ref.sample(t + h)
        np.testing.assert_allclose((hi.q - lo.q) / (2 * h), mid.v, rtol=0, atol=1e-6)
        np.testing.assert_allclose((hi.v - lo.v) / (2 * h), mid.a, rtol=0, atol=1e-4)
    end = ref.sample(0.031 + 0.2)  # ramp + settle: the blend is over
    np.testing.assert_allclose(end.q, task.touch_configuration, rtol=0, atol=1e-12)
    assert np.max(np.abs(end.v)) < 1e-12


@pytest.mark.parametrize("at", [Phase.GUARDED, Phase.PATH], ids=["guarded", "path"])
def test_a_pickled_task_continues_as_the_original(
    full_run: tuple[ContactTask, TaskLog], at: Phase
) -> None:
    """Pickled in the middle of a phase, the copy's torques, phases and events for the rest
    of the run's inputs (replayed from the MuJoCo run) are the original's, bit for bit."""
    _, log = full_run
    inputs = list(zip(log.t, log.q, log.v, log.wrench_measured, strict=True))
    rows = np.flatnonzero(log.phase == at.code)
    k = int(rows[rows.size // 2])
    task = small_task()
    for t, q, v, w in inputs[:k]:
        task.compute(float(t), q, v, w)
    copy = pickle.loads(pickle.dumps(task))
    assert copy.phase is task.phase is at
    for t, q, v, w in inputs[k:]:
        np.testing.assert_array_equal(
            copy.compute(float(t), q, v, w), task.compute(float(t), q, v, w)
        )
    assert copy.phase is task.phase is Phase.DONE
    assert copy.events == task.events
