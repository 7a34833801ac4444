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

import itertools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._validation import FloatArray, as_int, as_positive, as_real, as_vector
from .constraints.base import Constraint
from .constraints.moving import Moving
from .constraints.plane import Plane
from .controller import MotionForceController
from .errors import TaskOptionError
from .filters import LowPassWrenchFilter
from .gains import Gains
from .paths import Path
from .references import ConstraintForce, JointFunction
from .robot import Robot
from .supervision import ContactSupervisor, Detection, DetectionKind, Supervision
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


# ---------------------------------------------------------------------------- phases
class Phase(str, Enum):
    """The phases of a :class:`ContactTask`, in their order (then the reactions)."""

    APPROACH = "approach"
    GUARDED = "guarded approach"
    PRESS = "press"
    PATH = "path"
    LIFT_OFF = "lift-off"
    RETRACT = "retract"
    DONE = "done"
    HOLD = "hold"
    SAFE_RETRACT = "safe retract"
    FAULT = "fault"

    def __str__(self) -> str:
        return self.value

    @property
    def constrained(self) -> bool:
        """True for the phases run by the constrained law (eqn 4.24)."""
        return self in (Phase.PRESS, Phase.PATH, Phase.LIFT_OFF)

    @property
    def code(self) -> int:
        """The phase's index in :class:`Phase` (the :attr:`TaskLog.phase` column)."""
        return _CODES[self]


_PHASES: tuple[Phase, ...] = tuple(Phase)
_CODES = {p: i for i, p in enumerate(_PHASES)}


def _pos(value: Any, name: str, unit: str, *, zero: bool = False) -> float:
    return as_positive(value, name, error=_ERR, unit=unit, allow_zero=zero)


@dataclass(frozen=True)
class Approach:
    """Phase 1: free-space approach (computed torque) to a point above the path's start.

    Attributes:
        height: m above the path's start point, along the surface's outward normal.
        duration: s, a joint-space quintic from the start state to that point.
    """

    height: float = 0.05
    duration: float = 1.0

    def __post_init__(self) -> None:
        _pos(self.height, "Approach height", "m")
        _pos(self.duration, "Approach duration", "s")


@dataclass(frozen=True)
class GuardedApproach:
    """Phase 2: a straight line along the inward normal at a set speed until the touch.

    Attributes:
        speed: m/s, the cruise speed of the line (reached after ``accel_time``).
        contact_force: N; the touch is declared when the measured normal force is at
            least this for ``contact_samples`` samples.
        contact_samples: consecutive samples of that force.
        contact_depth: m; also declare the touch when the tool is this far inside the
            surface (position-based detection, ``h <= -contact_depth``); None: force only.
        max_depth: m; the line goes this far past the surface; reaching its end without
            a touch is a ``"no contact"`` detection.
        accel_time: s to reach ``speed`` (trapezoidal speed profile).
    """

    speed: float = 0.02
    contact_force: float = 1.0
    contact_samples: int = 1
    contact_depth: float | None = None
    max_depth: float = 0.01
    accel_time: float = 0.1

    def __post_init__(self) -> None:
        _pos(self.speed, "GuardedApproach speed", "m/s")
        _pos(self.contact_force, "GuardedApproach contact_force", "N")
        as_int(self.contact_samples, "GuardedApproach contact_samples", minimum=1, error=_ERR)
        if self.contact_depth is not None:
            _pos(self.contact_depth, "GuardedApproach contact_depth", "m")
        _pos(self.max_depth, "GuardedApproach max_depth", "m")
        _pos(self.accel_time, "GuardedApproach accel_time", "s")


@dataclass(frozen=True)
class Press:
    """Phase 3: the force ramp on the constrained law.

    Attributes:
        ramp_time: s; the desired force goes from the force measured at the touch to the
            target along a quintic.
        settle_time: s held at the target before the path starts.
    """

    ramp_time: float = 0.15
    settle_time: float = 0.15

    def __post_init__(self) -> None:
        _pos(self.ramp_time, "Press ramp_time", "s")
        _pos(self.settle_time, "Press settle_time", "s", zero=True)


