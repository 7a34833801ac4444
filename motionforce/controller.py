"""The motion/force controller: eqn 4.24 for any arm, fixed or moving surfaces.

For ``n`` joints, ``m`` constraint equations and ``l = n - m`` independent coordinates
``q1`` (see :mod:`motionforce.manifold`)::

    u   = q1D_dd + K_P e + K_D e_d + K_I int e,       e = q1D - q1          (eqn 4.17)
    tau = D (J_g u + Jdot_g qd1 + d gbar/dt) + H
          + J_E' Pi_f { omega_cD + K_F (omega_cD - Pi_f omega_c) + K_FI int (...) }
          + J_E' omega_f,  omega_f = Pi_m [f_m; r x f_m]           (eqns 4.24, 16'; issue 13)

With an exact model and a stiff contact, ``e'' + K_D e' + K_P e + K_I int e = 0``
(eqn 4.20, decoupled, LTI, poles assignable: :meth:`Gains.from_poles`) and the contact
wrench tracks ``omega_cD`` with error ``(omega_cD - omega_c)`` decaying through ``K_F``
(in continuous time the force error is zero; with a model error it shrinks by
``1 / (1 + K_F)``).

The measured wrench ``omega_c`` is the wrench the end-effector exerts ON the surface,
workspace components, ``LOCAL_WORLD_ALIGNED`` axes (:mod:`motionforce.conventions`). It is
projected on the force subspace before use, so friction and noise in motion directions do
not enter the force loop (eqn 4.6). Its motion-subspace part (friction: the linear force
``f_m`` of ``Pi_m omega_c`` and its moment about the contact point ``r``) is compensated by
the last term, its constraint-force part low-passed (``friction="measured"``, the default;
:class:`~motionforce.friction.MeasuredFriction`, ``docs/real-contacts.md``). On a
frictionless rigid contact ``Pi_m omega_c = 0`` and the law is the paper's.

**Torque and velocity limits**: the saturation rule of :mod:`motionforce.saturation`.

**Sampled time.** With the wrench measured at each sample of a digital loop (period
``T``), the force error is multiplied by ``-K_F`` every period: ``K_F >= 1`` is unstable
however small ``T`` is. Pass ``control_period`` to be warned, and use a
:class:`~motionforce.filters.LowPassWrenchFilter` (see :mod:`motionforce.filters`).

Without a constraint (``constraint=None``) the same class is the computed-torque
controller (Remark 4.1): ``tau = D u + H``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ._compiled_step import CompiledSteps, make_compiled_step
from ._controller_checks import (
    check_arguments,
    check_constraint_force,
    check_friction,
    check_limits,
    check_options,
    check_task_reference,
    checked_sample,
    raise_non_finite,
    warn_projection,
)
from ._controller_pickle import InitCall, PickleSupport
from ._python_law import LawOptions, LawStep, PythonLaw
from ._row_law import RowLaw, RowStep
from ._validation import FloatArray, all_finite, as_real, as_vector, both_finite
from .constraints.base import Constraint
from .control_output import ControlOutput
from .errors import (
    FrictionModelError,
    GainError,
    InvalidReferenceError,
)
from .filters import LowPassWrenchFilter
from .force_loop import SampledForceLoop, least_stable_row, sampled_force_loop, warn_unstable
from .friction import (
    CoulombViscous,
    FrictionEstimator,
    MeasuredCompensation,
    MeasuredFriction,
    friction_feedforward,
    update_estimator,
)
from .gains import Gains
from .manifold import ConstraintManifold, ManifoldState, Partition
from .references import (
    ConstraintForce,
    FixedJoint,
    ForceReference,
    JointFunction,
    JointSample,
    MotionReference,
    WrenchFunction,
    ZeroForce,
)
from .robot import Robot, RobotState
from .task_space import TaskReference

__all__ = ["MotionForceController"]


_WRENCH_HINT = "(workspace components [force; torque])"
_T_HINT = "Pass the time in s as a float, e.g. 0.001 (not a string or a bool)."


class MotionForceController(CompiledSteps, PickleSupport):
    """Hybrid motion/force controller of eqn 4.24 (with 16' for moving surfaces).

    A controller pickles (process pools, Dask workers): the copy is rebuilt from the
    construction arguments, takes the controller's state and continues as it would have.

    Args:
        robot: the arm (its model is the controller's model; the plant may differ).
        constraint: the contact ``h(chi, t) = 0``; ``None`` for free motion.
        motion: the joint-space reference ``q_D(t)``. A
            :class:`~motionforce.task_space.TaskReference` must be built on ``constraint``
            itself (:meth:`for_task` takes the robot and the constraint from it).
        force: the desired wrench ``omega_cD(chi, t)``; ``None``: no desired wrench (pure
            motion, or position control on the surface). A
            :class:`~motionforce.references.ConstraintForce` needs one magnitude or ``m``.
        gains: :class:`Gains` (required).
        partition: dependent joints ``q2`` (names or velocity indices); default automatic.
        surface_motion_terms: keep the moving-surface terms of eqn 16' (default True).
            False makes the controller treat the surface as frozen at each instant: the
            surface's velocity and acceleration terms (``2 G_t nu + h_tt`` in the drift,
            and ``gbar``'s contribution to it) are dropped. For studies only.
        wrench_filter: low-pass applied to the measured wrench in :meth:`compute`.
        control_period: the sampling period (s) you will call :meth:`compute` at, if any;
            with ``K_F >= 1`` and no filter this warns (see the module docstring).
        manifold_options: keyword arguments for :class:`ConstraintManifold`.
        friction: compensation of the motion-subspace part of the contact wrench
            (:mod:`motionforce.friction`): ``"measured"`` (default, ``MeasuredFriction()``)
            adds ``J_E' omega_f`` with the measured friction force (a
            :class:`~motionforce.friction.MeasuredFriction` sets its parts, the contact
            point and the low-pass of its constraint-force part); a
            :class:`~motionforce.friction.CoulombViscous` (coefficients given) or a
            :class:`~motionforce.friction.FrictionEstimator` (estimated online in
            :meth:`compute`) adds the model's friction feed-forward instead; ``None``:
            none (the paper's law).
        torque_limits, velocity_limits: effort (N m / N) and velocity (rad/s, m/s) limits of
            the saturation rule (:mod:`motionforce.saturation`): ``None`` (default: none),
            ``"urdf"`` (``effortLimit`` / ``velocityLimit``; entries <= 0: none) or nv values.
        compiled: use the compiled kernel (:mod:`motionforce._compiled`) in :meth:`compute`
            and :meth:`evaluate`: the whole law in C++, for every constraint (built-in ones
            compiled, Python ones called back for their terms), force reference, gains,
            filter, ``MeasuredFriction`` and torque limits. It declines a model-based
            friction feed-forward, ``velocity_limits``, ``surface_motion_terms=False`` on a
            constraint whose terms it does not compute itself (and free motion). ``None``
            (default): when available and applicable; ``False``: never; ``True``: required
            (raises if it cannot be used). Both give the same
            results to round-off; the Python law (the reference) runs every step the kernel
            declines (a singular partition, a bad input: it raises the error).

    Raises:
        GainError: gains of the wrong size.
        ConstraintError: an ill-posed constraint (e.g. ``m >= nv``).
        InvalidReferenceError: a motion or force reference of the wrong type, a
            ``ConstraintForce`` whose magnitudes do not match ``m``, a ``TaskReference`` on
            another constraint.
        FrictionModelError: a bad ``friction`` option.
        TorqueLimitError: bad ``torque_limits`` or ``velocity_limits``.
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint | None,
        motion: MotionReference,
        force: ForceReference | None,
        gains: Gains,
        *,
        partition: Sequence[str | int] | None = None,
        surface_motion_terms: bool = True,
        wrench_filter: LowPassWrenchFilter | None = None,
        control_period: float | None = None,
        manifold_options: dict[str, Any] | None = None,
        friction: str | MeasuredFriction | CoulombViscous | FrictionEstimator | None = "measured",
        torque_limits: str | npt.ArrayLike | None = None,
        velocity_limits: str | npt.ArrayLike | None = None,
        compiled: bool | None = None,
    ) -> None:
        init_call = InitCall(
            (robot, constraint, motion, force, gains),
            {
                "partition": partition, "surface_motion_terms": surface_motion_terms,
                "wrench_filter": wrench_filter, "control_period": control_period,
                "manifold_options": manifold_options, "friction": friction,
                "torque_limits": torque_limits, "velocity_limits": velocity_limits,
                "compiled": compiled,
            },
        )  # fmt: skip
        check_arguments(robot, constraint, motion, force, gains)
        check_task_reference(robot, constraint, motion)
        check_options(manifold_options, wrench_filter, compiled)
        measured, model_friction = check_friction(friction, constraint)
        self._limits, govern = check_limits(torque_limits, robot, velocity_limits)
        self._robot = robot
        self._model = robot.model
        self._state: RobotState = robot.create_state()
        self._motion = motion
        self._force: ForceReference = force if force is not None else ZeroForce()
        self._gains = gains
        self._k = robot.workspace_dim
        self._nv = robot.nv
        self._manifold: ConstraintManifold | None = None
        if constraint is not None:
            self._manifold = ConstraintManifold(
                robot, constraint, partition=partition, **(manifold_options or {})
            )
            self._l = self._manifold.l
        else:
            self._l = robot.nv
        gains.check_size(self._l, self._k)
        if self._manifold is not None and isinstance(self._force, ConstraintForce):
            check_constraint_force(self._force, self._manifold)
        self._surface_terms = bool(surface_motion_terms)
        self._filter = wrench_filter
        self._period = (
            None
            if control_period is None
            else as_real(control_period, "control_period", error=GainError)
        )
        if self._period is not None and self._period <= 0.0:
            raise GainError(
                f"control_period must be > 0 s, got {control_period!r}; pass the period of "
                "your loop (e.g. 0.001 for 1 kHz) or None."
            )
        self._kf = gains.kf if gains.kf.size == self._k else np.full(self._k, gains.kf[0])
        self._kfi = gains.kfi if gains.kfi.size == self._k else np.full(self._k, gains.kfi[0])
        self._kf_scalar = float(gains.kf[0]) if gains.kf.size == 1 else None
        self._has_kfi = bool(np.any(self._kfi))
        with np.errstate(divide="ignore"):
            self._w_lim = np.where(self._kfi > 0, gains.kfi_limit / self._kfi, np.inf)
        self._clamp_w = self._has_kfi and math.isfinite(gains.kfi_limit)
        self._measured = (  # the measured friction compensation and its filter state
            None if measured is None or self._manifold is None
            else MeasuredCompensation(measured, robot.workspace_rows)
        )  # fmt: skip
        self._model_friction = model_friction if self._manifold is not None else None
        self._estimator = model_friction if isinstance(model_friction, FrictionEstimator) else None
        self._lin = np.flatnonzero(robot.workspace_rows < 3)
        self._surface_rows = (
            np.flatnonzero(np.array(self._manifold.constraint.unilateral, dtype=bool))
            if self._manifold is not None
            else np.zeros(0, dtype=int)
        )
        if self._model_friction is not None and (
            self._surface_rows.size == 0 or not self._lin.size
        ):
            raise FrictionModelError(
                f"friction={type(model_friction).__name__} needs a surface (unilateral) row in "
                f"the constraint and linear workspace axes; "
                f"{type(self._manifold.constraint).__name__} has none. Use "  # type: ignore[union-attr]
                "friction='measured' (any constraint) or None."
            )
        self._aux_state: RobotState | None = None
        self._integral = np.zeros(self._nv)
        self._force_integral = np.zeros(self._k)
        self._last: tuple[float, FloatArray, FloatArray, bool] | None = None
        self._last_output: ControlOutput | None = None
        # the compiled kernel's last compute() has not been recorded / the state not updated
        self._kernel_record: float | None = None
        self._state_stale = False
        self._zero_k = np.zeros(self._k)
        self._kernel_steps = 0
        self._warned_projection = False
        self._nq = robot.nq
        # the package's references validate their own outputs; others are checked each step
        self._trusted_motion = type(motion) in (JointFunction, FixedJoint, TaskReference)
        self._trusted_force = type(self._force) in (WrenchFunction, ConstraintForce, ZeroForce)
        # a FixedJoint's sample is the same (read-only) record at every t: the compiled step
        # takes it once (when its sizes are the robot's; others are reported by compute())
        self._held: JointSample | None = None
        if type(motion) is FixedJoint:
            held = motion.sample(0.0)
            if held.q.shape == (robot.nq,) and held.v.shape == held.a.shape == (robot.nv,):
                self._held = held
        self._hint_q = f"The robot {robot.name!r} has nq={robot.nq}."
        self._hint_v = f"The robot {robot.name!r} has nv={robot.nv}."
        self._fast = make_compiled_step(
            compiled, robot, constraint, self._force, self._manifold, gains,
            kf=self._kf, kfi=self._kfi, kf_scalar=self._kf_scalar is not None,
            limits=self._limits, governed=govern is not None,
            other_friction=self._model_friction is not None,
            surface_terms=self._surface_terms, measured=self._measured,
            trusted_force=self._trusted_force,
        )  # fmt: skip
        # the Python law of the constrained controller (motionforce._python_law), and for a
        # one-equation constraint its float form (motionforce._row_law) for the lean step
        options = LawOptions(
            trusted_force=self._trusted_force, gains=(gains.kp, gains.kd, gains.ki),
            kf=self._kf, kfi=self._kfi, kf_scalar=self._kf_scalar, kfi_limit=gains.kfi_limit,
            measured=self._measured, surface_terms=self._surface_terms,
            in_range=type(self._force) in (ConstraintForce, ZeroForce),
            warn=functools.partial(self._warn_projection, stacklevel=5),
        )  # fmt: skip
        self._law = (
            None
            if self._manifold is None
            else PythonLaw(self._manifold, self._model, self._force, options)
        )
        # compute() forms the torque in the law's step (no record built unless it is read)
        # without torque limits, a friction model or the velocity governor
        self._lean: PythonLaw | RowLaw | None = None
        lean = self._limits is None and self._model_friction is None and govern is None
        if self._law is not None and self._manifold is not None and lean:
            self._lean = self._law
            if self._manifold.m == 1:
                self._lean = RowLaw(self._law, self._manifold, self._model, self._force, options)
        self._pending: LawStep | RowStep | None = None  # the lean step not recorded yet
        self._evaluated: LawStep | None = None  # the law's step of the last _evaluate
        self._has_ki = bool(np.any(gains.ki))
        if govern is not None:  # the velocity governor wraps the law (motionforce.saturation)
            self._evaluate = govern(type(self)._evaluate, self)  # type: ignore[method-assign]
        if self._period is not None:
            self.check_sampled_stability(self._period)
        self._init_call = init_call

    @classmethod
    def for_task(
        cls,
        task: TaskReference,
        force: ForceReference | None,
        gains: Gains,
        **kwargs: Any,
    ) -> MotionForceController:
        """The controller of a :class:`~motionforce.task_space.TaskReference`: the robot and
        the constraint are the task's (``MotionForceController(task.robot,
        task.constraint, task, force, gains, **kwargs)``).

        Raises:
            InvalidReferenceError: ``task`` is not a TaskReference.
        """
        if not isinstance(task, TaskReference):
            raise InvalidReferenceError(
                f"for_task needs a motionforce.TaskReference, got {type(task).__name__}; for "
                "another motion reference call MotionForceController(robot, constraint, "
                "motion, force, gains)."
            )
        return cls(task.robot, task.constraint, task, force, gains, **kwargs)

    # ------------------------------------------------------------------ properties
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def motion(self) -> MotionReference:
        """The motion reference ``q_D(t)`` the controller tracks (read-only)."""
        return self._motion

    @property
    def manifold(self) -> ConstraintManifold | None:
        return self._manifold

    @property
    def gains(self) -> Gains:
        return self._gains

    @property
    def l(self) -> int:  # noqa: E743 - the paper's name
        """Number of independent coordinates (``nv`` in free motion)."""
        return self._l

    @property
    def state(self) -> RobotState:
        """The robot state of the last evaluation (read-only use).

        After a step of the compiled kernel (which computes the same Pinocchio terms in
        C++), the first read updates it at that step's ``(q, v)``."""
        if self._state_stale:
            v = self._fast.views  # type: ignore[union-attr]
            self._state.update(v["q_in"], v["v_in"])
            self._state_stale = False
        return self._state

    @property
    def uses_compiled_step(self) -> bool:
        """True when :meth:`compute` runs the compiled step (see ``compiled``)."""
        return self._fast is not None

    @property
    def compiled_kernel(self) -> Any:
        """The controller's compiled kernel (:class:`~motionforce._compiled_step.CompiledKernel`,
        its buffer views and its ``_cstep.Kernel``), or None; for simulators that evaluate the
        law in C++. Its state is the controller's while ``owns_state`` is True."""
        return self._fast

    @property
    def compiled_terms(self) -> bool:
        """True when the compiled kernel computes the constraint's terms without calling
        Python (a built-in constraint, a ``SymbolicConstraint``'s generated C); False when it
        calls the user's functions for finite differences (a ``FunctionConstraint``, a
        ``Moving`` on a ``FunctionMotion``), calls a Python constraint back (a user
        subclass), or without the kernel. ``compiled_kernel.terms`` names which."""
        return self._fast is not None and self._fast.compiled_terms

    @property
    def compiled_steps(self) -> int:
        """How many :meth:`compute` calls the compiled kernel has taken (the others ran the
        Python law: a step it declines, see ``compiled``)."""
        return self._kernel_steps

    @property
    def last_output(self) -> ControlOutput:
        """The :class:`ControlOutput` of the last successful :meth:`compute` call.

        A read of what the step computed: after a step of the compiled kernel, the first
        read copies the kernel's outputs into the record (nothing is re-evaluated).

        Raises:
            InvalidReferenceError: before the first :meth:`compute` (or after :meth:`reset`).
        """
        if self._last_output is None and self._kernel_record is not None:
            self._last_output = self._fast.record(self._kernel_record)  # type: ignore[union-attr]
            self._kernel_record = self._pending = None
        if self._last_output is None and self._pending is not None and self._lean is not None:
            self._last_output = self._lean.record(self._pending, self._limits)  # type: ignore[arg-type]
            self._pending = None
        if self._last_output is None:
            raise InvalidReferenceError("last_output is only set by compute(); call it first.")
        return self._last_output

    @property
    def integral_state(self) -> FloatArray:
        """Joint-space integral state ``Z`` (nv,); ``int e = Z[q1 indices]``.

        Kept in joint space so that a re-partition keeps it continuous.
        """
        self._take_state()
        return self._integral.copy()

    @integral_state.setter
    def integral_state(self, value: npt.ArrayLike) -> None:
        Z = as_vector(value, self._nv, "integral_state").copy()
        self._take_state()
        self._integral = Z

    @property
    def force_integral_state(self) -> FloatArray:
        """Integral of the projected force error (k,), used when ``kfi > 0``."""
        self._take_state()
        return self._force_integral.copy()

    @force_integral_state.setter
    def force_integral_state(self, value: npt.ArrayLike) -> None:
        W = as_vector(value, self._k, "force_integral_state").copy()
        self._take_state()
        self._force_integral = W

    def reset(self) -> None:
        """Zero the integrals, forget the previous call's time and the filter state."""
        self._integral[:] = 0.0
        self._force_integral[:] = 0.0
        self._last = None
        self._last_output = None
        self._kernel_record = self._pending = None
        if self._fast is not None:
            self._fast.owns_state = False
        if self._filter is not None:
            self._filter.reset()
        if self._estimator is not None:
            self._estimator.reset()
        if self._measured is not None:
            self._measured.reset()

    def check_sampled_stability(
        self,
        period: float,
        *,
        stiffness: float | None = None,
        damping: float = 0.0,
        q: npt.ArrayLike | None = None,
    ) -> SampledForceLoop:
        """The sampled force loop at this period (:mod:`motionforce.force_loop`); warns
        (:class:`~motionforce.errors.SampledForceLoopWarning`) only where it is predicted
        unstable.

        Args:
            period: the control period ``T``, s.
            stiffness: the contact stiffness ``k`` along the surface normals, N/m; None
                (unknown): the stiff limit, where ``K_F < 1`` (with no filter) is the rule.
            damping: the contact damping ``c``, N s/m.
            q: the configuration (nq,) at which the effective mass
                ``m_eff = 1 / (n' J_E D^-1 J_E' n)`` is computed (default: the last
                evaluated state, else the robot's ``q_ref``); used only with ``stiffness``.

        Returns:
            The :class:`~motionforce.force_loop.SampledForceLoop` of the least stable
            constraint row (the surface rows get ``stiffness``; orientation rows the stiff
            limit). In free motion, the stiff-limit record of ``K_F`` (no warning).

        Raises:
            GainError: a bad ``period``, ``stiffness`` or ``damping``.
            ShapeError / NonFiniteError: a bad ``q``.
        """
        period = as_real(period, "period", error=GainError)
        if not period > 0:
            raise GainError(f"period must be > 0 s, got {period!r}; e.g. 0.001 for a 1 kHz loop.")
        alpha = 1.0 if self._filter is None else self._filter.alpha
        man = self._manifold
        kf_max = float(np.max(self._kf)) if self._k else 0.0
        kfi_max = float(np.max(self._kfi)) if self._k else 0.0
        if man is None:
            return sampled_force_loop(period, kf_max, kfi=kfi_max, alpha=alpha)
        if stiffness is None:
            rec = sampled_force_loop(period, kf_max, kfi=kfi_max, alpha=alpha, damping=damping)
        else:
            rec = self._compliant_loop(period, stiffness, damping, q, alpha)
        if not rec.stable:
            warn_unstable(rec, period, alpha, stacklevel=3)
        return rec

    def _compliant_loop(
        self, period: float, stiffness: float, damping: float, q: Any, alpha: float
    ) -> SampledForceLoop:
        """The least stable row's loop (``check_sampled_stability`` with a stiffness)."""
        man = self._manifold
        if man is None:  # check_sampled_stability handles free motion before
            return sampled_force_loop(period, 0.0)
        if self._aux_state is None:
            self._aux_state = self._robot.create_state()
        if q is not None:
            q_at = as_vector(q, self._nq, "q", hint=self._hint_q)
        elif self._last is not None:
            q_at = self.state.q.copy()
        else:
            q_at = np.array(self._robot.q_ref, dtype=float)
        st = self._aux_state.update(q_at, np.zeros(self._nv))
        t = self._last[0] if self._last is not None else float(getattr(self._motion, "t0", 0.0))
        ms = man.evaluate(st, t, commit=False)
        Minv = st.J_E @ np.linalg.solve(st.D, st.J_E.T)
        return least_stable_row(
            period, ms.G_w, Minv, self._kf, self._kfi, self._surface_rows,
            stiffness=stiffness, damping=damping, alpha=alpha,
        )  # fmt: skip

    # ------------------------------------------------------------------ the law
    def evaluate(
        self,
        t: float,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        integral: npt.ArrayLike | None = None,
        force_integral: npt.ArrayLike | None = None,
    ) -> ControlOutput:
        """Evaluate eqn 4.24 at ``(t, q, v)``; the torque is affine in the measured wrench.

        Pure apart from the manifold's partition choice (kept only when the evaluation
        succeeds): the integral state is taken from the arguments (or the controller's own
        state) and not advanced.

        Raises:
            ShapeError / NonFiniteError: bad ``t``, ``q``, ``v``.
            InvalidReferenceError: a reference returning a wrong shape or NaN, or a
                non-finite result.
            SingularPartitionError: the partition became singular.
        """
        t = as_real(t, "t", hint=_T_HINT)
        if integral is None or force_integral is None:
            self._take_state()
        Z = self._integral if integral is None else as_vector(integral, self._nv, "integral")
        Wi = (
            self._force_integral
            if force_integral is None
            else as_vector(force_integral, self._k, "force_integral")
        )
        if self._fast is not None:
            fast_out = self._evaluate_compiled(t, q, v, Z, Wi)
            if fast_out is not None:
                return fast_out
        self._take_state()
        out = self._evaluate(t, q, v, Z, Wi)
        if not (all_finite(out.tau_free) and all_finite(out.wrench_gain)):
            raise_non_finite(self._state, out.tau_free, t, out)
        ms = out.manifold
        if ms is not None and ms.partition is not self._manifold.partition:  # type: ignore[union-attr]
            self._manifold.set_partition(ms.partition)  # type: ignore[union-attr]
        return out

    def _evaluate(
        self, t: float, q: npt.ArrayLike, v: npt.ArrayLike, Z: FloatArray, Wi: FloatArray
    ) -> ControlOutput:
        """:meth:`evaluate` with ``t`` and the integral states already validated; does not
        keep the manifold's partition (the caller does, once its step has succeeded)."""
        state = self._state.update(q, v)
        ref = self._sample(t)
        law = self._law
        if law is None:
            return self._free_motion(t, state, ref, Z)
        step = self._evaluated = law.step(state, ref, t, Z, Wi)
        out = law.record(step, self._limits)
        if self._model_friction is not None:
            out.tau_free, out.wrench_gain = friction_feedforward(
                self._model_friction, state, out.manifold, self._surface_rows,  # type: ignore[arg-type]
                self._lin, out.tau_free, out.wrench_gain,
            )  # fmt: skip
        return out

    def _free_motion(self, t: float, state: RobotState, ref: Any, Z: FloatArray) -> ControlOutput:
        """The computed-torque law of free motion (Remark 4.1): ``tau = D u + H``."""
        g = self._gains
        e = pin.difference(self._model, state.q, ref.q)
        ed = ref.v - state.v
        u = ref.a + g.kp * e + g.kd * ed
        if self._has_ki:
            u = u + g.ki * Z
        tau_free = state.D.dot(u) + state.H
        return ControlOutput(
            t, tau_free, np.zeros((self._nv, self._k)), e, ed, np.array(Z), e, u, u,
            np.zeros(self._k), np.zeros(self._k), None,
            None if self._limits is None else tau_free - state.H, self._limits,
        )  # fmt: skip

    def _warn_projection(
        self, w_raw: FloatArray, w_des: FloatArray, t: float, stacklevel: int = 4
    ) -> bool:
        """Warn once per controller (the compiled step and the law share the flag) of a
        projected wrench; True once it has warned. ``stacklevel`` points at the user's call
        (5 from :meth:`PythonLaw.step`, one frame deeper)."""
        if not self._warned_projection:
            self._warned_projection = warn_projection(w_raw, w_des, t, stacklevel=stacklevel)
        return self._warned_projection

    def compute(
        self,
        t: float,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        wrench: npt.ArrayLike | None = None,
    ) -> FloatArray:
        """Joint torques for one control step (the call a real-time loop makes).

        Args:
            t: time, s (a real number, increasing between calls; the integrals advance by
                the elapsed time with the previous call's error, forward Euler).
            q: measured configuration (nq,).
            v: measured velocity (nv,).
            wrench: measured ``omega_c`` (k,): the wrench the end-effector exerts ON the
                surface, ``LOCAL_WORLD_ALIGNED``, ``[force; torque]`` workspace components.
                Filtered by ``wrench_filter`` if one is set. May be None in free motion.

        Returns:
            ``tau`` (nv,), N m or N; always finite.

        The step is transactional: when it raises, the partition, the integrals, the
        filter state and :attr:`last_output` are exactly as before the call.

        Raises:
            ShapeError / NonFiniteError: bad inputs (never a NaN torque).
            InvalidReferenceError: time going back, a reference returning a bad value, or
                finite inputs so large that the torque overflows.
            SingularPartitionError: the configuration is at a singular partition.
        """
        if self._fast is not None:
            tau_fast = self._compute_compiled(t, q, v, wrench)
            if tau_fast is not None:
                return tau_fast
            self._take_state()
        t = as_real(t, "t", hint=_T_HINT)
        if wrench is None:
            if self._manifold is not None:
                raise InvalidReferenceError(
                    "a constrained controller needs the measured wrench omega_c (k values); "
                    "pass zeros if no sensor is available (the force loop then runs open-loop)."
                )
            w = np.zeros(self._k)
        else:
            w = as_vector(wrench, self._k, "wrench", hint=_WRENCH_HINT)
        # the step is transactional: state (integrals, filter, partition) changes only on
        # success
        Z, W = self._integral, self._force_integral
        if self._last is not None:
            t_prev, rate_prev, ferr_prev, saturated = self._last
            dt = t - t_prev
            if dt < 0:
                raise InvalidReferenceError(
                    f"compute() was called at t = {t} after t = {t_prev}: time must not go back. "
                    "Pass increasing times, or call reset() to restart the controller."
                )
            if not saturated:  # anti-windup: no integration while the torque saturates
                Z = Z + dt * rate_prev
                W = W + dt * ferr_prev
                if self._clamp_w:
                    W = np.clip(W, -self._w_lim, self._w_lim)
            if not both_finite(Z, W):
                raise InvalidReferenceError(
                    f"the integral state overflows at t = {t} (dt = {dt} s after t = {t_prev}): "
                    "the time step is too large for the error; pass the real sample times."
                )
        saved = None if self._filter is None else self._filter.state
        lean = self._lean
        step: LawStep | RowStep | None = None
        out: ControlOutput | None = None
        part: Partition | None
        ms: ManifoldState | None
        self._evaluated = None
        try:
            if self._filter is not None:
                w = self._filter.update(w)
            if lean is not None:  # the law forms the torque; the record is built if it is read
                tau, ferr, step = lean.run(self._state.update(q, v), self._sample(t), t, Z, W, w)
                rate, saturated, part = step.rate, False, step.partition
                if not all_finite(tau):  # inputs were finite: report loudly
                    raise_non_finite(self._state, tau, t, lean.record(step, None), w)  # type: ignore[arg-type]
            else:
                out = self._evaluate(t, q, v, Z, W)
                step, ms = self._evaluated, out.manifold
                part = None if ms is None else ms.partition
                if ms is None and self._limits is None:
                    tau, ferr = out.tau_free.copy(), out.wrench_desired
                else:
                    tau, ferr = out.torque(w), out.force_error(w)
                rate, saturated = out.integral_rate, out.saturated
                if not all_finite(tau):  # inputs were finite: report loudly
                    raise_non_finite(self._state, tau, t, out, w)
        except BaseException:
            if self._filter is not None:
                self._filter.state = saved
            raise
        if part is not None and part is not self._manifold.partition:  # type: ignore[union-attr]
            self._manifold.set_partition(part)  # type: ignore[union-attr]
        self._integral, self._force_integral = Z, W
        self._last = (t, rate, ferr, saturated)
        self._last_output, self._kernel_record = out, None
        self._pending = step if out is None else None
        if self._estimator is not None and part is not None:
            ms = out.manifold if out is not None else step.ms  # type: ignore[union-attr]
            update_estimator(self._estimator, self._state, ms, self._surface_rows, self._lin, w)  # type: ignore[arg-type]
        if self._measured is not None and step is not None:
            (lean if out is None else self._law).commit(t, step, w)  # type: ignore[union-attr, arg-type]
        return tau

    def _sample(self, t: float) -> Any:
        if self._held is not None:  # a FixedJoint of the robot's sizes (t is checked)
            return self._held
        ref = self._motion.sample(t)
        if not (
            self._trusted_motion
            and ref.q.shape == (self._nq,)
            and ref.v.shape == (self._nv,)
            and ref.a.shape == (self._nv,)
        ):
            ref = checked_sample(self._motion, self._robot, ref, t)
        return ref
