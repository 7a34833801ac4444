"""The run loop of a contact task: :func:`run_task` drives a
:class:`~motionforce.task.ContactTask` against any :class:`~motionforce.plants.base.Plant`
and returns a :class:`~motionforce.task_records.TaskLog`.

Units and frames follow :mod:`motionforce.conventions`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from ._validation import FloatArray, as_real, as_vector
from .errors import TaskOptionError
from .robot import Robot
from .task import ContactTask
from .task_records import TaskLog, positive

__all__ = ["run_task"]

_ERR = TaskOptionError


# ---------------------------------------------------------------------------- run loop
Sensor = Callable[[float, FloatArray, FloatArray], Any]


def run_task(
    task: ContactTask,
    plant: Any,
    t_final: float,
    control_period: float = 1e-3,
    sensor: Any = None,
    *,
    sensor_model: Any = None,
    q0: npt.ArrayLike | None = None,
    v0: npt.ArrayLike | None = None,
    remove_surface_at: float | None = None,
) -> TaskLog:
    """Run ``task`` against ``plant`` (a :class:`~motionforce.plants.base.Plant`) until
    ``t_final`` (s), one :meth:`ContactTask.compute` per ``control_period`` (s)::

        q, v = plant.state(); w = plant.contact_wrench()
        tau = task.compute(t, q, v, sensor(t, q, w) if sensor else w)
        plant.advance(tau, control_period)

    Args:
        task: the task (reset here: it starts with the approach).
        plant: the plant; with ``q0`` it is reset there (``v0`` default zeros) at its
            current time, else it runs on from its state.
        t_final: end time, s (after the plant's current time).
        control_period: s (the plant may need a whole number of its steps).
        sensor: the force/torque sensor between the plant and the task: None (the task gets
            the true wrench), a :class:`~motionforce.sensor.SensorSimulator` (the true
            sensor with its tool, bias, noise, delay, rate and faults such as
            ``flip_sign``: its reading is compensated into ``omega_c`` by
            ``sensor_model``), or any callable ``(t, q, omega_c_true) -> omega_c_measured``
            (k,) (e.g. ``lambda t, q, w: -w``).
        sensor_model: the :class:`~motionforce.sensor.ForceTorqueSensor` the task believes
            (from :func:`~motionforce.sensor.calibrate`), which turns a SensorSimulator's
            reading into ``omega_c`` (required with a SensorSimulator: pass the sensor
            the simulator was built from for a perfect calibration).
        remove_surface_at: the time (s) at which ``plant.remove_surface()`` is called (a
            contact-loss test), or None.

    Returns:
        :class:`TaskLog`, one row per sample from the start to ``t_final``.

    Raises:
        TaskOptionError: a plant that is not a Plant, of another robot, bad times.
        SupervisionError: a detection with ``reaction="raise"`` (the events are on
            ``task.events``).
    """
    from .plants.base import Plant

    if not isinstance(task, ContactTask):
        raise _ERR(f"task must be a ContactTask, got {type(task).__name__}.")
    if hasattr(sensor, "reset") and hasattr(sensor, "read"):
        sensor.reset()  # a SensorSimulator starts again with the run
    if not isinstance(plant, Plant):
        raise _ERR(
            f"plant must implement motionforce.plants.Plant (robot, time, reset, state, "
            f"contact_wrench, in_contact, advance, remove_surface), got "
            f"{type(plant).__name__}; e.g. MujocoPlant(robot, surface)."
        )
    r = task.robot
    pr = plant.robot
    if pr.nq != r.nq or pr.nv != r.nv or tuple(pr.workspace) != tuple(r.workspace):
        raise _ERR(
            f"the plant's robot {pr.name!r} (nq = {pr.nq}, nv = {pr.nv}, workspace "
            f"{tuple(pr.workspace)}) differs from the task's {r.name!r} (nq = {r.nq}, nv = "
            f"{r.nv}, workspace {tuple(r.workspace)}); they must have the same joints."
        )
    measure = _measurement(sensor, sensor_model, r)
    T = positive(control_period, "control_period", "s")
    if q0 is not None:
        plant.reset(q0, np.zeros(r.nv) if v0 is None else v0, plant.time)
    t0 = float(plant.time)
    t_final = as_real(t_final, "t_final", error=_ERR)
    if not t_final > t0:
        raise _ERR(f"t_final = {t_final!r} s must be after the plant's time {t0!r} s.")
    if remove_surface_at is not None:
        remove_surface_at = as_real(remove_surface_at, "remove_surface_at", error=_ERR)
    n = math.floor((t_final - t0) / T + 1e-9)
    task.reset()
    k = r.workspace_dim
    eff = np.array(pr.model.effortLimit, dtype=float)
    effort = np.where(eff > 0, eff, np.inf)
    rows: dict[str, list[Any]] = {key: [] for key in _LOG_KEYS}
    removed_at = math.nan
    for i in range(n + 1):
        t = t0 + i * T
        q, v = plant.state()
        w = np.asarray(plant.contact_wrench(), dtype=float)
        wm = w if measure is None else as_vector(measure(t, q, w), k, "the sensor's reading")
        contact = bool(plant.in_contact())
        tau = task.compute(t, q, v, wm)
        sig = task.signals
        for key, value in (
            ("t", t), ("q", q), ("v", v), ("tau", tau), ("wrench", w),
            ("wrench_measured", wm), ("wrench_desired", sig.wrench_desired),
            ("phase", task.phase.code), ("normal_force_measured", sig.normal_force),
            ("force_desired", sig.force_desired), ("h", sig.h), ("position", sig.position),
            ("in_contact", contact), ("saturated", np.abs(tau) >= effort),
        ):  # fmt: skip
            rows[key].append(value)
        rows["normal_force"].append(task.normal_force(w))
        if i == n:
            break
        if remove_surface_at is not None and math.isnan(removed_at) and t >= remove_surface_at:
            plant.remove_surface()
            removed_at = t
        plant.advance(tau, T)
    return TaskLog(
        t=np.array(rows["t"], dtype=float),
        q=np.array(rows["q"], dtype=float),
        v=np.array(rows["v"], dtype=float),
        tau=np.array(rows["tau"], dtype=float),
        wrench=np.array(rows["wrench"], dtype=float).reshape(-1, k),
        wrench_measured=np.array(rows["wrench_measured"], dtype=float).reshape(-1, k),
        wrench_desired=np.array(rows["wrench_desired"], dtype=float).reshape(-1, k),
        phase=np.array(rows["phase"], dtype=int),
        normal_force=np.array(rows["normal_force"], dtype=float),
        normal_force_measured=np.array(rows["normal_force_measured"], dtype=float),
        force_desired=np.array(rows["force_desired"], dtype=float),
        h=np.array(rows["h"], dtype=float),
        position=np.array(rows["position"], dtype=float).reshape(-1, 3),
        in_contact=np.array(rows["in_contact"], dtype=bool),
        saturated=np.array(rows["saturated"], dtype=bool).reshape(-1, r.nv),
        events=task.events,
        surface_removed_at=removed_at,
        workspace=tuple(r.workspace),
        joint_names=tuple(r.joint_names),
    )


def _measurement(sensor: Any, model: Any, robot: Robot) -> Sensor | None:
    """The ``(t, q, omega_c_true) -> omega_c_measured`` of :func:`run_task`'s ``sensor``."""
    from .sensor import ForceTorqueSensor, SensorSimulator

    if sensor is None:
        if model is not None:
            raise _ERR("sensor_model needs a sensor=SensorSimulator(...) to compensate.")
        return None
    if isinstance(sensor, SensorSimulator):
        believed = model
        if model is None:
            raise _ERR(
                "a sensor=SensorSimulator(...) needs sensor_model=, the ForceTorqueSensor the "
                "task believes (the one the simulator was built from, or calibrate()'s "
                "result): the simulator's own sensor carries its faults."
            )
        if not isinstance(believed, ForceTorqueSensor) or believed.robot is not robot:
            raise _ERR(
                f"sensor_model must be a motionforce.sensor.ForceTorqueSensor of the task's "
                f"robot {robot.name!r}, got {believed!r}."
            )
        rows = robot.workspace_rows

        def measure(t: float, q: FloatArray, w: FloatArray) -> FloatArray:
            reading = sensor.read(t, q, w)
            return believed.wrench(believed.pose(q), reading)[rows]

        return measure
    if model is not None:
        raise _ERR("sensor_model goes with a sensor=SensorSimulator(...), not a callable.")
    if not callable(sensor):
        raise _ERR(
            f"sensor must be a motionforce.sensor.SensorSimulator or a callable (t, q, "
            f"wrench) -> measured wrench, got {sensor!r}."
        )
    return sensor


_LOG_KEYS = (
    "t", "q", "v", "tau", "wrench", "wrench_measured", "wrench_desired", "phase",
    "normal_force", "normal_force_measured", "force_desired", "h", "position", "in_contact",
    "saturated",
)  # fmt: skip
