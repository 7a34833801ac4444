"""The typed records of a contact task (:mod:`motionforce.task`): the phases and their
settings, the phase-change events, the supervision signals and the run's log.

Units and frames follow :mod:`motionforce.conventions` (SI; ``omega_c`` the wrench ON the
surface, so the normal force is positive when pressing).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from enum import Enum
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from ._validation import FloatArray, as_int, as_positive
from .errors import TaskOptionError
from .supervision import Detection

__all__ = [
    "Approach",
    "GuardedApproach",
    "LiftOff",
    "Phase",
    "Press",
    "Retract",
    "TaskEvent",
    "TaskLog",
    "TaskSignals",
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


def positive(value: Any, name: str, unit: str, *, zero: bool = False) -> float:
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
        positive(self.height, "Approach height", "m")
        positive(self.duration, "Approach duration", "s")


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
        positive(self.speed, "GuardedApproach speed", "m/s")
        positive(self.contact_force, "GuardedApproach contact_force", "N")
        as_int(self.contact_samples, "GuardedApproach contact_samples", minimum=1, error=_ERR)
        if self.contact_depth is not None:
            positive(self.contact_depth, "GuardedApproach contact_depth", "m")
        positive(self.max_depth, "GuardedApproach max_depth", "m")
        positive(self.accel_time, "GuardedApproach accel_time", "s")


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
        positive(self.ramp_time, "Press ramp_time", "s")
        positive(self.settle_time, "Press settle_time", "s", zero=True)


@dataclass(frozen=True)
class LiftOff:
    """Phase 5: the desired force ramps down to 0 on the constrained law.

    Attributes:
        ramp_time: s (quintic).
    """

    ramp_time: float = 0.15

    def __post_init__(self) -> None:
        positive(self.ramp_time, "LiftOff ramp_time", "s")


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
        positive(self.height, "Retract height", "m")
        positive(self.duration, "Retract duration", "s")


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
