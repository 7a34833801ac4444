"""A MuJoCo plant: the controller's loop against an independent physics engine.

:class:`MujocoPlant` builds the MuJoCo model of a :class:`~motionforce.Robot`, a tool and a
surface (:func:`~motionforce.plants.mjcf.build_mjcf`) and runs a
:class:`~motionforce.MotionForceController` against it in a sampled loop::

    every control period T (s), at t_k = t0 + k T:
        mj_forward                      # the state and contacts at t_k, torque still tau_{k-1}
        omega_meas = wrench(t_k - delay) + noise      # the sensor (plants.wrench)
        tau_k = controller.compute(t_k, q, v, omega_meas)
        apply clip(tau_k) from t_k + latency on (zero-order hold, MuJoCo qfrc_applied)
        T / timestep MuJoCo steps, the surface's qpos/qvel prescribed at each (and the
            force that gives its body the motion's acceleration)

The log is a :class:`MujocoLog`, a :class:`~motionforce.SimulationLog` (plots, replay
HTML, analysis and CSV take it unchanged) with the contact's own figures. Its ``wrench`` is
the true contact wrench at ``t_k`` with the torque applied from ``t_k`` (a second
``mj_forward``), ``wrench_measured`` what the controller was given; ``h`` is the
controller's constraint at the measured pose, so ``-h`` is the tool's penetration for a
surface at the tool offset (:mod:`motionforce.plants.mjcf`).

Start: ``(q0, v0)`` is projected onto the surface (``controller.manifold.project``), the
tool touching it, and the first measurement is the controller's own desired wrench
``Pi_f omega_cD(t0)`` (the wrench of the ideal contact), so the first torque holds the
arm against gravity and presses with the desired force: there is no lift-off at ``t0``.

Contact loss after the start (no acting tool contact at a step, while the desired normal
force is above ``loss_force``) is counted at every MuJoCo step and reported per
``contact_check``: a :class:`~motionforce.errors.ContactWarning` (default), a
:class:`~motionforce.errors.ContactLostError`, or nothing; the log has the count and the
first instant either way.

**The Plant protocol** (:class:`~motionforce.plants.base.Plant`): besides :meth:`run`,
a :class:`MujocoPlant` is driven one control period at a time by any loop (for example
:func:`motionforce.task.run_task`): :meth:`~MujocoPlant.reset`,
:meth:`~MujocoPlant.state`, :meth:`~MujocoPlant.contact_wrench` (the true ``omega_c``),
:meth:`~MujocoPlant.in_contact`, :meth:`~MujocoPlant.advance` (whole MuJoCo steps, the
surface's motion prescribed at each) and :meth:`~MujocoPlant.remove_surface` (MuJoCo's
contacts are disabled from then on: the table disappears).

Frames, units and the wrench sign follow :mod:`motionforce.conventions`.
"""

from __future__ import annotations

import math
import warnings
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np

from .._validation import FloatArray, as_noise_std, as_scalar, as_vector
from ..constraints.base import Constraint
from ..controller import MotionForceController
from ..errors import (
    ContactLostError,
    ContactWarning,
    MissingDependencyError,
    PlantModelError,
    PlantOptionError,
    SaturationWarning,
)
from ..log import SimulationLog
from ..robot import Robot
from .contact import ContactSettings, HeightField, Tool
from .mjcf import EE_SITE, TOOL_GEOM, MjcfModel, build_mjcf

try:
    import mujoco  # type: ignore[import-untyped,import-not-found,unused-ignore]
except ImportError as _exc:  # pragma: no cover - exercised without the extra
    raise MissingDependencyError(
        f"motionforce.plants.mujoco needs MuJoCo ({_exc}); install it with "
        "pip install 'motionforce[mujoco]' (or pip install 'mujoco>=3')."
    ) from None

from .wrench import contact_wrench

__all__ = ["MujocoLog", "MujocoPlant", "run_on_mujoco"]

#: MuJoCo's "no contacts" flag (:meth:`MujocoPlant.remove_surface`)
_NO_CONTACT = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