@dataclass(frozen=True)
class LiftOff:
    """Phase 5: the desired force ramps down to 0 on the constrained law.

    Attributes:
        ramp_time: s (quintic).
    """

    ramp_time: float = 0.15

    def __post_init__(self) -> None:
        _pos(self.ramp_time, "LiftOff ramp_time", "s")


@dataclass(frozen=True)
class Retract:
    """Phase 6: a straight line along the outward normal from the path's end.

    Attributes:
        height: m.
        duration: s (quintic).
    """

    height: float = 0.05
    duration: float = 0.8

    def __post_init__(self) -> None:
        _pos(self.height, "Retract height", "m")
        _pos(self.duration, "Retract duration", "s")


# ---------------------------------------------------------------------------- records
@dataclass(frozen=True)
class TaskEvent:
    """A phase change of a :class:`ContactTask` (a typed record).

    Attributes:
        t: the sample time of the change, s.
        from_phase, to_phase: :class:`Phase`.
        cause: a readable sentence with the measured values.
        detection: the supervision's :class:`~motionforce.supervision.Detection` when the
            change is a reaction, else None.
    """

    t: float
    from_phase: Phase
    to_phase: Phase
    cause: str
    detection: Detection | None = None

    def __str__(self) -> str:
        return f"t = {self.t:.4f} s: {self.from_phase} -> {self.to_phase} ({self.cause})"


class TaskSignals(NamedTuple):
    """What the task measured at its last sample.

    Fields: ``t`` (s); ``normal_force`` (N, measured, positive pressing); ``h`` (m, the
    surface row at the measured pose, negative inside); ``force_desired`` (N, the desired
    normal force, 0 in free space); ``position`` (3,) end-effector origin (m, world);
    ``wrench_desired`` (k,) ``Pi_f omega_cD`` of the constrained law (zeros in free space).
    """

    t: float
    normal_force: float
    h: float
    force_desired: float
    position: FloatArray
    wrench_desired: FloatArray


