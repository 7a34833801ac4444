"""ContactSupervisor: detections on constructed signals (delays known by construction),
and the task's reactions on the MuJoCo plant (the table removed, the sensor's sign flipped).
"""

from __future__ import annotations

import functools
import math
import warnings
from typing import Any

import numpy as np
import pytest

from motionforce.errors import (
    ContactLossError,
    ContactLossWarning,
    ImplausibleWrenchWarning,
    MotionForceWarning,
    SupervisionWarning,
    TaskOptionError,
)
from motionforce.supervision import ContactSupervisor, DetectionKind, Supervision
from motionforce.task import Phase, run_task

T = 1e-3


def _feed(sup: ContactSupervisor, forces: Any, h: float = 0.0, **kw: Any) -> tuple[int, Any]:
    """Feed ``forces`` at 1 kHz; the index and the detection of the first detection."""
    for i, f in enumerate(forces):
        det = sup.update(i * T, float(f), h, **kw)
        if det is not None:
            return i, det
    return -1, None


def test_loss_is_declared_at_the_nth_sample_below_the_threshold() -> None:
    sup = ContactSupervisor(Supervision(loss_force=1.0, loss_samples=4))
    forces = np.r_[np.full(20, 10.0), np.full(20, 0.2)]  # the force falls at sample 20
    i, det = _feed(sup, forces)
    assert i == 20 + 4 - 1
    assert det.kind is DetectionKind.CONTACT_LOSS
    assert det.since == pytest.approx(20 * T) and det.t - det.since == pytest.approx(3 * T)


def test_a_dip_shorter_than_n_samples_is_not_a_loss() -> None:
    sup = ContactSupervisor(Supervision(loss_force=1.0, loss_samples=4))
    forces = np.r_[np.full(10, 10.0), np.full(3, 0.0), np.full(10, 10.0), np.full(3, 0.0)]
    assert _feed(sup, forces) == (-1, None)


def test_residual_beyond_the_tolerance_is_a_loss_at_once() -> None:
    sup = ContactSupervisor(Supervision(h_tolerance=1e-3))
    assert sup.update(0.0, 10.0, -0.9e-3) is None
    det = sup.update(T, 10.0, -1.1e-3)
    assert det is not None and det.kind is DetectionKind.CONTACT_LOSS and "inside" in det.cause


def test_a_pull_is_implausible_even_when_losses_are_not_checked() -> None:
    sup = ContactSupervisor(Supervision(pull_force=2.0, pull_samples=2))
    forces = np.r_[np.zeros(5), -np.linspace(0.5, 5.0, 10)]  # -2.5 N first at index 9
    i, det = _feed(sup, forces, check_loss=False)
    first = int(np.argmax(forces < -2.0))
    assert i == first + 1 and det.kind is DetectionKind.IMPLAUSIBLE_WRENCH
    assert det.normal_force < -2.0 and "sign" in det.cause


def test_no_loss_while_losses_are_not_checked() -> None:
    sup = ContactSupervisor(Supervision())
    assert _feed(sup, np.zeros(50), h=-1.0, check_loss=False) == (-1, None)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"loss_force": -1.0}, "loss_force"),
        ({"loss_samples": 0}, "loss_samples"),
        ({"h_tolerance": 0.0}, "h_tolerance"),
        ({"pull_force": math.nan}, "pull_force"),
        ({"reaction": "stop"}, "reaction"),
        ({"retract_distance": 0.0}, "retract_distance"),
    ],
)
def test_bad_settings_are_package_errors(options: dict[str, Any], match: str) -> None:
    with pytest.raises(TaskOptionError, match=match):
        Supervision(**options)


def test_detection_warnings_are_motionforce_warnings() -> None:
    for kind in DetectionKind:
        assert issubclass(kind.warning, SupervisionWarning)
        assert issubclass(kind.warning, MotionForceWarning)
    assert issubclass(DetectionKind.CONTACT_LOSS.error, ContactLossError)


# ---------------------------------------------------------------------- in the task (MuJoCo)
pytest.importorskip("mujoco")

from test_task import FORCE, make_plant, small_task  # noqa: E402


def _removed_run(reaction: str) -> tuple[Any, Any]:
    task = small_task(supervision=Supervision(reaction=reaction))  # type: ignore[arg-type]
    plant = make_plant(task)
    t_press = 0.42  # in the press phase (touch at ~0.36 s), pressing 10 N
    log = run_task(task, plant, t_press + 0.12, q0=task.approach_configuration,
                   remove_surface_at=t_press)  # fmt: skip
    return task, log