@dataclass
class MujocoLog(SimulationLog):
    """A :class:`~motionforce.SimulationLog` of a MuJoCo run, with the contact's figures.

    Attributes:
        in_contact: (N,) True where the tool had an acting contact at the logged instant.
        penetration: (N,) deepest penetration of the tool into the surface geom, m
            (negative: apart; ``-inf``: nothing within the detection margin).
        contact_loss_steps: MuJoCo steps after the start without an acting contact while
            the desired normal force exceeded the plant's ``loss_force``.
        first_contact_loss: the first such instant, s (NaN if none).
        timestep: the MuJoCo step, s.
    """

    in_contact: FloatArray | None = None
    penetration: FloatArray | None = None
    contact_loss_steps: int = 0
    first_contact_loss: float = math.nan
    timestep: float = math.nan

    @property
    def lost_contact(self) -> bool:
        """True if the contact was lost at least once after the start."""
        return self.contact_loss_steps > 0


def _multiple(value: float, unit: float, name: str, unit_name: str) -> int:
    n = round(value / unit)
    if value < 0 or abs(n * unit - value) > 1e-9 * max(1.0, value / unit) * unit:
        raise PlantOptionError(
            f"{name} = {value!r} s must be >= 0 and a whole number of {unit_name} "
            f"({unit!r} s); e.g. {max(n, 0) * unit!r} s."
        )
    return int(n)