@dataclass
class TaskLog:
    """One row per control sample of :func:`run_task`.

    Attributes:
        t: (N,) s. q: (N, nq); v: (N, nv); tau: (N, nv) the commanded torque.
        wrench: (N, k) the plant's true ``omega_c`` at the sample (ON the surface).
        wrench_measured: (N, k) what the task was given (the sensor's reading).
        wrench_desired: (N, k) ``Pi_f omega_cD`` of the constrained law (zeros in free space).
        phase: (N,) :attr:`Phase.code` of the phase that computed the torque.
        normal_force: (N,) true normal force, N (positive pressing).
        normal_force_measured: (N,) the measured one.
        force_desired: (N,) the desired normal force, N.
        h: (N,) the surface row at the measured pose, m.
        position: (N, 3) end-effector origin, m.
        in_contact: (N,) the plant's contact flag.
        saturated: (N, nv) ``|tau| >=`` the robot's effort limit.
        events: the task's :class:`TaskEvent` records.
        surface_removed_at: the time :func:`run_task` removed the surface, s (NaN if not).
        workspace, joint_names: as in :class:`~motionforce.SimulationLog`.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    tau: FloatArray
    wrench: FloatArray
    wrench_measured: FloatArray
    wrench_desired: FloatArray
    phase: npt.NDArray[np.int_]
    normal_force: FloatArray
    normal_force_measured: FloatArray
    force_desired: FloatArray
    h: FloatArray
    position: FloatArray
    in_contact: npt.NDArray[np.bool_]
    saturated: npt.NDArray[np.bool_]
    events: tuple[TaskEvent, ...] = ()
    surface_removed_at: float = math.nan
    workspace: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
    joint_names: tuple[str, ...] = ()

    def phases(self) -> list[Phase]:
        """The phase of every row."""
        return [_PHASES[int(i)] for i in self.phase]

    def mask(self, phase: Phase) -> npt.NDArray[np.bool_]:
        """(N,) True on the rows of ``phase``."""
        return np.asarray(self.phase == _CODES[Phase(phase)])

    def spans(self) -> list[tuple[Phase, float, float]]:
        """``(phase, t_start, t_end)`` for each run of rows of one phase, in order."""
        out: list[tuple[Phase, float, float]] = []
        if self.t.size == 0:
            return out
        starts = np.flatnonzero(np.diff(self.phase) != 0) + 1
        edges = [0, *starts.tolist(), self.t.size]
        for a, b in itertools.pairwise(edges):
            out.append((_PHASES[int(self.phase[a])], float(self.t[a]), float(self.t[b - 1])))
        return out

    def event(self, to_phase: Phase) -> TaskEvent | None:
        """The first event into ``to_phase``, or None."""
        for e in self.events:
            if e.to_phase is Phase(to_phase):
                return e
        return None

    def captions(self) -> list[tuple[float, str]]:
        """``(t, text)`` per phase span, for the replay page
        (:func:`motionforce.viz.write_replay_html` ``captions=``)."""
        out = []
        for phase, t0, _ in self.spans():
            cause = ""
            for e in self.events:
                if e.to_phase is phase and abs(e.t - t0) < 1e-9:
                    cause = f": {e.cause}"
            out.append((t0, f"phase: {phase}{cause}"))
        return out


# ---------------------------------------------------------------------------- segments
_Nominal = Callable[[float], tuple[FloatArray, FloatArray, FloatArray]]


def _gamma(s: float, T: float) -> tuple[float, float, float]:
    """The velocity blend of :class:`_Segment`: ``T (s - 6 s^3 + 8 s^4 - 3 s^5)`` at ``s =
    tau / T`` (quintic Hermite: value 0, slope 1 at 0; value, slope and curvature 0 at 1)
    and its first two time derivatives. The position blend is ``1 - QuinticScaling``."""
    s2, s3 = s * s, s * s * s
    g = T * (s - 6.0 * s3 + 8.0 * s2 * s2 - 3.0 * s3 * s2)
    gd = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s2 * s2
    gdd = (-36.0 * s + 96.0 * s2 - 60.0 * s3) / T
    return g, gd, gdd


class _Segment:
    """A phase's motion reference: a nominal trajectory of ``tau = t - t_start`` that
    starts from the measured ``(q, v)`` (see the module docstring)."""

    def __init__(
        self,
        model: pin.Model,
        t_start: float,
        nominal: _Nominal,
        q: FloatArray,
        v: FloatArray | None,
        blend: float,
    ) -> None:
        self._model = model
        self.t_start = t_start
        self._nominal = nominal
        q0, v0, _ = nominal(0.0)
        self._dq = pin.difference(model, q0, q)
        self._dv = np.zeros_like(v0) if v is None else v - v0
        self._T = blend
        self._fade = QuinticScaling(blend)

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        tau = t - self.t_start
        q, v, a = self._nominal(tau)
        T = self._T
        if tau >= T:
            return q, v, a
        x, xd, xdd = self._fade(max(tau, 0.0))
        b, bd, bdd = 1.0 - x, -xd, -xdd
        g, gd, gdd = _gamma(max(tau, 0.0) / T, T)
        dq, dv = self._dq, self._dv
        return (
            pin.integrate(self._model, q, b * dq + g * dv),
            v + bd * dq + gd * dv,
            a + bdd * dq + gdd * dv,
        )


def _hold(q: FloatArray, nv: int) -> _Nominal:
    q = np.array(q, dtype=float)
    z = np.zeros(nv)
    return lambda tau: (q, z, z)


def _shifted(ref: TaskReference) -> _Nominal:
    t0 = ref.t0

    def fn(tau: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        s = ref.sample(t0 + max(tau, 0.0))
        return s.q, s.v, s.a

    return fn


def _joint_quintic(model: pin.Model, qa: FloatArray, qb: FloatArray, T: float) -> _Nominal:
    scaling = QuinticScaling(T)
    dq = pin.difference(model, qa, qb)
    qa = np.array(qa, dtype=float)

    def fn(tau: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        s, sd, sdd = scaling(min(max(tau, 0.0), T))
        return pin.integrate(model, qa, s * dq), sd * dq, sdd * dq

    return fn


def _line(p0: FloatArray, p1: FloatArray, name: str) -> Path:
    a, b = np.array(p0, dtype=float), np.array(p1, dtype=float)
    return Path(lambda s: a + s * (b - a), name=name)


def _tangent(n: FloatArray) -> FloatArray:
    """A unit vector normal to ``n``."""
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    t = np.cross(n, e)
    return np.asarray(t / np.linalg.norm(t), dtype=float)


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
        self._target = _pos(force, "force", "N")
        self._blend = _pos(blend_time, "blend_time", "s")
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
            Plane(p0, _tangent(n0)),
            _line(p_above, p_below, "guarded approach line"),
            TrapezoidalScaling(T_g, g.accel_time / T_g),
            orientation=lambda t, p: R0,
            q_start=s0.q,
            posture=s0.q,
            grid_step=0.01,
        )
        p1 = np.array(self._M1.translation)
        r = self._retract
        self._retract_ref = TaskReference(
            robot,
            Plane(p1, _tangent(n1)),
            _line(p1, p1 + r.height * n1, "retract line"),
            r.duration,
            orientation=lambda t, p: R1,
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
        self._segment: _Segment | None = None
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
            self._segment = _Segment(
                self._model, t, _joint_quintic(self._model, q, self._q_above,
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
        nominal: _Nominal,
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
        self._segment = _Segment(self._model, t, nominal, q, v, blend)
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
            self._switch(t, Phase.HOLD, det.cause, _hold(q, self._nv), q, None, self._blend,
                         self._free, det)  # fmt: skip
            return
        state = self._robot.state_at(q)
        n = self._normal(state.placement, t)
        twist = np.zeros(6)
        twist[:3] = s.retract_distance * n
        J = state.J_E
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-9 * np.eye(J.shape[0]), twist[self._wrows])
        scaling = QuinticScaling(s.retract_time)
        model, q0 = self._model, q.copy()

        def line(tau: float) -> tuple[FloatArray, FloatArray, FloatArray]:
            x, xd, xdd = scaling(min(max(tau, 0.0), s.retract_time))
            return pin.integrate(model, q0, x * dq), xd * dq, xdd * dq

        self._switch(t, Phase.SAFE_RETRACT, det.cause, line, q, None, self._blend,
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
                    _shifted(self._guarded_ref),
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
                    _hold(self._q_path0, self._nv), qs, vs,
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
                    _shifted(self._path),
                    q,
                    v,
                    self._blend,
                    self._contact,
                )
                return True
            if ph is Phase.PATH and tau >= self._path.duration:
                self._force_ref.set(t, desired, 0.0, self._lift.ramp_time)
                self._switch(t, Phase.LIFT_OFF, "path done",
                             _hold(self._q_path1, self._nv), q, v, self._lift.ramp_time,
                             self._contact)  # fmt: skip
                return True
            if ph is Phase.LIFT_OFF and tau >= self._lift.ramp_time:
                self._switch(
                    t,
                    Phase.RETRACT,
                    f"force ramped down: f_n = {fn:.3g} N",
                    _shifted(self._retract_ref),
                    q,
                    v,
                    self._blend,
                    self._free,
                )
                return True
            return False
        if ph is Phase.RETRACT and tau >= self._retract.duration:
            self._switch(t, Phase.DONE, "retracted", _hold(self._q_top, self._nv), q, v,
                         self._blend, self._free)  # fmt: skip
            return True
        if ph is Phase.SAFE_RETRACT and tau >= self.supervision.retract_time:
            self._switch(t, Phase.HOLD, "safe retract done", _hold(q, self._nv), q, v,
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
    T = _pos(control_period, "control_period", "s")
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
