"""Pickling of :class:`~motionforce.MotionForceController` (internal; a mixin of it).

A controller is rebuilt from its construction arguments where it is loaded (so its
compiled kernel is built there, or the Python law runs with the reason said once), then
given back the state it had: :class:`Snapshot`. See ``MotionForceController.__reduce__``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ._validation import FloatArray
from .control_output import ControlOutput
from .errors import InvalidReferenceError, ShapeError
from .partition import Partition

if TYPE_CHECKING:
    from .friction import MeasuredCompensation
    from .manifold import ConstraintManifold
    from .robot import RobotState

__all__ = ["InitCall", "PickleSupport", "Snapshot"]


class PickleSupport:
    """``__reduce__`` of :class:`~motionforce.MotionForceController` (a mixin of it)."""

    _init_call: InitCall
    _integral: FloatArray
    _force_integral: FloatArray
    _last: Any
    _manifold: ConstraintManifold | None
    _measured: MeasuredCompensation | None
    _warned_projection: bool
    _kernel_steps: int
    _last_output: ControlOutput | None
    _state: RobotState

    if TYPE_CHECKING:  # the controller's, used here

        def _take_state(self) -> None: ...

        @property
        def last_output(self) -> ControlOutput: ...

        @property
        def state(self) -> RobotState: ...

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle support (process pools, Dask): the copy is rebuilt from the construction
        arguments (their objects as they are now: a ``wrench_filter`` or a
        ``FrictionEstimator`` with its state) and takes the controller's state: the
        integrals, the previous call, the partition, the friction filter, the robot state,
        :attr:`last_output` and the warning flag. It continues exactly as the original
        would. The arguments must pickle: a ``JointFunction`` or ``WrenchFunction`` of a
        lambda needs ``cloudpickle`` (which Dask uses). The compiled kernel is built anew
        where the copy is loaded (or the Python law runs there, with the reason said once)."""
        self._take_state()  # the compiled kernel's state is the controller's again
        out: ControlOutput | None
        try:
            out = self.last_output
        except InvalidReferenceError:
            out = None
        if out is not None:
            out.wrench_gain  # noqa: B018  (built now: the record pickles as arrays)
        try:
            state = self.state
            qv: tuple[FloatArray, FloatArray] | None = (state.q.copy(), state.v.copy())
        except ShapeError:  # never updated
            qv = None
        snapshot = Snapshot(
            integral=self._integral.copy(),
            force_integral=self._force_integral.copy(),
            last=self._last,
            partition=None if self._manifold is None else self._manifold.partition,
            friction=None if self._measured is None else self._measured.state,
            warned=self._warned_projection,
            kernel_steps=self._kernel_steps,
            last_output=out,
            qv=qv,
        )
        return (PickleSupport._unpickle, (type(self), self._init_call, snapshot))

    @staticmethod
    def _unpickle(cls: type[Any], init_call: InitCall, snap: Snapshot) -> Any:
        """The controller of :meth:`__reduce__`: rebuilt, then given its state back."""
        ctrl = cls(*init_call.args, **init_call.kwargs)
        ctrl._integral, ctrl._force_integral = snap.integral, snap.force_integral
        ctrl._last = snap.last
        if ctrl._manifold is not None and snap.partition is not None:
            ctrl._manifold.set_partition(snap.partition)
        if ctrl._measured is not None and snap.friction is not None:
            ctrl._measured.state = snap.friction
        ctrl._warned_projection = snap.warned
        ctrl._kernel_steps = snap.kernel_steps
        ctrl._last_output = snap.last_output
        if snap.qv is not None:
            ctrl._state.update(*snap.qv)
        return ctrl


@dataclass(frozen=True)
class InitCall:
    """The arguments a :class:`MotionForceController` was built with (for pickling)."""

    args: tuple[Any, ...]
    kwargs: dict[str, Any]


@dataclass(frozen=True)
class Snapshot:
    """A :class:`MotionForceController`'s state, as :meth:`~MotionForceController.__reduce__`
    pickles it: the joint and force integrals (nv,), (k,), the previous call
    ``(t, rate, force error, saturated)``, the partition, the friction filter's ``(t, y)``,
    the projection warning's flag, the kernel's step count, the last record and the robot
    state's ``(q, v)`` (None: not yet set)."""

    integral: FloatArray
    force_integral: FloatArray
    last: tuple[float, FloatArray, FloatArray, bool] | None
    partition: Partition | None
    friction: Any
    warned: bool
    kernel_steps: int
    last_output: ControlOutput | None
    qv: tuple[FloatArray, FloatArray] | None