class MujocoPlant:
    """The MuJoCo plant of ``robot`` in contact with ``constraint``'s surface.

    Args:
        robot: the plant's arm (it may differ from the controller's robot, e.g. a mass
            error; it must have the same joints and workspace).
        constraint: the real surface; None for free motion.
        tool: :class:`~motionforce.plants.contact.ToolSphere` (default, 15 mm) or
            :class:`~motionforce.plants.contact.ToolFace`.
        contact: :class:`~motionforce.plants.contact.ContactSettings` (solref, solimp,
            sliding and torsional friction).
        timestep: MuJoCo step, s (default 1 ms). integrator: ``"RK4"`` (default),
            ``"Euler"``, ``"implicitfast"`` or ``"implicit"``.
        heightfield: the :class:`~motionforce.plants.contact.HeightField` of a
            ``FunctionConstraint`` height function.
        wrench_noise: standard deviation of the white Gaussian noise added to the measured
            wrench (one number, or one per workspace axis), N and N m.
        noise_seed: seed of the noise generator (runs are reproducible).
        sensor_delay: age of the measured wrench, s (a whole number of control periods).
        latency: delay between a measurement and the torque it produces taking effect, s
            (a whole number of MuJoCo steps); the previous torque is held meanwhile.
        contact_check: ``"warn"`` (default), ``"raise"`` or ``"ignore"`` on a contact loss.
        loss_force: a step without an acting contact counts as a loss only while the
            desired normal force exceeds this, N (so a force ramp starting from 0 is not a
            loss).
        torque_limits: ``"clip"`` (default) to the URDF effort limits, or ``"ignore"``;
            saturation is flagged in the log either way.
        **model_options: passed to :func:`~motionforce.plants.mjcf.build_mjcf`
            (``surface_shape``, ``surface_size``, ``joint_limits``, ``joint_damping``,
            ``surface_mass``).

    Raises:
        PlantModelError: a robot, tool or surface MuJoCo cannot model.
        PlantOptionError: an option out of range.
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint | None = None,
        tool: Tool | None = None,
        *,
        contact: ContactSettings | None = None,
        timestep: float = 1e-3,
        integrator: str = "RK4",
        heightfield: HeightField | None = None,
        wrench_noise: float | Sequence[float] = 0.0,
        noise_seed: int = 0,
        sensor_delay: float = 0.0,
        latency: float = 0.0,
        contact_check: Literal["warn", "raise", "ignore"] = "warn",
        loss_force: float = 0.05,
        torque_limits: Literal["clip", "ignore"] = "clip",
        **model_options: Any,
    ) -> None:
        if contact_check not in ("warn", "raise", "ignore"):
            raise PlantOptionError(
                f"contact_check must be 'warn', 'raise' or 'ignore', got {contact_check!r}."
            )
        if torque_limits not in ("clip", "ignore"):
            raise PlantOptionError(
                f"torque_limits must be 'clip' or 'ignore', got {torque_limits!r}."
            )
        if isinstance(noise_seed, bool) or not isinstance(noise_seed, (int, np.integer)):
            raise PlantOptionError(f"noise_seed must be an int, got {noise_seed!r}.")
        for name, value in (("sensor_delay", sensor_delay), ("latency", latency)):
            x = float(value) if isinstance(value, (int, float)) else math.nan
            if not (math.isfinite(x) and x >= 0.0):
                raise PlantOptionError(f"{name} must be a number of seconds >= 0, got {value!r}.")
        lf = float(loss_force) if isinstance(loss_force, (int, float)) else math.nan
        if not (math.isfinite(lf) and lf >= 0.0):
            raise PlantOptionError(f"loss_force must be a force >= 0 (N), got {loss_force!r}.")
        self._mjcf = build_mjcf(
            robot,
            constraint,
            tool,
            contact=contact,
            timestep=timestep,
            integrator=integrator,
            heightfield=heightfield,
            **model_options,
        )
        self._robot = robot
        self._constraint = constraint
        self._sigma = as_noise_std(
            wrench_noise, robot.workspace_dim, "wrench_noise", error=PlantOptionError
        )
        self._seed = int(noise_seed)
        self._delay = float(sensor_delay)
        self._latency_steps = _multiple(float(latency), float(timestep), "latency", "timesteps")
        self._check = contact_check
        self._loss_force = lf
        self._clip = torque_limits == "clip"
        try:
            self._model = mujoco.MjModel.from_xml_string(self._mjcf.xml)
        except ValueError as exc:  # pragma: no cover - the generator writes valid MJCF
            raise PlantModelError(f"MuJoCo rejected the generated model: {exc}") from None
        self._data = mujoco.MjData(self._model)
        self._dt = float(self._model.opt.timestep)
        self._nv = robot.nv
        self._site = int(self._model.site(EE_SITE).id)
        self._tool = int(self._model.geom(TOOL_GEOM).id)
        self._rows = robot.workspace_rows.astype(int)
        eff = np.array(robot.model.effortLimit, dtype=float)
        self._effort = np.where(eff > 0, eff, np.inf)
        self._surface_q: list[int] = []
        self._surface_v: list[int] = []
        body = self._model.body("mf_surface") if self._mjcf.motion is not None else None
        self._surface_mass = (
            (float(body.mass[0]), float(body.inertia[0])) if body is not None else (0.0, 0.0)
        )
        for name in self._mjcf.surface_joints:
            jnt = self._model.joint(name)
            self._surface_q.append(int(jnt.qposadr[0]))
            self._surface_v.append(int(jnt.dofadr[0]))
        # the Plant protocol's loop state (reset / advance / contact_wrench)
        self._applied = np.zeros(self._nv)
        self._pending_tau: deque[tuple[int, FloatArray]] = deque()
        self._steps = 0
        self._fresh = False
        self._last_reading: Any = None

    # ------------------------------------------------------------------ properties
    @property
    def mjcf(self) -> MjcfModel:
        """The generated model (XML and names)."""
        return self._mjcf

    @property
    def model(self) -> Any:
        """The ``mujoco.MjModel``."""
        return self._model

    @property
    def data(self) -> Any:
        """The ``mujoco.MjData`` (the state after the last run)."""
        return self._data

    @property
    def timestep(self) -> float:
        return self._dt

    @property
    def robot(self) -> Robot:
        """The plant's arm."""
        return self._robot

    @property
    def time(self) -> float:
        """The MuJoCo time now, s."""
        return float(self._data.time)

    @property
    def surface_removed(self) -> bool:
        """True after :meth:`remove_surface` (until :meth:`reset` or :meth:`run`)."""
        return bool(self._model.opt.disableflags & _NO_CONTACT)

    # ------------------------------------------------------------------ Plant protocol
    def reset(self, q: Any, v: Any, t: float = 0.0) -> None:
        """Put the arm at ``(q, v)`` (Pinocchio coordinates) at time ``t`` (s), no torque
        applied, the surface back in place (Plant protocol, :mod:`motionforce.plants.base`).

        Raises:
            ShapeError / NonFiniteError: a bad ``q`` or ``v`` (the plant is unchanged).
            PlantOptionError: a bad ``t``.
        """
        r = self._robot
        q = as_vector(q, r.nq, "q", hint=f"The plant's robot {r.name!r} has nq = {r.nq}.")
        v = as_vector(v, r.nv, "v", hint=f"The plant's robot {r.name!r} has nv = {r.nv}.")
        t = as_scalar(t, "t")
        self._restore_surface()
        self._data = mujoco.MjData(self._model)
        self._applied = np.zeros(self._nv)
        self._pending_tau.clear()
        self._steps = 0
        self.set_state(q, v, t)
        self._last_reading = self.reading()
        self._fresh = True

    def _forward(self) -> Any:
        """The contact reading at the current state with the torque being applied (one
        ``mj_forward`` after an :meth:`advance`; poses and contacts read after ``mj_step``
        belong to the start of that step)."""
        if not self._fresh:
            d = self._data
            d.qfrc_applied[: self._nv] = self._applied
            self._place_surface(float(d.time))
            mujoco.mj_forward(self._model, d)
            self._last_reading = self.reading()
            self._fresh = True
        return self._last_reading

    def contact_wrench(self) -> FloatArray:
        """The true contact wrench ``omega_c`` (k,) now (:mod:`motionforce.plants.wrench`):
        the wrench the tool exerts ON the surface, at the end-effector origin, world axes,
        workspace components, N and N m; zeros without contact."""
        return np.asarray(self._forward().wrench[self._rows], dtype=float)

    def in_contact(self) -> bool:
        """True when the tool has an acting contact with the surface now."""
        return bool(self._forward().active > 0)

    def advance(self, tau: Any, duration: float) -> None:
        """Apply ``tau`` (nv,), N m, for ``duration`` s (a whole number of MuJoCo steps),
        clipped to the URDF effort limits with ``torque_limits="clip"``, after the plant's
        ``latency``; the surface's motion is prescribed at every step.

        Raises:
            ShapeError / NonFiniteError: a bad ``tau``.
            PlantOptionError: a ``duration`` that is not a positive whole number of
                timesteps.
        """
        r = self._robot
        tau = as_vector(tau, r.nv, "tau", hint=f"One torque per joint (nv = {r.nv}), N m.")
        T = as_scalar(duration, "duration")
        n = _multiple(T, self._dt, "duration", "MuJoCo timesteps")
        if n < 1:
            raise PlantOptionError(
                f"duration = {duration!r} s is shorter than the MuJoCo timestep {self._dt!r} s; "
                "advance by at least one step."
            )
        if self._clip:
            tau = np.clip(tau, -self._effort, self._effort)
        model, d = self._model, self._data
        self._pending_tau.append((self._steps + self._latency_steps, tau))
        for _ in range(n):
            while self._pending_tau and self._pending_tau[0][0] <= self._steps:
                self._applied = self._pending_tau.popleft()[1]
            d.qfrc_applied[: self._nv] = self._applied
            self._place_surface(float(d.time))
            mujoco.mj_step(model, d)
            self._steps += 1
        self._fresh = False

    def remove_surface(self) -> None:
        """Take the surface away from now on: MuJoCo's contacts are disabled (the tool's
        pairs are the model's only contacts), so the tool falls through where the surface
        was. :meth:`reset` and :meth:`run` put it back."""
        self._model.opt.disableflags |= _NO_CONTACT
        self._fresh = False

    def _restore_surface(self) -> None:
        self._model.opt.disableflags &= ~_NO_CONTACT

    # ------------------------------------------------------------------ state
    def set_state(self, q: Any, v: Any, t: float = 0.0) -> None:
        """Put the robot at ``(q, v)`` (Pinocchio coordinates) and the surface at ``t``,
        then ``mj_forward``."""
        r = self._robot
        q = as_vector(q, r.nq, "q")
        v = as_vector(v, r.nv, "v")
        d = self._data
        d.qpos[: self._nv] = self._mjcf.joint_map.to_mujoco(q)
        d.qvel[: self._nv] = v
        d.time = float(t)
        self._place_surface(float(t))
        mujoco.mj_forward(self._model, d)

    def _place_surface(self, t: float) -> None:
        motion = self._mjcf.motion
        if motion is None:
            return
        M, vel, acc = motion.state(t)
        d = self._data
        qa, va = self._surface_q, self._surface_v
        p = np.asarray(M.translation)
        R = np.asarray(M.rotation)
        for i in range(3):
            d.qpos[qa[i]] = p[i]
            d.qvel[va[i]] = vel[i]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R.reshape(9))
        d.qpos[qa[3] : qa[3] + 4] = quat
        d.qvel[va[3] : va[3] + 3] = R.T @ vel[3:]  # ball joint: body-frame angular velocity
        # the force that gives the body the motion's acceleration within the step: its mass
        # (slides) and isotropic inertia (ball) about its centre of mass at the frame origin,
        # gravity being compensated (gravcomp) and the gyroscopic term zero
        mass = self._surface_mass
        for i in range(3):
            d.qfrc_applied[va[i]] = mass[0] * acc[i]
        d.qfrc_applied[va[3] : va[3] + 3] = mass[1] * (R.T @ acc[3:])

    def state(self) -> tuple[FloatArray, FloatArray]:
        """``(q, v)`` of the robot now, Pinocchio coordinates."""
        d = self._data
        return self._mjcf.joint_map.to_pinocchio(d.qpos), np.array(d.qvel[: self._nv])

    def reading(self) -> Any:
        """The tool's :class:`~motionforce.plants.wrench.ContactReading` for the current
        data (after ``mj_forward`` or a step)."""
        return contact_wrench(
            self._model, self._data, self._tool, np.array(self._data.site_xpos[self._site])
        )

    # ------------------------------------------------------------------ run
    def run(
        self,
        controller: MotionForceController,
        t_final: float,
        *,
        control_period: float = 1e-3,
        q0: Any | None = None,
        v0: Any | None = None,
        t0: float = 0.0,
        log_every: int = 1,
    ) -> MujocoLog:
        """Run ``controller`` from ``t0`` to ``t_final`` (s); see the module docstring.

        Args:
            controller: the controller (its robot must match the plant's joints).
            t_final: end time, s.
            control_period: the controller's period, s (a whole number of MuJoCo steps).
            q0, v0: the start (default: the robot's ``q_ref`` at rest), projected onto the
                surface with ``controller.manifold.project``.
            t0: start time, s.
            log_every: keep one row per this many control periods.

        Raises:
            PlantOptionError: bad ``control_period``, ``t_final``, ``log_every`` or delay.
            ContactLostError: on a contact loss with ``contact_check="raise"``.
        """
        r, ctrl = self._robot, controller
        if not isinstance(ctrl, MotionForceController):
            raise PlantOptionError(
                f"controller must be a MotionForceController, got {type(ctrl).__name__}."
            )
        cr = ctrl.robot
        if cr.nq != r.nq or cr.nv != r.nv or cr.workspace != r.workspace:
            raise PlantOptionError(
                f"the controller's robot {cr!r} and the plant's {r!r} differ in size or "
                "workspace; the plant must have the same joints and workspace."
            )
        Tc = as_scalar(control_period, "control_period")
        if not Tc > 0:
            raise PlantOptionError(f"control_period must be > 0 s, got {control_period!r}.")
        sub = _multiple(Tc, self._dt, "control_period", "MuJoCo timesteps")
        if sub < 1:
            raise PlantOptionError(
                f"control_period = {Tc!r} s is shorter than the MuJoCo timestep {self._dt!r} s."
            )
        delay_periods = _multiple(self._delay, Tc, "sensor_delay", "control periods")
        t0 = as_scalar(t0, "t0")
        t_final = as_scalar(t_final, "t_final")
        if not t_final > t0:
            raise PlantOptionError(f"t_final = {t_final!r} s must be after t0 = {t0!r} s.")
        if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
            raise PlantOptionError(f"log_every must be a positive int, got {log_every!r}.")
        n = math.floor((t_final - t0) / Tc + 1e-9)
        man = ctrl.manifold
        q = r.q_ref if q0 is None else as_vector(q0, r.nq, "q0").copy()
        v = np.zeros(r.nv) if v0 is None else as_vector(v0, r.nv, "v0").copy()
        if man is not None:
            q, v = man.project(q, t0, v)
        ctrl.reset()
        if man is not None:
            ctrl.check_sampled_stability(Tc)
        self._restore_surface()
        self._data = mujoco.MjData(self._model)
        self._fresh = False
        self.set_state(q, v, t0)
        model, d = self._model, self._data
        k = r.workspace_dim
        rows = self._rows
        rng = np.random.default_rng(self._seed)
        noisy = bool(np.any(self._sigma > 0))
        # the first measurement: the wrench of the ideal contact (see the module docstring)
        first = ctrl.evaluate(t0, q, v).wrench_desired.copy()
        history: deque[FloatArray] = deque([first] * (delay_periods + 1), maxlen=delay_periods + 1)
        pending: deque[tuple[int, FloatArray]] = deque()
        applied = np.zeros(r.nv)
        log: dict[str, list[Any]] = {}
        loss_steps = 0
        first_loss = math.nan
        step = 0

        tool = self._tool

        def lost(desired_normal: float) -> bool:
            """No tool contact in the step just taken (cheap: no force extraction)."""
            if desired_normal <= self._loss_force:
                return False
            if d.ncon == 0:
                return True
            c = d.contact
            return not bool(np.any((c.geom1 == tool) | (c.geom2 == tool)))

        desired_normal = 0.0
        for i in range(n + 1):
            t = t0 + i * Tc
            if i > 0:
                self._place_surface(t)  # the surface exactly where its motion puts it at t
                mujoco.mj_forward(model, d)
            q, v = self.state()
            true6 = self.reading().wrench
            history.append(np.asarray(true6[rows], dtype=float) if i > 0 else first)
            measured = history[0].copy()
            if noisy:
                measured += self._sigma * rng.standard_normal(k)
            tau_cmd = ctrl.compute(t, q, v, measured)
            out = ctrl.last_output
            tau = np.clip(tau_cmd, -self._effort, self._effort) if self._clip else tau_cmd
            pending.append((step + self._latency_steps, tau))
            while pending and pending[0][0] <= step:
                applied = pending.popleft()[1]
            d.qfrc_applied[: self._nv] = applied
            mujoco.mj_forward(model, d)
            reading = self.reading()
            wrench = np.asarray(reading.wrench[rows], dtype=float)
            ms = out.manifold
            desired_normal = float(np.linalg.norm(out.wrench_desired))
            if i % log_every == 0 or i == n:
                _record(log, t, q, v, applied, wrench, measured, out, ms, d, self._site, reading)
            if i == n:
                break
            for _ in range(sub):
                while pending and pending[0][0] <= step:
                    applied = pending.popleft()[1]
                d.qfrc_applied[: self._nv] = applied
                self._place_surface(float(d.time))
                mujoco.mj_step(model, d)
                step += 1
                if man is not None and lost(desired_normal):
                    loss_steps += 1
                    if math.isnan(first_loss):
                        first_loss = float(d.time) - self._dt
                        if self._check == "raise":
                            raise ContactLostError(
                                f"the tool lost contact with the MuJoCo surface at t = "
                                f"{first_loss:.6g} s (no acting contact while pressing with "
                                f"{desired_normal:.3g} N desired). Soften the contact "
                                "(solref, solimp dmin 0.9-0.95), slow the motion, or use "
                                "contact_check='warn' to run on."
                            )
        result = _make_log(log, r, ctrl.l, man.m if man is not None else 0)
        result.contact_loss_steps = loss_steps
        result.first_contact_loss = first_loss
        result.timestep = self._dt
        if loss_steps and self._check == "warn":
            warnings.warn(
                f"the tool lost contact with the MuJoCo surface in {loss_steps} steps after the "
                f"start (first at t = {first_loss:.6g} s); see MujocoLog.contact_loss_steps. "
                "Soften the contact (solref, solimp dmin 0.9-0.95) or slow the motion.",
                ContactWarning,
                stacklevel=2,
            )
        if result.saturation_count:
            t_sat = float(result.t[np.argmax(np.any(result.saturated, axis=1))])
            warnings.warn(
                f"actuator torque limits were reached at {result.saturation_count} logged "
                f"instants (first at t = {t_sat:.4g} s); see SimulationLog.saturated.",
                SaturationWarning,
                stacklevel=2,
            )
        return result


