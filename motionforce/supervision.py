"""Supervision of a contact: contact loss and implausible force readings, in bounded time.

A :class:`ContactSupervisor` watches two signals at every control sample of a contact
phase (:mod:`motionforce.task`):

* the measured **normal force** ``f_n = -n' F`` (N): ``F`` the force part of the measured
  ``omega_c`` (the wrench the tool exerts ON the surface, :mod:`motionforce.conventions`)
  and ``n`` the surface's outward unit normal (the gradient of its unilateral row, the free
  side being ``h > 0``), so ``f_n > 0`` is a press;
* the **residual** ``h`` of that row at the measured pose (m): 0 on the surface, negative
  inside it.

It reports a :class:`Detection` when

* **the contact is lost**: ``f_n < loss_force`` for ``loss_samples`` consecutive samples
  (the detection time is at most ``loss_samples`` control periods after the force fell,
  by construction), or ``|h| > h_tolerance`` (the tool is away from where the surface
  should be: it went through, or lifted off);
* **the reading is implausible**: ``f_n < -pull_force`` for ``pull_samples`` consecutive
  samples (a unilateral contact can only push), or ``f_n > pull_force`` while the tool is
  more than ``h_tolerance`` above the surface (a press with nothing to press on). Either
  means a sign error (a sensor mounted the other way round, which also turns the tool's
  weight into a phantom force), a frame error, an uncompensated tool weight, or a surface
  that is not where the constraint says. This check runs in every supervised phase, free
  approach included.

What happens next is the user's choice, :attr:`Supervision.reaction`: ``"hold"`` the pose
in free space, ``"retract"`` along the normal, or ``"raise"`` the detection's error
(:class:`~motionforce.errors.ContactLossError`,
:class:`~motionforce.errors.ImplausibleWrenchError`). Unless it raises, every detection is
issued as a warning (:class:`~motionforce.errors.ContactLossWarning`,
:class:`~motionforce.errors.ImplausibleWrenchWarning`, both
:class:`~motionforce.MotionForceWarning`) and recorded as an event of the task: the task
is never silent.

The supervisor is a plain state machine on numbers (no robot, no controller): it can be
tested, and used in another loop, on its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Literal

from ._validation import as_int, as_positive, as_real
from .errors import (
    ContactLossError,
    ContactLossWarning,
    ImplausibleWrenchError,
    ImplausibleWrenchWarning,
    NoContactError,
    NoContactWarning,
    SupervisionError,
    SupervisionWarning,
    TaskOptionError,
)

__all__ = [
    "ContactSupervisor",
    "Detection",
    "DetectionKind",
    "Reaction",
    "Supervision",
]

Reaction = Literal["hold", "retract", "raise"]
_REACTIONS = ("hold", "retract", "raise")


class DetectionKind(str, Enum):
    """What the supervisor detected."""

    CONTACT_LOSS = "contact loss"
    IMPLAUSIBLE_WRENCH = "implausible wrench"
    NO_CONTACT = "no contact"

    def __str__(self) -> str:
        return self.value

    @property
    def error(self) -> type[SupervisionError]:
        """The error raised for this detection with ``reaction="raise"``."""
        return _ERRORS[self]

    @property
    def warning(self) -> type[SupervisionWarning]:
        """The warning issued for this detection otherwise."""
        return _WARNINGS[self]


_ERRORS: dict[DetectionKind, type[SupervisionError]] = {
    DetectionKind.CONTACT_LOSS: ContactLossError,
    DetectionKind.IMPLAUSIBLE_WRENCH: ImplausibleWrenchError,
    DetectionKind.NO_CONTACT: NoContactError,
}
_WARNINGS: dict[DetectionKind, type[SupervisionWarning]] = {
    DetectionKind.CONTACT_LOSS: ContactLossWarning,
    DetectionKind.IMPLAUSIBLE_WRENCH: ImplausibleWrenchWarning,
    DetectionKind.NO_CONTACT: NoContactWarning,
}


@dataclass(frozen=True)
class Detection:
    """One detection (a typed record).

    Attributes:
        t: the sample time of the detection, s.
        kind: :class:`DetectionKind`.
        cause: a readable sentence with the measured values.
        since: the first sample of the condition (``t - since`` is the detection delay), s.
        normal_force: the measured normal force at ``t``, N (positive: a press).
        h: the surface row's residual at ``t``, m.
    """

    t: float
    kind: DetectionKind
    cause: str
    since: float
    normal_force: float
    h: float


@dataclass(frozen=True)
class Supervision:
    """Thresholds of the supervision and the reaction (see the module docstring).

    Attributes:
        loss_force: N; a measured normal force below this counts toward a contact loss.
        loss_samples: consecutive samples below ``loss_force`` that declare a loss (the
            detection takes at most this many control periods).
        h_tolerance: m; ``|h|`` beyond this in contact declares a loss (``inf``: off).
        pull_force: N; a measured pull (negative normal force) beyond this counts toward
            an implausible reading.
        pull_samples: consecutive such samples that declare it.
        reaction: ``"hold"``, ``"retract"`` (default) or ``"raise"``.
        retract_distance: m along the outward normal, for ``"retract"``.
        retract_time: s, duration of that retract (quintic).

    Raises:
        TaskOptionError: a threshold that is not a positive number, a bad reaction.
    """

    loss_force: float = 1.0
    loss_samples: int = 3
    h_tolerance: float = 2e-3
    pull_force: float = 2.0
    pull_samples: int = 2
    reaction: Reaction = "retract"
    retract_distance: float = 0.03
    retract_time: float = 0.4

    def __post_init__(self) -> None:
        err = TaskOptionError
        as_positive(self.loss_force, "Supervision loss_force", error=err, unit="N")
        as_int(self.loss_samples, "Supervision loss_samples", minimum=1, error=err, example=3)
        tol = self.h_tolerance
        if not (isinstance(tol, (int, float)) and not isinstance(tol, bool) and tol > 0):
            raise err(
                f"Supervision h_tolerance must be a distance > 0 in m (or math.inf to turn "
                f"the residual check off), got {tol!r}; e.g. 2e-3."
            )
        as_positive(self.pull_force, "Supervision pull_force", error=err, unit="N")
        as_int(self.pull_samples, "Supervision pull_samples", minimum=1, error=err, example=2)
        if self.reaction not in _REACTIONS:
            raise err(
                f"Supervision reaction must be one of {_REACTIONS}, got {self.reaction!r}: "
                "'hold' holds the pose in free space, 'retract' moves away along the normal, "
                "'raise' raises the detection's error."
            )
        as_positive(self.retract_distance, "Supervision retract_distance", error=err, unit="m")
        as_positive(self.retract_time, "Supervision retract_time", error=err, unit="s")

    @property
    def max_loss_delay(self) -> int:
        """The largest number of samples between the force falling below ``loss_force`` and
        the detection (the bound of the module docstring)."""
        return int(self.loss_samples)


class _Streak:
    """Consecutive samples of a condition (``count``) and the first one's time (``since``)."""

    __slots__ = ("count", "since")

    def __init__(self) -> None:
        self.count = 0
        self.since = math.nan

    def reset(self) -> None:
        self.count = 0
        self.since = math.nan

    def update(self, hit: bool, t: float) -> int:
        """Count this sample; the streak's length (0 when ``hit`` is False)."""
        if not hit:
            self.count = 0
            return 0
        if self.count == 0:
            self.since = t
        self.count += 1
        return self.count


