"""Argument checks and error reports of :class:`~motionforce.MotionForceController`.

Pure functions of the controller's arguments (run once, at construction) and the messages of
a step that fails; the control law itself is in :mod:`motionforce.controller`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from ._validation import ROBOT_HINT, FloatArray, all_finite, as_vector, require_instance
from .constraints.base import Constraint
from .control_output import ControlOutput
from .errors import (
    ConstraintError,
    ForceReferenceWarning,
    FrictionModelError,
    GainError,
    InvalidReferenceError,
    TorqueLimitError,
)
from .filters import LowPassWrenchFilter
from .friction import CoulombViscous, FrictionEstimator, MeasuredFriction
from .gains import Gains
from .manifold import ConstraintManifold
from .references import ConstraintForce, ForceReference, JointSample, MotionReference
from .robot import Robot, RobotState
from .saturation import VelocityGovernor
from .task_space import TaskReference

__all__ = [
    "check_arguments",
    "check_constraint_force",
    "check_friction",
    "check_limits",
    "check_options",
    "check_task_reference",
    "checked_sample",
    "compiled_step_refusal",
    "raise_non_finite",
    "warn_projection",
]


def check_arguments(robot: Any, constraint: Any, motion: Any, force: Any, gains: Any) -> None:
    """The types of the controller's positional arguments."""
    if not isinstance(motion, MotionReference):
        raise InvalidReferenceError(
            f"motion must be a MotionReference (e.g. JointFunction), got {type(motion).__name__}."
        )
    if force is not None and not isinstance(force, ForceReference):
        raise InvalidReferenceError(
            f"force must be a ForceReference (e.g. WrenchFunction, ConstraintForce), got "
            f"{type(force).__name__}."
        )
    if not isinstance(gains, Gains):
        raise GainError(
            f"gains must be a motionforce.Gains, got {type(gains).__name__}; e.g. "
            "Gains.from_poles([-5, -5, -5], kf=0.5)."
        )
    require_instance(robot, Robot, "robot", error=InvalidReferenceError, hint=ROBOT_HINT)
    if constraint is not None and not isinstance(constraint, Constraint):
        raise ConstraintError(
            f"constraint must be a motionforce.constraints.Constraint or None, got "
            f"{type(constraint).__name__}; wrap a function with FunctionConstraint."
        )


def check_options(manifold_options: Any, wrench_filter: Any, compiled: Any) -> None:
    """The types of the controller's ``manifold_options``, ``wrench_filter``, ``compiled``."""
    if manifold_options is not None and not isinstance(manifold_options, dict):
        raise ConstraintError(
            f"manifold_options must be a dict of ConstraintManifold keyword arguments, got "
            f"{type(manifold_options).__name__}; e.g. {{'repartition_threshold': 1e3}}."
        )
    if wrench_filter is not None and not isinstance(wrench_filter, LowPassWrenchFilter):
        raise GainError(
            f"wrench_filter must be a LowPassWrenchFilter or None, got "
            f"{type(wrench_filter).__name__}; e.g. LowPassWrenchFilter.deadbeat(kf)."
        )
    if compiled not in (None, True, False):
        raise InvalidReferenceError(f"compiled must be None, True or False, got {compiled!r}.")


def check_friction(
    friction: Any, constraint: Constraint | None
) -> tuple[MeasuredFriction | None, CoulombViscous | FrictionEstimator | None]:
    """``(measured compensation or None, model or None)`` from the ``friction`` option
    (see the class docstring); ``"measured"`` is ``MeasuredFriction()``."""
    if friction is None:
        return None, None
    if isinstance(friction, str) and friction == "measured":
        return MeasuredFriction(), None
    if isinstance(friction, MeasuredFriction):
        return friction, None
    if isinstance(friction, (CoulombViscous, FrictionEstimator)):
        return None, friction
    raise FrictionModelError(
        f"friction must be 'measured', None, a motionforce.friction.MeasuredFriction, "
        f"CoulombViscous or "
        f"FrictionEstimator, got {friction!r}; e.g. friction='measured' (compensate the "
        "measured tangential wrench) or friction=CoulombViscous(0.1, viscous=2.0)."
    )