def _record(
    log: dict[str, list[Any]],
    t: float,
    q: FloatArray,
    v: FloatArray,
    tau: FloatArray,
    wrench: FloatArray,
    measured: FloatArray,
    out: Any,
    ms: Any,
    d: Any,
    site: int,
    reading: Any,
) -> None:
    def add(key: str, value: Any) -> None:
        log.setdefault(key, []).append(np.array(value, dtype=float, copy=True))

    add("t", t)
    add("q", q)
    add("v", v)
    add("tau", tau)
    add("wrench", wrench)
    add("wrench_measured", measured)
    add("wrench_desired", out.wrench_desired)
    add("e", out.e)
    add("e_dot", out.e_dot)
    add("integral", out.integral)
    if ms is not None:
        lam = np.linalg.lstsq(ms.G_w.T, wrench, rcond=None)[0]
        add("lam", lam)
        add("h", ms.h)
        add("hdot", ms.A @ v + ms.h_t)
        add("motion_leak", float(np.linalg.norm(ms.J.T @ wrench)))
        add("dependent", np.array(ms.partition.dependent, dtype=float))
    else:
        for key in ("lam", "h", "hdot", "dependent"):
            add(key, np.zeros(0))
        add("motion_leak", 0.0)
    add("position", d.site_xpos[site])
    add("in_contact", float(reading.active > 0))
    add("penetration", reading.penetration)


