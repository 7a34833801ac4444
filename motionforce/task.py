"""The whole contact task: approach, touch, press, follow a path, lift off, retract.

A :class:`ContactTask` is one object that sequences the controller's laws with bumpless
transfer between them, and supervises the contact (:mod:`motionforce.supervision`)::

    1. approach          free space (computed torque, constraint=None), a joint quintic to
                         a point ``height`` above the path's start, on its normal
    2. guarded approach  free space, a straight line along the inward normal at ``speed``,
                         until the touch is detected: measured normal force
                         >= contact_force (and/or the tool ``contact_depth`` inside)
    3. press             the constrained law (eqn 4.24): the force ramps from the force
                         measured at the touch to the target, then settles
    4. path              the constrained law along the path (a TaskReference on the surface)
    5. lift-off          the constrained law, the force ramps down to 0
    6. retract           free space, a straight line along the outward normal
       done              free space, the final pose held

``tau = task.compute(t, q, v, wrench)`` is the call a real-time loop makes (same
arguments as :meth:`MotionForceController.compute
<motionforce.MotionForceController.compute>`); :attr:`ContactTask.phase` is the phase now,
:attr:`ContactTask.events` the typed records of the phase changes (time, from, to, cause)
and :meth:`ContactTask.describe` a readable description of the sequence.
:func:`run_task` drives a task against any :class:`~motionforce.plants.base.Plant` (the
MuJoCo plant, the package's own plant, a real robot's driver) and returns a
:class:`TaskLog` with the phase of every sample.

**Bumpless transfer.** At every phase change the motion reference restarts from the
measured state: the new reference is the phase's nominal trajectory plus a correction that
is the measured ``(q, v)`` minus the nominal at the switch, faded out by quintic Hermite
functions over ``blend_time`` (``q_D = q``, ``qd_D = v`` at the switch, the nominal
reached with continuous acceleration after it). So ``e = e_dot = 0`` at the switch.
Entering the constrained law at the touch, the measured state is first projected onto the
surface keeping ``q1`` (``q2 = g(q1, t)``, eqn 3.3, and the admissible ``qd2``, eqn 3.5),
so ``e = e_dot = 0`` there too. The motion integral ``int e`` (joint-space state) and the
wrench filter's state carry over from law to law, and the force ramps from the measured
force, not from 0. A supervision reaction (hold, retract) instead restarts the reference
at the measured pose AT REST: the law brakes the arm at once.

**Supervision.** In the approach and the guarded approach the force reading must be
plausible (no pull on the unilateral contact, no press while far above the surface). In
press, path and lift-off the contact must also hold (the normal force above
``loss_force``, ``|h|`` within ``h_tolerance``) while the desired force is at least twice
``loss_force`` (so neither the touch nor the end of the lift-off ramp count as a loss).
A guarded approach that ends without a touch is a detection too. See
:class:`~motionforce.supervision.Supervision` for the reactions; every detection is an
event and, unless it raises, a warning.

Surfaces: a fixed constraint with a unilateral row; its first unilateral row gives the
normal and ``h`` (the tests and benchmarks use a plane; a ``Moving`` surface is refused).
Frames, units and signs follow :mod:`motionforce.conventions`: ``omega_c`` is the wrench
the tool exerts ON the surface, so the normal force ``f_n = -n' F`` is positive when
pressing.
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._task_segments import (
    Nominal,
    Segment,
    constant_rotation,
    hold,
    joint_quintic,
    line,
    quintic,
    shifted,
    tangent,
)
from ._validation import FloatArray, as_real, as_vector
from .constraints.base import Constraint
from .constraints.moving import Moving
from .constraints.plane import Plane
from .controller import MotionForceController
from .errors import TaskOptionError
from .filters import LowPassWrenchFilter
from .gains import Gains
from .references import ConstraintForce, JointFunction
from .robot import Robot
from .supervision import ContactSupervisor, Detection, DetectionKind, Supervision
from .task_records import (
    Approach,
    GuardedApproach,
    LiftOff,
    Phase,
    Press,
    Retract,
    TaskEvent,
    TaskLog,
    TaskSignals,
    positive,
)
from .task_space import TaskReference
from .timing import QuinticScaling, TrapezoidalScaling

__all__ = [
    "Approach",
    "ContactTask",
    "GuardedApproach",
    "LiftOff",
    "Phase",
    "Press",
    "Retract",
    "TaskEvent",
    "TaskLog",
    "TaskSignals",
    "run_task",
]


_ERR = TaskOptionError


# ---------------------------------------------------------------------------- the task
class ContactTask:
    """Approach, touch, press, follow a path, lift off and retract (module docstring).

    Args:
        path: the :class:`~motionforce.TaskReference` on the surface (its robot and its
            constraint are the task's; it is played from the end of the press phase).
        force: the target normal force, N (> 0), pressed along the surface normal.
        gains: :class:`~motionforce.Gains` of the constrained law (``l = nv - m``
            coordinates); also of the free-space law unless ``free_gains`` is given (scalar
            gains fit both).
        approach, guarded, press, lift_off, retract: the phases' settings
            (:class:`Approach`, :class:`GuardedApproach`, :class:`Press`, :class:`LiftOff`,
            :class:`Retract`).
        supervision: :class:`~motionforce.supervision.Supervision` (thresholds, reaction).
        free_gains: gains of the free-space law (``nv`` coordinates).
        wrench_filter: a :class:`~motionforce.LowPassWrenchFilter` shared by both laws (its
            state carries over).
        control_period: s, the period :meth:`compute` will be called at (the constrained
            law checks its sampled force loop); None for none.
        blend_time: s over which the reference joins a phase's nominal trajectory.

    Raises:
        TaskOptionError: a bad setting, a moving surface or one without a unilateral row.
        InvalidReferenceError: an approach or retract line out of reach or crossing a
            joint limit (checked here, before any motion).
        GainError: gains of the wrong size.
    """

    def __init__(
        self,
        path: TaskReference,
        force: float,
        gains: Gains,
        *,
        approach: Approach | None = None,
        guarded: GuardedApproach | None = None,
        press: Press | None = None,
        lift_off: LiftOff | None = None,
        retract: Retract | None = None,
        supervision: Supervision | None = None,
        free_gains: Gains | None = None,
        wrench_filter: LowPassWrenchFilter | None = None,
        control_period: float | None = 1e-3,
        blend_time: float = 0.1,
    ) -> None:
        if not isinstance(path, TaskReference):
            raise _ERR(
                f"path must be a motionforce.TaskReference (a path on the surface), got "
                f"{type(path).__name__}; e.g. TaskReference(robot, Plane(p, n), "
                "circle_on_plane(...), duration)."
            )
        self._settings = {
            "approach": approach or Approach(),
            "guarded": guarded or GuardedApproach(),
            "press": press or Press(),
            "lift_off": lift_off or LiftOff(),
            "retract": retract or Retract(),
        }
        kinds = (Approach, GuardedApproach, Press, LiftOff, Retract)
        for (name, value), kind in zip(self._settings.items(), kinds, strict=True):
            if not isinstance(value, kind):
                raise _ERR(f"{name} must be a {kind.__name__}, got {type(value).__name__}.")
        self._approach: Approach = self._settings["approach"]  # type: ignore[assignment]
        self._guarded: GuardedApproach = self._settings["guarded"]  # type: ignore[assignment]
        self._press: Press = self._settings["press"]  # type: ignore[assignment]
        self._lift: LiftOff = self._settings["lift_off"]  # type: ignore[assignment]
        self._retract: Retract = self._settings["retract"]  # type: ignore[assignment]
        sup = Supervision() if supervision is None else supervision
        self._supervisor = ContactSupervisor(sup)
        self._target = positive(force, "force", "N")
        self._blend = positive(blend_time, "blend_time", "s")
        robot, surface = path.robot, path.constraint
        if isinstance(surface, Moving) or not surface.is_stationary:
            raise _ERR(
                f"ContactTask needs a fixed surface; {surface!r} moves. Run a moving surface "
                "with MotionForceController directly (the task's approach lines are fixed)."
            )
        rows = [i for i, u in enumerate(surface.unilateral) if u]
        if not rows:
            raise _ERR(
                f"{type(surface).__name__} has no unilateral (surface) row: a contact task "
                "needs a surface to approach, press and leave (e.g. Plane, Sphere)."
            )
        self._robot, self._surface, self._path = robot, surface, path
        self._row = rows[0]
        model = robot.model
        self._model = model
        self._nq, self._nv, self._k = robot.nq, robot.nv, robot.workspace_dim
        self._wrows = robot.workspace_rows.astype(int)
        self._filter = wrench_filter
        # the touch point: the path's start (pose, normal), and the lines along the normal
        t_p0, t_p1 = path.t0, path.t0 + path.duration
        s0, s1 = path.sample(t_p0), path.sample(t_p1)
        self._q_path0, self._q_path1 = s0.q.copy(), s1.q.copy()
        M0, M1 = robot.state_at(s0.q).placement, robot.state_at(s1.q).placement
        self._M0, self._M1 = pin.SE3(M0), pin.SE3(M1)
        n0 = self._normal(self._M0, 0.0)
        n1 = self._normal(self._M1, 0.0)
        self._n0 = n0
        g = self._guarded
        p0 = np.array(self._M0.translation)
        p_above = p0 + self._approach.height * n0
        p_below = p0 - g.max_depth * n0
        length = self._approach.height + g.max_depth
        T_g = length / g.speed + g.accel_time
        if 2.0 * g.accel_time > T_g:
            raise _ERR(
                f"GuardedApproach accel_time = {g.accel_time!r} s is too long for a "
                f"{length:.3g} m line at {g.speed!r} m/s; shorten it."
            )
        R0, R1 = np.array(self._M0.rotation), np.array(self._M1.rotation)
        self._guarded_ref = TaskReference(
            robot,
            Plane(p0, tangent(n0)),
            line(p_above, p_below, "guarded approach line"),
            TrapezoidalScaling(T_g, g.accel_time / T_g),
            orientation=functools.partial(constant_rotation, R0),
            q_start=s0.q,
            posture=s0.q,
            grid_step=0.01,
        )
        p1 = np.array(self._M1.translation)
        r = self._retract
        self._retract_ref = TaskReference(
            robot,
            Plane(p1, tangent(n1)),
            line(p1, p1 + r.height * n1, "retract line"),
            r.duration,
            orientation=functools.partial(constant_rotation, R1),
            q_start=s1.q,
            posture=s1.q,
            grid_step=0.01,
        )
        self._q_above = self._guarded_ref.sample(self._guarded_ref.t0).q.copy()
        self._q_top = self._retract_ref.sample(self._retract_ref.t0 + r.duration).q.copy()
        # the two laws, one reference callable, one force profile
        magnitudes = [self._target if u else 0.0 for u in surface.unilateral]
        self._force_ref = _ForceProfile(magnitudes, self._target)
        ref = JointFunction(self._reference, self._nq, self._nv)
        self._free = MotionForceController(
            robot, None, ref, None, free_gains or gains, wrench_filter=wrench_filter,
            compiled=False,
        )  # fmt: skip
        self._contact = MotionForceController(
            robot, surface, ref, self._force_ref, gains, wrench_filter=wrench_filter,
            control_period=control_period, compiled=False,
        )  # fmt: skip
        self._segment: Segment | None = None
        self.reset()

    # ------------------------------------------------------------------ properties
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def surface(self) -> Constraint:
        """The contact surface (the path's constraint)."""
        return self._surface

    @property
    def path(self) -> TaskReference:
        return self._path

    @property
    def force(self) -> float:
        """The target normal force, N."""
        return self._target

    @property
    def supervision(self) -> Supervision:
        return self._supervisor.settings

    @property
    def phase(self) -> Phase:
        """The phase now (the one that computed the last torque)."""
        return self._phase

    @property
    def events(self) -> tuple[TaskEvent, ...]:
        """The phase changes so far, in order."""
        return tuple(self._events)

    @property
    def detections(self) -> tuple[Detection, ...]:
        """The supervision's detections so far."""
        return tuple(e.detection for e in self._events if e.detection is not None)

    @property
    def finished(self) -> bool:
        """True once the task is done or stopped by a reaction (hold, fault)."""
        return self._phase in (Phase.DONE, Phase.HOLD, Phase.FAULT)

    @property
    def signals(self) -> TaskSignals:
        """What the task measured at its last sample (:class:`TaskSignals`)."""
        if self._signals is None:
            raise _ERR("signals are set by compute(); call it first.")
        return self._signals

    @property
    def controllers(self) -> tuple[MotionForceController, MotionForceController]:
        """``(free_space, constrained)``: the two laws the task switches between."""
        return self._free, self._contact

    @property
    def touch_configuration(self) -> FloatArray:
        """The path's start configuration (where the press phase brings the arm)."""
        return self._q_path0.copy()

    @property
    def approach_configuration(self) -> FloatArray:
        """The configuration above the path's start where the guarded approach begins."""
        return self._q_above.copy()

    @property
    def normal(self) -> FloatArray:
        """The surface's outward unit normal at the path's start (world frame)."""
        return self._n0.copy()

    @property
    def guarded_reference(self) -> TaskReference:
        """The guarded approach's line (a TaskReference)."""
        return self._guarded_ref

    # ------------------------------------------------------------------ description
    def describe(self) -> str:
        """A readable description of the sequence (phases, settings, supervision)."""
        a, g, p, lo, r = self._approach, self._guarded, self._press, self._lift, self._retract
        s = self.supervision
        n = np.round(self._n0, 4).tolist()
        p0 = np.round(np.array(self._M0.translation), 4).tolist()
        touch = f"f_n >= {g.contact_force:g} N"
        if g.contact_depth is not None:
            touch += f" or {g.contact_depth * 1e3:g} mm inside"
        reaction = {
            "hold": "hold the pose in free space",
            "retract": f"retract {s.retract_distance * 1e3:g} mm along the normal in "
            f"{s.retract_time:g} s",
            "raise": "raise the detection's error",
        }[s.reaction]
        lines = [
            f"ContactTask: {self._robot.name} on {type(self._surface).__name__} "
            f"(outward normal {n} at the path's start {p0}), {self._target:g} N",
            f"  1. {Phase.APPROACH}: free space, {a.duration:g} s to {a.height * 1e3:g} mm "
            "above the path's start",
            f"  2. {Phase.GUARDED}: free space, along the inward normal at "
            f"{g.speed * 1e3:g} mm/s until {touch} (at most {g.max_depth * 1e3:g} mm past "
            "the surface)",
            f"  3. {Phase.PRESS}: constrained law (eqn 4.24), force ramp from the touch to "
            f"{self._target:g} N in {p.ramp_time:g} s, settle {p.settle_time:g} s",
            f"  4. {Phase.PATH}: constrained law, the path ({self._path.duration:g} s)",
            f"  5. {Phase.LIFT_OFF}: constrained law, force ramp to 0 N in {lo.ramp_time:g} s",
            f"  6. {Phase.RETRACT}: free space, {r.height * 1e3:g} mm along the outward normal "
            f"in {r.duration:g} s",
            f"  then {Phase.DONE}: hold the final pose",
            f"  supervision: contact loss if f_n < {s.loss_force:g} N for {s.loss_samples} "
            f"samples or |h| > {s.h_tolerance * 1e3:g} mm; implausible if a pull > "
            f"{s.pull_force:g} N for {s.pull_samples} samples; reaction: {reaction}",
        ]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (
            f"ContactTask({self._robot.name!r}, {type(self._surface).__name__}, "
            f"{self._target:g} N, path {self._path.duration:g} s, phase {self._phase.value!r})"
        )

    # ------------------------------------------------------------------ loop
    def reset(self) -> None:
        """Back to the start: the next :meth:`compute` begins the approach from the state
        it is given; events and detections are cleared."""
        self._phase = Phase.APPROACH
        self._events: list[TaskEvent] = []
        self._t_phase = math.nan
        self._t_last: float | None = None
        self._ctrl = self._free
        self._segment = None
        self._signals: TaskSignals | None = None
        self._touch_count = 0
        self._free.reset()
        self._contact.reset()
        self._force_ref.set(0.0, 0.0, 0.0, 1.0)
        self._supervisor.reset()

    def _reference(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        seg = self._segment
        if seg is None:  # pragma: no cover - compute() sets it before the laws run
            raise _ERR("the task has not started; call compute().")
        return seg(t)

    def compute(
        self,
        t: float,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        wrench: npt.ArrayLike | None = None,
    ) -> FloatArray:
        """Joint torques for one control step, with the phase logic and the supervision.

        Args:
            t: time, s (increasing; the first call starts the approach).
            q, v: the measured configuration (nq,) and velocity (nv,).
            wrench: the measured ``omega_c`` (k,) (ON the surface, ``LOCAL_WORLD_ALIGNED``,
                ``[force; torque]`` workspace components); None: zeros (no sensor).

        Returns:
            ``tau`` (nv,), N m.

        Raises:
            TaskOptionError: time going back, a call after a fault.
            ContactLossError / ImplausibleWrenchError / NoContactError: a detection with
                ``reaction="raise"``.
            ShapeError / NonFiniteError: bad inputs.
        """
        t = as_real(t, "t", error=_ERR)
        if self._phase is Phase.FAULT:
            raise _ERR(
                f"the task stopped at a fault ({self._events[-1].cause}); call reset() to "
                "start again."
            )
        if self._t_last is not None and t < self._t_last:
            raise _ERR(
                f"compute() was called at t = {t} after t = {self._t_last}: time must not go "
                "back. Pass increasing times, or call reset() to restart the task."
            )
        q = as_vector(q, self._nq, "q")
        v = as_vector(v, self._nv, "v")
        w = np.zeros(self._k) if wrench is None else as_vector(wrench, self._k, "wrench")
        self._filter_before = None if self._filter is None else self._filter.state
        if self._segment is None:
            self._t_phase = t
            self._segment = Segment(
                self._model, t, joint_quintic(self._model, q, self._q_above,
                                               self._approach.duration),
                q, v, self._approach.duration,
            )  # fmt: skip
        tau = self._ctrl.compute(t, q, v, w)
        fn, h = self._measure(t, w)
        self._t_last = t
        if self._step(t, q, v, fn, h):
            tau = self._ctrl.compute(t, q, v, w)
        wd = (
            self._ctrl.last_output.wrench_desired.copy()
            if self._phase.constrained
            else np.zeros(self._k)
        )
        self._signals = TaskSignals(
            t, fn, h, self._force_ref.value(t) if self._phase.constrained else 0.0,
            self._ctrl.state.position, wd,
        )  # fmt: skip
        return tau

    # ------------------------------------------------------------------ internals
    def _normal(self, M: pin.SE3, t: float) -> FloatArray:
        G = np.asarray(self._surface.jacobian(M, t), dtype=float)[self._row, :3]
        return np.asarray(G / np.linalg.norm(G), dtype=float)

    def _measure(self, t: float, w: FloatArray) -> tuple[float, float]:
        """The measured normal force (N, pressing > 0) and the distance ``h`` (m)."""
        M = self._ctrl.state.placement
        G = np.asarray(self._surface.jacobian(M, t), dtype=float)[self._row, :3]
        norm = float(np.linalg.norm(G))
        h = float(np.asarray(self._surface.value(M, t), dtype=float)[self._row]) / norm
        self._n_last = G / norm
        return self._force_along(w) + 0.0, h  # + 0.0: no "-0 N" in the messages

    def _force_along(self, w: FloatArray) -> float:
        w6 = np.zeros(6)
        w6[self._wrows] = w
        return -float(self._n_last @ w6[:3])

    def normal_force(self, wrench: npt.ArrayLike) -> float:
        """The normal force (N, positive pressing) of a wrench ``omega_c`` (k,), along the
        surface normal at the last measured pose (e.g. the plant's true wrench).

        Raises:
            TaskOptionError: before the first :meth:`compute`.
            ShapeError / NonFiniteError: a bad wrench.
        """
        if self._signals is None:
            raise _ERR("normal_force needs the pose of a first compute(); call it first.")
        return self._force_along(as_vector(wrench, self._k, "wrench"))

    def _switch(
        self,
        t: float,
        to: Phase,
        cause: str,
        nominal: Nominal,
        q: FloatArray,
        v: FloatArray | None,
        blend: float,
        law: MotionForceController,
        detection: Detection | None = None,
    ) -> None:
        self._events.append(TaskEvent(t, self._phase, to, cause, detection))
        if law is not self._ctrl:
            integral = self._ctrl.integral_state
            law.reset()
            law.integral_state = integral
            if self._filter is not None:
                self._filter.state = self._filter_before
            self._ctrl = law
        elif self._filter is not None:
            self._filter.state = self._filter_before
        self._phase, self._t_phase = to, t
        self._segment = Segment(self._model, t, nominal, q, v, blend)
        self._supervisor.reset()
        if law is self._contact:
            self._touch_count = 0

    def _on_surface(self, q: FloatArray, v: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        """``q`` with ``q2 = g(q1, t)`` and ``v`` with the admissible ``qd2`` (eqns 3.3, 3.5)."""
        man = self._contact.manifold
        if man is None:  # pragma: no cover - the constrained law has one by construction
            raise _ERR("the constrained law has no manifold")
        qs = man.solve(q, t)
        ms = man.evaluate(self._robot.state_at(qs, v), t, commit=False)
        ind, dep = man.partition_indices(ms.partition)
        vs = v.copy()
        vs[dep] = -np.linalg.solve(ms.A[:, dep], ms.A[:, ind] @ v[ind] + ms.h_t)
        return qs, vs

    def _react(self, t: float, q: FloatArray, det: Detection) -> None:
        s = self.supervision
        if s.reaction == "raise":
            self._events.append(TaskEvent(t, self._phase, Phase.FAULT, det.cause, det))
            self._phase = Phase.FAULT
            err = det.kind.error(
                f"{det.kind} at t = {det.t:.6g} s in phase {self._events[-1].from_phase}: "
                f"{det.cause}. The task stopped (reaction='raise'); use reaction='hold' or "
                "'retract' to let the task react."
            )
            err.detection = det
            raise err
        warnings.warn(
            f"{det.kind} at t = {det.t:.6g} s in phase {self._phase}: {det.cause}; the task "
            + ("holds the pose" if s.reaction == "hold" else "retracts along the normal")
            + " (see task.events).",
            det.kind.warning,
            stacklevel=3,
        )
        if s.reaction == "hold":
            self._switch(t, Phase.HOLD, det.cause, hold(q, self._nv), q, None, self._blend,
                         self._free, det)  # fmt: skip
            return
        state = self._robot.state_at(q)
        n = self._normal(state.placement, t)
        twist = np.zeros(6)
        twist[:3] = s.retract_distance * n
        J = state.J_E
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-9 * np.eye(J.shape[0]), twist[self._wrows])
        back = quintic(self._model, q.copy(), dq, s.retract_time)
        self._switch(t, Phase.SAFE_RETRACT, det.cause, back, q, None, self._blend,
                     self._free, det)  # fmt: skip

    def _step(self, t: float, q: FloatArray, v: FloatArray, fn: float, h: float) -> bool:
        """Advance the phase machine; True if the phase changed (the torque is recomputed)."""
        ph, tau = self._phase, t - self._t_phase
        g = self._guarded
        if ph is Phase.APPROACH:
            det = self._supervisor.update(t, fn, h, check_loss=False)
            if det is not None:
                self._react(t, q, det)
                return True
            if tau >= self._approach.duration:
                self._switch(
                    t,
                    Phase.GUARDED,
                    "reached the point above the path's start",
                    shifted(self._guarded_ref),
                    q,
                    v,
                    self._blend,
                    self._free,
                )
                return True
            return False
        if ph is Phase.GUARDED:
            det = self._supervisor.update(t, fn, h, check_loss=False)
            if det is not None:
                self._react(t, q, det)
                return True
            self._touch_count = self._touch_count + 1 if fn >= g.contact_force else 0
            by_force = self._touch_count >= g.contact_samples
            by_depth = g.contact_depth is not None and h <= -g.contact_depth
            if by_force or by_depth:
                qs, vs = self._on_surface(q, v, t)
                f0 = min(max(fn, 0.0), self._target)
                self._force_ref.set(t, f0, self._target, self._press.ramp_time)
                how = "force" if by_force else "position"
                self._switch(
                    t, Phase.PRESS,
                    f"contact detected by {how}: f_n = {fn:.3g} N, h = {h * 1e3:.3g} mm",
                    hold(self._q_path0, self._nv), qs, vs,
                    self._press.ramp_time + self._press.settle_time, self._contact,
                )  # fmt: skip
                return True
            if tau >= self._guarded_ref.duration:
                det = Detection(
                    t, DetectionKind.NO_CONTACT,
                    f"the guarded approach went {g.max_depth * 1e3:g} mm past the surface "
                    f"without a touch (f_n = {fn:.3g} N < {g.contact_force:g} N, h = "
                    f"{h * 1e3:.3g} mm)",
                    t, fn, h,
                )  # fmt: skip
                self._react(t, q, det)
                return True
            return False
        if ph.constrained:
            desired = self._force_ref.value(t)
            check = desired >= 2.0 * self.supervision.loss_force
            det = self._supervisor.update(t, fn, h, check_loss=check)
            if det is not None:
                self._react(t, q, det)
                return True
            if ph is Phase.PRESS and tau >= self._press.ramp_time + self._press.settle_time:
                self._switch(
                    t,
                    Phase.PATH,
                    f"force settled: f_n = {fn:.4g} N",
                    shifted(self._path),
                    q,
                    v,
                    self._blend,
                    self._contact,
                )
                return True
            if ph is Phase.PATH and tau >= self._path.duration:
                self._force_ref.set(t, desired, 0.0, self._lift.ramp_time)
                self._switch(t, Phase.LIFT_OFF, "path done",
                             hold(self._q_path1, self._nv), q, v, self._lift.ramp_time,
                             self._contact)  # fmt: skip
                return True
            if ph is Phase.LIFT_OFF and tau >= self._lift.ramp_time:
                self._switch(
                    t,
                    Phase.RETRACT,
                    f"force ramped down: f_n = {fn:.3g} N",
                    shifted(self._retract_ref),
                    q,
                    v,
                    self._blend,
                    self._free,
                )
                return True
            return False
        if ph is Phase.RETRACT and tau >= self._retract.duration:
            self._switch(t, Phase.DONE, "retracted", hold(self._q_top, self._nv), q, v,
                         self._blend, self._free)  # fmt: skip
            return True
        if ph is Phase.SAFE_RETRACT and tau >= self.supervision.retract_time:
            self._switch(t, Phase.HOLD, "safe retract done", hold(q, self._nv), q, v,
                         self._blend, self._free)  # fmt: skip
            return True
        return False


class _ForceProfile(ConstraintForce):
    """``ConstraintForce(magnitudes)`` scaled by a quintic ramp between two normal forces
    (N) over ``[t_start, t_start + duration]``, set by the task at its phase changes."""

    def __init__(self, magnitudes: list[float], target: float) -> None:
        super().__init__(magnitudes)
        self._target = target
        self.set(0.0, 0.0, 0.0, 1.0)

    def set(self, t_start: float, f_from: float, f_to: float, duration: float) -> None:
        self._ts, self._f0, self._f1 = t_start, f_from, f_to
        self._profile = QuinticScaling(duration)

    def value(self, t: float) -> float:
        """The desired normal force at ``t``, N."""
        return self._f0 + (self._f1 - self._f0) * self._profile(t - self._ts)[0]

    def scale(self, t: float) -> float:
        return self.value(t) / self._target


# the run loop and the records live in their own modules; both are part of this one's API
from .task_run import run_task  # noqa: E402