def _limit_vector(value: Any, robot: Robot, name: str, field: str, unit: str) -> FloatArray:
    """One joint-limit option (``"urdf"`` or nv values > 0, ``inf``: none), read-only."""
    nv = robot.nv
    if isinstance(value, str):
        if value != "urdf":
            raise TorqueLimitError(
                f"{name} must be None, 'urdf' or {nv} limits ({unit}), got {value!r}; e.g. "
                f"{name}='urdf' for the model's {field}."
            )
        raw = np.array(getattr(robot.model, field), dtype=float)[:nv]
        lim = np.where(raw > 0, raw, np.inf)
        if not np.any(np.isfinite(lim)):
            raise TorqueLimitError(
                f"{name}='urdf' but the model of {robot.name!r} has no {field} "
                f"({field} = {raw.tolist()}); give the limits as an array of {nv} values."
            )
    else:
        try:
            lim = np.array(value, dtype=float)
        except (TypeError, ValueError):
            lim = np.array([np.nan])
        if lim.shape != (nv,) or np.any(np.isnan(lim)) or np.any(lim <= 0):
            raise TorqueLimitError(
                f"{name} must be {nv} numbers > 0 ({unit}; inf for none), got {value!r}; "
                f"e.g. {name}='urdf' or np.full({nv}, {80.0 if field == 'effortLimit' else 2.0})."
            )
    lim = lim.copy()
    lim.flags.writeable = False
    return lim


def check_limits(
    torque_limits: Any, robot: Robot, velocity_limits: Any = None
) -> tuple[FloatArray | None, Callable[..., Any] | None]:
    """The effort limits (nv,) of ``torque_limits`` (None if not given) and the velocity
    governor of ``velocity_limits`` (``VelocityGovernor`` with the limits bound, or None;
    :mod:`motionforce.saturation`). Velocity limits alone give infinite effort limits (the
    controller's Python step then runs: the compiled one implements neither; the governor's
    velocity loop has ``K_D > 0``, which :class:`~motionforce.Gains` guarantees)."""
    effort = (
        None
        if torque_limits is None
        else _limit_vector(torque_limits, robot, "torque_limits", "effortLimit", "N m / N")
    )
    if velocity_limits is None:
        return effort, None
    velocity = _limit_vector(
        velocity_limits, robot, "velocity_limits", "velocityLimit", "rad/s / m/s"
    )
    if effort is None:
        effort = np.full(robot.nv, np.inf)
        effort.flags.writeable = False
    return effort, partial(VelocityGovernor, limits=velocity)


def check_constraint_force(force: ConstraintForce, man: ConstraintManifold) -> None:
    """One magnitude per constraint row, or one for all rows when all are surface rows."""
    f, m = force.magnitudes, man.m
    name = type(man.constraint).__name__
    surface = [bool(u) for u in man.constraint.unilateral]
    example = [float(f[0]) if s else 0.0 for s in surface]
    if f.size not in (1, m):
        raise InvalidReferenceError(
            f"ConstraintForce has {f.size} magnitudes {f.tolist()} but {name} has m = {m} "
            f"rows; give one magnitude per row (N for a surface row, N m for an orientation "
            f"row), e.g. ConstraintForce({example})."
        )
    if f.size == 1 and m > 1 and not all(surface) and f[0] != 0.0:
        raise InvalidReferenceError(
            f"ConstraintForce({float(f[0])}) gives one magnitude for all m = {m} rows of "
            f"{name}, but its rows {[i for i, s in enumerate(surface) if not s]} are "
            f"orientation rows (a moment in N m, usually 0); give one value per row, e.g. "
            f"ConstraintForce({example})."
        )


def check_task_reference(
    robot: Robot, constraint: Constraint | None, motion: MotionReference
) -> None:
    if not isinstance(motion, TaskReference):
        return
    if motion.constraint is not constraint:
        raise InvalidReferenceError(
            f"the TaskReference follows a path on {type(motion.constraint).__name__} "
            f"{motion.constraint!r} but the controller was given "
            f"{type(constraint).__name__} {constraint!r}; pass the task's own constraint "
            "(or use MotionForceController.for_task(task, force, gains))."
        )
    if motion.robot is not robot:
        raise InvalidReferenceError(
            f"the TaskReference was built for robot {motion.robot.name!r} but the "
            f"controller was given robot {robot.name!r} (another object); pass the task's "
            "own robot (or use MotionForceController.for_task(task, force, gains))."
        )


