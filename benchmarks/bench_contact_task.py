"""The contact task's must-show figures (issue 14), on each plant: prints a table.

Cases, the Panda pressing 10 N on a table (MuJoCo ``solref 0.02``; the package's plant
with k = 1e5 N/m), 1 kHz:

* **approach**: from 5 cm above the table, guarded approach at 2 cm/s (and 5, 10 cm/s):
  the peak normal force (<= 2 x 10 N at 2 cm/s) and the force error 0.3 s after the touch
  (<= 1 % of the target);
* **table removed** mid-path: the detection delay (<= 5 ms), the tool's travel along the
  inward normal after the detection (<= 2 mm) and how long the torques stay saturated
  during the reaction (<= 10 ms);
* **sensor sign flipped** from the start (:class:`~motionforce.sensor.SensorSimulator`
  ``flip_sign=True`` on the flange, a weightless tool and a 0.5 kg one): the true normal
  force when the implausible reading is detected (< 1.5 x 10 N).

Run::

    python benchmarks/bench_contact_task.py            # MuJoCo (solref 0.02)
    python benchmarks/bench_contact_task.py --plant mujoco --speeds 0.02
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

import motionforce as mf
from motionforce.constraints import Plane
from motionforce.errors import SupervisionWarning
from motionforce.paths import circle_on_plane
from motionforce.task import Approach, ContactTask, GuardedApproach, Phase, TaskLog, run_task
from motionforce.timing import TrapezoidalScaling

FORCE = 10.0  # N
HEIGHT = 0.05  # m above the table
STIFFNESS = 1e5  # N/m, the compliant contact of the package's plant
#: MuJoCo's solref time constant: a soft contact, 0.01 mm deep at 10 N at rest and about
#: 0.1 mm while sliding (MuJoCo's soft contact is not a linear spring; measured, see the
#: table's penetration row)
MUJOCO_SOLREF = 0.02
PERIOD = 1e-3


@dataclass
class Case:
    robot: mf.Robot
    table: Plane
    reference: mf.TaskReference
    gains: mf.Gains


def panda_case(radius: float = 0.05, duration: float = 1.0) -> Case:
    """The Panda on a table through its hand at ``q_ref``, a circle of ``radius`` (m) in
    ``duration`` (s)."""
    robot = mf.Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    p0 = robot.state_at(robot.q_ref).position.copy()
    table = Plane(point=p0, normal=(0.0, 0.0, 1.0))
    path = circle_on_plane(p0 - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
    ref = mf.TaskReference(robot, table, path, TrapezoidalScaling(duration, 0.25))
    return Case(robot, table, ref, mf.Gains.from_poles([-20.0] * 3, kf=0.5))


def make_plant(name: str, case: Case) -> Any:
    """The plant ``name`` for ``case``: ``"mujoco"`` or ``"pinocchio"``."""
    if name == "mujoco":
        from motionforce.plants import ContactSettings
        from motionforce.plants.mujoco import MujocoPlant

        return MujocoPlant(
            case.robot, case.table, contact=ContactSettings(solref=(MUJOCO_SOLREF, 1.0))
        )
    from motionforce.contact_models import CompliantContact
    from motionforce.plants.pinocchio import PinocchioPlant

    k = STIFFNESS  # damping 2 sqrt(2 k): a damping ratio of 0.7 for the Panda's 3.97 kg
    return PinocchioPlant(
        case.robot,
        case.table,
        contact=CompliantContact(k, 2.0 * math.sqrt(k * 2.0)),
        contact_check="ignore",  # the task supervises; its lift-off is planned
    )


def make_task(case: Case, speed: float, **options: Any) -> ContactTask:
    return ContactTask(
        case.reference,
        FORCE,
        case.gains,
        approach=Approach(HEIGHT, 0.2),
        guarded=GuardedApproach(speed=speed),
        **options,
    )


def touch_figures(log: TaskLog) -> tuple[float, float, float]:
    """``(t_touch, peak normal force, |f - f_target| / f_target at t_touch + 0.3 s)``."""
    touch = log.event(Phase.PRESS)
    if touch is None:
        return math.nan, math.nan, math.nan
    t1 = touch.t
    window = (log.t >= t1 - 0.05) & (log.t <= t1 + 0.3)
    i = int(np.searchsorted(log.t, t1 + 0.3 - 1e-9))
    return t1, float(np.max(log.normal_force[window])), abs(log.normal_force[i] - FORCE) / FORCE


def loss_figures(log: TaskLog) -> tuple[float, float, float]:
    """``(detection delay s, travel after detection m, saturated time during the reaction s)``."""
    det = next((e for e in log.events if e.detection is not None), None)
    if det is None:
        return math.nan, math.nan, math.nan
    n = np.array([0.0, 0.0, 1.0])
    after = log.t >= det.t
    x = log.position[:, :3] @ n
    i = int(np.searchsorted(log.t, det.t - 1e-9))
    travel = float(x[i] - np.min(x[after]))
    sat = float(np.count_nonzero(np.any(log.saturated[after], axis=1)) * PERIOD)
    return det.t - log.surface_removed_at, travel, sat


def run_approach(plant_name: str, case: Case, speed: float) -> tuple[TaskLog, float]:
    task = make_task(case, speed)
    plant = make_plant(plant_name, case)
    t_end = HEIGHT / speed + 0.9
    start = time.perf_counter()
    log = run_task(task, plant, t_end, PERIOD, q0=task.approach_configuration)
    return log, time.perf_counter() - start


def run_removed(plant_name: str, case: Case) -> TaskLog:
    task = make_task(case, 0.02)
    plant = make_plant(plant_name, case)
    t_touch = 0.2 + HEIGHT / 0.02 + 0.05
    t_remove = t_touch + 0.3 + 0.5 * case.reference.duration
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SupervisionWarning)
        return run_task(
            task, plant, t_remove + 0.5, PERIOD, q0=task.approach_configuration,
            remove_surface_at=t_remove,
        )  # fmt: skip


def run_flipped(plant_name: str, case: Case, tool_mass: float) -> tuple[float, float]:
    """``(true normal force at the detection, peak true normal force)``, N, behind a
    sign-flipped F/T sensor on the flange carrying a tool of ``tool_mass`` (kg)."""
    from motionforce.sensor import ForceTorqueSensor, SensorSimulator, Tool

    task = make_task(case, 0.02)
    plant = make_plant(plant_name, case)
    model = ForceTorqueSensor(case.robot, "panda_link8", tool=Tool(tool_mass, np.zeros(3)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SupervisionWarning)
        log = run_task(
            task, plant, 0.2 + HEIGHT / 0.02 + 0.6, PERIOD,
            sensor=SensorSimulator(model, flip_sign=True), sensor_model=model,
            q0=task.approach_configuration,
        )  # fmt: skip
    det = next((e for e in log.events if e.detection is not None), None)
    if det is None:
        return math.nan, float(np.max(log.normal_force))
    i = int(np.searchsorted(log.t, det.t - 1e-9))
    return float(log.normal_force[i]), float(np.max(log.normal_force))


def row(plant: str, case: str, figure: str, value: str, bound: str = "") -> None:
    print(f"| {plant} | {case} | {figure} | {value} | {bound} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", choices=("mujoco", "pinocchio", "both"), default="mujoco")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.02, 0.05, 0.10])
    args = parser.parse_args()
    plants = ("mujoco", "pinocchio") if args.plant == "both" else (args.plant,)
    case = panda_case()
    ok = True
    print("| plant | case | figure | value | bound |")
    print("|---|---|---|---|---|")
    for name in plants:
        for speed in args.speeds:
            log, _ = run_approach(name, case, speed)
            _, peak, err = touch_figures(log)
            label = f"approach {speed * 100:g} cm/s"
            bound = "<= 20 N" if speed == 0.02 else "(reported)"
            row(name, label, "peak normal force", f"{peak:.3g} N", bound)
            if speed == 0.02:
                row(
                    name, label, "force error 0.3 s after the touch", f"{err * 100:.2g} %", "<= 1 %"
                )
                t1 = log.event(Phase.PRESS).t  # type: ignore[union-attr]
                m = log.mask(Phase.PRESS) & (log.t >= t1 + 0.2)  # settled at 10 N
                pen = -float(np.mean(log.h[m]))
                row(name, "press", "penetration at 10 N, at rest", f"{pen * 1e3:.3g} mm")
                ok &= peak <= 2 * FORCE and err <= 0.01
        log = run_removed(name, case)
        delay, travel, sat = loss_figures(log)
        row(name, "table removed", "detection delay", f"{delay * 1e3:.3g} ms", "<= 5 ms")
        row(name, "table removed", "travel after detection", f"{travel * 1e3:.3g} mm", "<= 2 mm")
        row(name, "table removed", "saturated in the reaction", f"{sat * 1e3:.3g} ms", "<= 10 ms")
        ok &= delay <= 5e-3 and travel <= 2e-3 and sat <= 10e-3
        for mass in (0.0, 0.5):
            f_det, f_peak = run_flipped(name, case, mass)
            label = f"sign flipped, {mass:g} kg tool"
            row(name, label, "true force at detection", f"{f_det + 0.0:.3g} N", "< 15 N")
            row(name, label, "peak true force", f"{f_peak + 0.0:.3g} N", "< 15 N")
            ok &= f_det < 1.5 * FORCE and f_peak < 1.5 * FORCE
    print(f"\nmust-show: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
