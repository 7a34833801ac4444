"""The contact task on the package's own plant (``PinocchioPlant``, a compliant contact of
k = 1e5 N/m): the impact of the guarded approach against the law of a mass on a spring,
and the phase sequence."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from test_task import FORCE, SPEED, small_task

from motionforce.contact_models import CompliantContact
from motionforce.errors import ContactLossWarning
from motionforce.plants.pinocchio import PinocchioPlant
from motionforce.task import ContactTask, Phase, run_task

K = 1e5  # N/m


def _plant(task: ContactTask, damping: float) -> Any:
    # the task supervises the contact (its lift-off is planned): the plant does not check it
    return PinocchioPlant(task.robot, task.surface, contact=CompliantContact(K, damping),
                          contact_check="ignore")  # fmt: skip


def _m_eff(task: ContactTask) -> float:
    """The arm's effective mass along the normal at the touch, 1 / (n' J D^-1 J' n), kg."""
    st = task.robot.state_at(task.touch_configuration)
    J = st.J6[:3]
    return float(1.0 / (J @ np.linalg.solve(st.D, J.T))[2, 2])


def test_the_impact_peak_is_v_sqrt_k_m_on_an_undamped_spring() -> None:
    """A mass m_eff hitting a spring k at speed v compresses it to v sqrt(m/k): the peak
    force is v sqrt(k m_eff) (energy; the force ramp starts low and is slow against the
    contact's 2 pi sqrt(m/k) = 40 ms period)."""
    task = small_task()
    with pytest.warns(ContactLossWarning):  # undamped, the tool bounces off after the peak
        log = run_task(task, _plant(task, 0.0), 0.35, q0=task.approach_configuration)
    touch = log.event(Phase.PRESS)
    assert touch is not None
    i = int(np.searchsorted(log.t, touch.t))
    v = -float((task.robot.state_at(log.q[i - 1]).J6 @ log.v[i - 1])[2])
    assert v == pytest.approx(SPEED, rel=0.01)
    window = (log.t >= touch.t) & (log.t <= touch.t + 0.03)
    peak = float(np.max(log.normal_force[window]))
    assert peak == pytest.approx(v * math.sqrt(K * _m_eff(task)), rel=0.05)


def test_the_whole_task_runs_on_the_package_plant() -> None:
    task = small_task()
    damping = 2.0 * 0.7 * math.sqrt(K * _m_eff(task))  # damping ratio 0.7
    log = run_task(task, _plant(task, damping), 1.05, q0=task.approach_configuration)
    assert [p for p, _, _ in log.spans()][-1] is Phase.DONE and not task.detections
    path = log.mask(Phase.PATH)
    assert np.max(np.abs(log.normal_force[path] - FORCE)) <= 0.01 * FORCE
    assert np.max(log.normal_force) <= 2.0 * FORCE