def raise_non_finite(
    st: RobotState, tau: FloatArray, t: float, out: ControlOutput, w: FloatArray | None = None
) -> None:
    """Raise the error of a non-finite torque from finite inputs, naming the term (``st``:
    the controller's state of the step)."""
    terms = {
        "D qdd (mass matrix times the commanded acceleration)": st.D @ out.qdd_command,
        "H (Coriolis, centrifugal and gravity terms, quadratic in v)": st.H,
        "the commanded acceleration qdd": out.qdd_command,
        "the desired wrench": out.wrench_desired,
    }
    if w is not None:
        terms["the wrench term (measured wrench times K_F)"] = out.wrench_gain @ w
    bad = [name for name, arr in terms.items() if not all_finite(np.asarray(arr))]
    big = {
        "q": float(np.max(np.abs(st.q))),
        "v": float(np.max(np.abs(st.v))),
    }
    if w is not None:
        big["wrench"] = float(np.max(np.abs(w)))
    sizes = ", ".join(f"max|{k}| = {x:.3g}" for k, x in big.items())
    raise InvalidReferenceError(
        f"the control law produced a non-finite torque {tau.tolist()} at t = {t} from "
        f"finite inputs ({sizes}): "
        + (f"{', '.join(bad)} overflowed double precision. " if bad else "")
        + "An input is far too large to be a physical measurement (e.g. v in rad/s "
        "of order 1e150): check the sensor values and their units; if they are right, "
        "check the reference (q_D, qd_D, qdd_D) and the gains for huge values."
    )


def checked_sample(motion: MotionReference, robot: Robot, ref: Any, t: float) -> JointSample:
    """The motion reference's sample, validated (a reference defined outside the
    package, or one whose sample has the wrong sizes)."""
    nq, nv = robot.nq, robot.nv
    if not isinstance(ref, JointSample):
        raise InvalidReferenceError(
            f"{type(motion).__name__}.sample({t}) returned {type(ref).__name__}; a "
            "MotionReference must return a motionforce.JointSample(q, v, a)."
        )
    hint = f"The robot {robot.name!r} has nq = {nq}, nv = {nv}; fix {type(motion).__name__}.sample."
    err = InvalidReferenceError
    return JointSample(
        as_vector(ref.q, nq, f"the motion reference's q_D at t = {t}", error=err, hint=hint),
        as_vector(ref.v, nv, f"the motion reference's qd_D at t = {t}", error=err, hint=hint),
        as_vector(ref.a, nv, f"the motion reference's qdd_D at t = {t}", error=err, hint=hint),
    )


def compiled_step_refusal(
    built: bool,
    constraint: Constraint | None,
    governed: bool,
    other_friction: bool,
    surface_terms: bool,
    frozen_supported: bool = True,
) -> str | None:
    """Why the compiled kernel cannot run this controller, or None when it can
    (``frozen_supported``: the kernel can drop the surface's motion terms for this
    constraint, i.e. it computes the constraint's terms itself)."""
    if not built:
        return "motionforce._cstep is not built for this pinocchio (or MOTIONFORCE_NO_COMPILED)"
    if constraint is None:
        return "the compiled kernel needs a constraint (free motion runs the Python law)"
    if governed:
        return "the compiled kernel does not implement the velocity governor (velocity_limits)"
    if other_friction:
        return (
            "the compiled kernel implements the measured friction compensation (any "
            "MeasuredFriction) or None only, not a model-based feed-forward"
        )
    if not surface_terms and not frozen_supported:
        return (
            "the compiled kernel drops the moving-surface terms (surface_motion_terms=False) "
            "only for a compiled constraint (a built-in one or a SymbolicConstraint), not "
            "for one it differentiates or calls back in Python"
        )
    return None


def warn_projection(w_raw: FloatArray, w_des: FloatArray, t: float, stacklevel: int = 2) -> bool:
    """Warn (:class:`~motionforce.errors.ForceReferenceWarning`) if the desired wrench
    ``w_raw`` had a motion-subspace part (``w_des = Pi_f w_raw``); True if it warned."""
    d = w_raw - w_des
    leak = math.sqrt(float(d @ d))
    if leak <= 1e-6 * max(1.0, math.sqrt(float(w_raw @ w_raw))):
        return False
    warnings.warn(
        f"the desired wrench {np.round(w_raw, 6).tolist()} at t = {t} has a component "
        f"of norm {leak:.3g} in the motion subspace; it was projected onto the force "
        "subspace (a wrench there would fight the motion, eqn 4.6). Define omega_cD "
        "along the constraint normals (e.g. ConstraintForce) to silence this.",
        ForceReferenceWarning,
        stacklevel=stacklevel,
    )
    return True
