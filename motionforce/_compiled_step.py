"""The controller's glue to the compiled Plane step (internal; see :mod:`motionforce._compiled`).

:class:`CompiledPlaneStep` holds the C++ step of one controller and runs it on plain
inputs; :meth:`MotionForceController.compute` keeps its own state (integrals, partition,
the previous call) and falls back to the Python law whenever the step declines.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ._controller_checks import compiled_step_refusal
from ._validation import FloatArray
from .errors import InvalidReferenceError

__all__ = ["CompiledPlaneStep", "CompiledResult", "make_compiled_step"]


class CompiledResult(NamedTuple):
    """One compiled step: the torque, the integral rates and the new integral states."""

    tau: FloatArray
    rate: FloatArray
    force_error: FloatArray
    integral: FloatArray
    force_integral: FloatArray
    dependent: int


class CompiledPlaneStep:
    """The compiled law of one controller on a :class:`~motionforce.constraints.Plane`
    with a :class:`~motionforce.references.ConstraintForce` (scalar ``K_F``)."""

    def __init__(self, step: Any, force: Any, nq: int, nv: int) -> None:
        self._step = step
        self._force = force
        self._magnitude = float(force.magnitudes[0])
        self._nq, self._nv = nq, nv
        self._zero_nv, self._zero_6 = np.zeros(nv), np.zeros(6)
        self._y = np.zeros(1)  # the filter state of the measured friction (one plane row)

    def accepts(self, t: Any, q: Any, v: Any, wrench: Any) -> bool:
        """True for plain inputs: a finite float ``t`` and float64 arrays of the right shapes
        (anything else goes to the Python law, which reports what is wrong)."""
        return (
            type(t) is float
            and math.isfinite(t)
            and type(q) is np.ndarray
            and type(v) is np.ndarray
            and type(wrench) is np.ndarray
            and q.dtype == np.float64
            and v.dtype == np.float64
            and wrench.dtype == np.float64
            and q.shape == (self._nq,)
            and v.shape == (self._nv,)
            and wrench.shape == (6,)
        )

    def run(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        wrench: FloatArray,
        ref: Any,
        last: tuple[float, FloatArray, FloatArray, bool] | None,
        integral: FloatArray,
        force_integral: FloatArray,
        dependent: int,
        compensation: Any = None,
        start: Any = None,
    ) -> CompiledResult | None:
        """The step at ``(t, q, v, wrench)`` with the motion sample ``ref``; None when it
        declines (time going back, a reference of the wrong shape, a non-finite value, a
        partition that must change). ``compensation``: the controller's
        :class:`~motionforce.friction.MeasuredCompensation` (its filter state is advanced
        after a successful step), or None; ``start``: its state ``(t, y)`` before the step
        (the caller keeps it for ``last_output``)."""
        nq, nv = self._nq, self._nv
        if last is None:
            dt, rate_prev, ferr_prev = 0.0, self._zero_nv, self._zero_6
        else:
            t_prev, rate_prev, ferr_prev, _ = last
            dt = t - t_prev
            if not dt >= 0.0:
                return None
        if ref.q.shape != (nq,) or ref.v.shape != (nv,) or ref.a.shape != (nv,):
            return None
        tau, rate, Z = np.empty(nv), np.empty(nv), np.empty(nv)
        ferr, W = np.empty(6), np.empty(6)
        force = self._magnitude * self._force.scale(t)
        comp, y = compensation, self._y
        y_prev = None if start is None else start[1]
        y[0] = y_prev[0] if y_prev is not None else 0.0
        d = self._step.step(
            q, v, ref.q, ref.v, ref.a, integral, force_integral,
            rate_prev, ferr_prev, dt, wrench, force, dependent, tau, rate, ferr, Z, W,
            comp.alpha(t) if comp is not None else 1.0, y,
        )  # fmt: skip
        if d < 0:
            return None
        if comp is not None and comp.filtered:
            comp.state = (t, y.copy())
        return CompiledResult(tau, rate, ferr, Z, W, int(d))


def make_compiled_step(
    compiled: bool | None,
    robot: Any,
    constraint: Any,
    force: Any,
    manifold: Any,
    gains: Any,
    kf_scalar: float | None,
    *,
    has_kfi: bool,
    has_limits: bool,
    other_friction: bool,
    measured: Any,
) -> CompiledPlaneStep | None:
    """The compiled step of a controller, or None (``compiled``: the controller's option;
    ``True`` raises :class:`InvalidReferenceError` with the reason when it cannot be used;
    ``measured``: the controller's :class:`~motionforce.friction.MeasuredCompensation` or
    None)."""
    from ._compiled import compiled_step_module
    from .constraints.plane import Plane
    from .references import ConstraintForce

    if compiled is False:
        return None
    module = compiled_step_module()
    why = compiled_step_refusal(
        module is not None, constraint, force, robot.workspace_dim, robot.nq, robot.nv,
        kf_scalar is not None and not has_kfi, has_limits, other_friction,
    )  # fmt: skip
    if (
        why is not None
        or module is None
        or manifold is None
        or kf_scalar is None
        or not isinstance(constraint, Plane)
        or not isinstance(force, ConstraintForce)
    ):
        if compiled:
            raise InvalidReferenceError(f"compiled=True but {why}.")
        return None
    l = manifold.l  # noqa: E741
    kp, kd, ki = (np.broadcast_to(x, (l,)).astype(float) for x in (gains.kp, gains.kd, gains.ki))
    step = module.PlaneStep(
        robot.model,
        robot.ee_frame_id,
        constraint.normal,
        kp,
        kd,
        ki,
        float(kf_scalar),
        manifold.repartition_threshold,
        manifold.singular_threshold,
        *(measured.compiled_options() if measured is not None else (0, np.zeros(3), False)),
    )
    return CompiledPlaneStep(step, force, robot.nq, robot.nv)