@functools.cache
def _removed(reaction: str) -> tuple[Any, Any, list[Any]]:
    """One run per reaction, shared by the tests: ``(task, log, warning categories)``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MotionForceWarning)
        task, log = _removed_run(reaction)
    return task, log, [w.category for w in caught]


def test_table_removed_is_detected_within_the_loss_samples() -> None:
    task, log, caught = _removed("hold")
    assert ContactLossWarning in caught
    det = task.detections[0]
    s = task.supervision
    # the force falls at the first sample after the removal; detected loss_samples later
    assert det.kind is DetectionKind.CONTACT_LOSS
    assert det.t - log.surface_removed_at <= (s.loss_samples + 1) * T + 1e-9
    assert task.phase is Phase.HOLD


def test_after_the_detection_the_tool_travels_less_than_2_mm() -> None:
    task, log, _ = _removed("retract")
    det = task.detections[0]
    z = log.position[:, 2]
    i = int(np.searchsorted(log.t, det.t - 1e-9))
    travel = z[i] - z[i:].min()
    assert 0.0 <= travel <= 2e-3
    # and the retract moves the tool up, along the normal, without saturating the torques
    assert z[-1] > z[i]
    assert np.count_nonzero(np.any(log.saturated[i:], axis=1)) <= 10  # <= 10 ms at 1 kHz


def test_reaction_raise_raises_with_the_detection() -> None:
    with pytest.raises(ContactLossError, match="contact loss") as info:
        _removed_run("raise")
    assert info.value.detection is not None  # type: ignore[attr-defined]


def _flipped_run(mass: float) -> tuple[Any, Any]:
    """The task behind a sign-flipped F/T sensor on the flange carrying ``mass`` (kg)."""
    from motionforce.sensor import ForceTorqueSensor, SensorSimulator, Tool

    task = small_task()
    model = ForceTorqueSensor(task.robot, "panda_link8", tool=Tool(mass, np.array([0, 0, 0.05])))
    flipped = SensorSimulator(model, flip_sign=True)
    with pytest.warns(ImplausibleWrenchWarning):
        log = run_task(task, make_plant(task), 0.5, sensor=flipped, sensor_model=model,
                       q0=task.approach_configuration)  # fmt: skip
    return task, log


def test_sign_flip_is_detected_before_1_5_times_the_target() -> None:
    task, log = _flipped_run(0.0)  # a weightless tool: the flipped press reads as a pull
    det = task.detections[0]
    assert det.kind is DetectionKind.IMPLAUSIBLE_WRENCH and "pull" in det.cause
    assert np.max(log.normal_force) < 1.5 * FORCE
    assert task.phase in (Phase.SAFE_RETRACT, Phase.HOLD)


def test_sign_flip_with_a_tool_is_a_phantom_press_of_twice_its_weight() -> None:
    """Flipped, a tool of mass m reads -omega_c + 2 m g: a press of 2 m g in free space."""
    task, log = _flipped_run(0.5)
    det = task.detections[0]
    assert det.kind is DetectionKind.IMPLAUSIBLE_WRENCH and "above the surface" in det.cause
    assert det.normal_force == pytest.approx(2 * 0.5 * 9.81, rel=1e-3)
    assert det.t <= 2 * T + 1e-9  # at the start, in free space
    assert np.max(log.normal_force) == 0.0  # never touched


def test_a_sensor_simulator_needs_the_believed_model() -> None:
    from motionforce.sensor import ForceTorqueSensor, SensorSimulator

    task = small_task()
    sim = SensorSimulator(ForceTorqueSensor(task.robot, "panda_link8"))
    with pytest.raises(TaskOptionError, match="sensor_model"):
        run_task(task, make_plant(task), 0.1, sensor=sim, q0=task.approach_configuration)


def test_the_hold_reaction_stops_the_tool_as_the_lti_error_law_predicts() -> None:
    """The hold reaction restarts the reference at rest at the detected pose: with the exact
    model (MuJoCo and Pinocchio agree), the error obeys e''' + K_D e'' + K_P e' + K_I e = 0
    (eqn 4.20, triple pole -a = -20 1/s) from e = 0, e' = -v_d: e(t) = -v_d (t - a t^2 / 2)
    e^(-a t) (closed form), so the tool travels v_d max_t (t - a t^2 / 2) e^(-a t) past the
    detected pose, at t = (2 - sqrt 2) / a."""
    task, log, _ = _removed("hold")
    det = task.detections[0]
    i = int(np.searchsorted(log.t, det.t - 1e-9))
    v_d = -float((task.robot.state_at(log.q[i]).J6 @ log.v[i])[2])  # down, m/s
    a = 20.0
    t_max = (2.0 - math.sqrt(2.0)) / a
    predicted = v_d * (t_max - a * t_max**2 / 2.0) * math.exp(-a * t_max)
    z = log.position[:, 2]
    assert z[i] - z[i:].min() == pytest.approx(predicted, rel=0.05)
    assert log.t[i + int(np.argmin(z[i:]))] - det.t == pytest.approx(t_max, abs=2e-3)