def _make_log(log: dict[str, list[Any]], r: Robot, l: int, m: int) -> MujocoLog:  # noqa: E741
    def arr(key: str, width: int | None) -> FloatArray:
        a = np.array(log[key], dtype=float)
        if width is None:
            return a.reshape(len(a))
        return a.reshape(len(a), width) if width else np.zeros((len(a), 0))

    k = r.workspace_dim
    eff = np.array(r.model.effortLimit, dtype=float)
    effort = np.where(eff > 0, eff, np.inf)
    tau = arr("tau", r.nv)
    return MujocoLog(
        t=arr("t", None),
        q=arr("q", r.nq),
        v=arr("v", r.nv),
        tau=tau,
        wrench=arr("wrench", k),
        wrench_measured=arr("wrench_measured", k),
        wrench_desired=arr("wrench_desired", k),
        e=arr("e", l),
        e_dot=arr("e_dot", l),
        integral=arr("integral", l),
        lam=arr("lam", m),
        h=arr("h", m),
        hdot=arr("hdot", m),
        motion_leak=arr("motion_leak", None),
        position=arr("position", 3),
        dependent=arr("dependent", m),
        saturated=cast(FloatArray, np.abs(tau) >= effort),
        workspace=r.workspace,
        joint_names=tuple(r.joint_names),
        in_contact=cast(FloatArray, arr("in_contact", None).astype(bool)),
        penetration=arr("penetration", None),
    )


def run_on_mujoco(
    robot: Robot,
    constraint: Constraint | None,
    controller: MotionForceController,
    t_final: float,
    *,
    tool_radius: float = 0.015,
    control_period: float = 1e-3,
    q0: Any | None = None,
    v0: Any | None = None,
    t0: float = 0.0,
    **plant_options: Any,
) -> MujocoLog:
    """Run a worked example's pieces on MuJoCo: one call for the CLI's ``--plant mujoco``.

    Builds ``MujocoPlant(robot, constraint, ToolSphere(tool_radius), **plant_options)``
    (a ``ToolFace`` when ``plant_options`` has ``tool=``) and runs ``controller`` from
    ``(q0, v0)`` at ``t0`` to ``t_final`` with ``control_period`` (s).
    """
    from .contact import ToolSphere

    tool = plant_options.pop("tool", None) or ToolSphere(tool_radius)
    plant = MujocoPlant(robot, constraint, tool, **plant_options)
    return plant.run(controller, t_final, control_period=control_period, q0=q0, v0=v0, t0=t0)