class ContactSupervisor:
    """The detection state machine of :class:`Supervision` (one per task).

    Call :meth:`update` once per control sample while the task is in contact (or
    approaching it), :meth:`reset` when a contact phase starts.
    """

    def __init__(self, settings: Supervision) -> None:
        if not isinstance(settings, Supervision):
            raise TaskOptionError(
                f"settings must be a motionforce.supervision.Supervision, got "
                f"{type(settings).__name__}; e.g. Supervision(loss_force=1.0)."
            )
        self._s = settings
        self._low = _Streak()
        self._pull = _Streak()
        self._phantom = _Streak()

    @property
    def settings(self) -> Supervision:
        return self._s

    def reset(self) -> None:
        """Forget the counters (a new contact phase starts)."""
        self._low.reset()
        self._pull.reset()
        self._phantom.reset()

    def update(
        self, t: float, normal_force: float, h: float, *, check_loss: bool = True
    ) -> Detection | None:
        """Feed one sample; return a :class:`Detection` when one is declared, else None.

        Args:
            t: sample time, s.
            normal_force: measured normal force, N (positive: a press).
            h: the surface row's residual at the measured pose, m.
            check_loss: False while a loss is expected (approaching the surface, the force
                ramping down at lift-off): only the plausibility check runs.
        """
        t = as_real(t, "t", error=TaskOptionError)
        fn = as_real(normal_force, "normal_force", error=TaskOptionError) + 0.0  # no -0
        h = as_real(h, "h", error=TaskOptionError)
        s = self._s
        pull = self._pull
        if pull.update(fn < -s.pull_force, t) >= s.pull_samples:
            return Detection(
                t,
                DetectionKind.IMPLAUSIBLE_WRENCH,
                f"the sensor reads a pull of {-fn:.3g} N on a unilateral contact (more than "
                f"pull_force = {s.pull_force:g} N for {pull.count} samples): a sign or frame "
                "error of the force/torque sensor, or an uncompensated tool weight",
                pull.since,
                fn,
                h,
            )
        phantom = self._phantom
        if phantom.update(fn > s.pull_force and h > s.h_tolerance, t) >= s.pull_samples:
            return Detection(
                t,
                DetectionKind.IMPLAUSIBLE_WRENCH,
                f"the sensor reads a press of {fn:.3g} N while the tool is {h * 1e3:.3g} mm "
                f"above the surface (more than pull_force = {s.pull_force:g} N beyond "
                f"h_tolerance = {s.h_tolerance * 1e3:g} mm, for {phantom.count} samples): a "
                "sign or frame error of the force/torque sensor, an uncompensated tool "
                "weight, or a surface that is not where the task's constraint puts it",
                phantom.since,
                fn,
                h,
            )
        low = self._low
        if not check_loss:
            low.reset()
            return None
        if abs(h) > s.h_tolerance:
            where = "inside" if h < 0 else "above"
            return Detection(
                t,
                DetectionKind.CONTACT_LOSS,
                f"the tool is {abs(h) * 1e3:.3g} mm {where} the surface (|h| > h_tolerance = "
                f"{s.h_tolerance * 1e3:g} mm) while the normal force reads {fn:.3g} N",
                t,
                fn,
                h,
            )
        if low.update(fn < s.loss_force, t) >= s.loss_samples:
            return Detection(
                t,
                DetectionKind.CONTACT_LOSS,
                f"the normal force fell to {fn:.3g} N (below loss_force = {s.loss_force:g} N "
                f"for {low.count} samples since t = {low.since:.6g} s): the surface is gone "
                "or the tool left it",
                low.since,
                fn,
                h,
            )
        return None
