"""A constrained-dynamics plant: the stiff contact as the holonomic constraint itself.

The plant solves, at every evaluation, the KKT system of the constrained dynamics
(eqn 2.8 with ``tau_c = A' lambda``)::

    [[D, A'], [A, 0]] [qdd; lambda] = [tau - H; -gamma - 2 a hdot - a^2 h]

where ``A = G J_E``, ``hddot = A qdd + gamma`` and ``a`` is a Baumgarte rate that pulls
integration drift back onto the surface. The contact wrench the end-effector exerts on
the surface is ``omega_c = G' lambda`` (workspace components; :mod:`motionforce.conventions`).

**Real contacts** (:mod:`motionforce.contact_models`): ``friction=Friction(mu, viscous,
slip_velocity)`` adds regularised Coulomb plus viscous friction at the end-effector origin;
on a rigid surface it is linear in ``lambda`` (the sliding direction is known from the
state), so the KKT system keeps its size with friction columns added to ``A'`` and is still
solved exactly. ``contact=CompliantContact(stiffness, damping)`` replaces the surface rows
by unilateral Kelvin-Voigt springs (lift-off, re-contact, an approach from above); the
bilateral rows stay rigid. The law and its derivation are in
:mod:`motionforce.plants.contact_dynamics` (``ContactDynamics``), written once for both
modes.

Two modes:

* ``"continuous"``: fixed-step RK4; the controller is evaluated at every stage and the
  force loop (torque affine in the measured wrench, wrench affine in the torque, friction
  included) is solved exactly; the controller's integral of ``e`` is part of the ODE state.
* ``"sampled"``: the controller runs every ``control_period`` through its real-time
  :meth:`~motionforce.MotionForceController.compute` with the wrench measured at the
  sample instant (it reflects the previous period's torque), the torque is held (zero-order
  hold) and a :class:`~motionforce.plants.pinocchio.PinocchioPlant` is integrated in
  ``substeps`` RK4 steps per period.

The plant may use a different :class:`~motionforce.Robot` from the controller (e.g. a mass
error, :meth:`Robot.with_scaled_inertias <motionforce.Robot.with_scaled_inertias>`) for
robustness studies. The simulator owns the plant: its own
:class:`~motionforce.RobotState` and ``pinocchio.Data`` of the plant robot, even when the
plant is the controller's robot; it uses only the controller's public API and never writes
the controller's state or Data.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ._compiled_plant import CompiledStage, make_plant_kernel, sync_partition
from ._validation import (
    FloatArray,
    all_finite,
    as_choice,
    as_int,
    as_noise_std,
    as_positive,
    as_real,
    as_vector,
)
from .constraints.base import Constraint
from .contact_models import CompliantContact, ContactModel, Friction
from .control_output import ControlOutput
from .controller import MotionForceController
from .errors import (
    ContactLostError,
    ContactWarning,
    SaturationWarning,
    SimulationError,
    SimulationOptionError,
)
from .log import LogBuffer, SimulationLog, logged_rows
from .manifold import ConstraintManifold
from .plants.contact_dynamics import ContactSolution, LiftOffCounter, PlantTerms
from .plants.pinocchio import PinocchioPlant
from .robot import Robot

__all__ = ["Simulator"]


# ---------------------------------------------------------------------- internal records
@dataclass(slots=True)
class _Stage:
    """One evaluation of the closed loop (an RK4 stage of the continuous mode).

    Attributes:
        qdd: joint acceleration (nv,).
        integral_rate: ``d/dt`` of the controller's joint-space integral state (nv,).
        force_error: ``d/dt`` of the force-error integral, ``Pi_f (omega_cD - omega_c)`` (k,).
        out: the controller's :class:`~motionforce.ControlOutput`.
        wrench: contact wrench ON the surface with the applied torque (k,).
        lam: constraint multipliers (m,).
        tau: applied torque (nv,) (clipped to the effort limits when ``torque_limits="clip"``).
        plant: the plant terms used.
        sol: the plant's solution with ``tau``.
    """

    qdd: FloatArray
    integral_rate: FloatArray
    force_error: FloatArray
    out: ControlOutput
    wrench: FloatArray
    lam: FloatArray
    tau: FloatArray
    plant: PlantTerms
    sol: ContactSolution


def _start_hint(name: str, size: int, robot: Robot, what: str) -> str:
    """The fix for a bad start-state vector: ``q0``/``v0``, or the reference's sample."""
    if name in ("q0", "v0"):
        return (
            f"Pass a real {what} vector of {size} entries for the robot {robot.name!r}, or "
            "omit q0 and v0 to start from the motion reference."
        )
    return (
        f"Make the motion reference return a real {what} vector of {size} entries for "
        f"the robot {robot.name!r}, or pass q0 and v0."
    )


def _state_vector(value: ArrayLike, size: int, name: str, robot: Robot, what: str) -> FloatArray:
    """``value`` as a finite float vector of ``size`` (a copy), else ShapeError/NonFiniteError."""
    return as_vector(value, size, name, hint=_start_hint(name, size, robot, what)).copy()


_OPT = SimulationOptionError


def _check_noise(noise: object, seed: object, mode: str, k: int) -> FloatArray | None:
    """``wrench_noise`` as ``k`` standard deviations (None: no noise), or the error."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise SimulationOptionError(
            f"noise_seed must be an int, got {seed!r} (type {type(seed).__name__}); pass e.g. "
            "noise_seed=0 for a reproducible noise sequence."
        )
    if noise is None:
        return None
    if mode != "sampled":
        raise SimulationOptionError(
            f"wrench_noise={noise!r} needs mode='sampled': the continuous mode closes the force "
            "loop exactly and measures no wrench. Pass mode='sampled', or wrench_noise=None."
        )
    std = as_noise_std(noise, k, "wrench_noise", error=_OPT)
    return std if np.any(std > 0.0) else None


class Simulator:
    """Simulate a controller against the constrained plant (see the module docstring).

    The simulator owns the plant, a :class:`~motionforce.plants.pinocchio.PinocchioPlant`
    with its own :class:`~motionforce.RobotState` (and ``pinocchio.Data``) of the plant robot,
    where it factorises the mass matrix. It reads the
    controller only through its public API and never writes the controller's state or Data.
    When the plant is the controller's robot and the surface the controller's, the terms the
    controller has just computed at the same ``(q, v, t)`` are read instead of computed
    twice (same values, half the Pinocchio work).

    Args:
        controller: the :class:`~motionforce.MotionForceController`.
        constraint: the real surface (default: the controller's constraint).
        plant: the plant's robot (default: the controller's robot). Must have the same
            joints (names and order), workspace and end-effector frame; its inertias may
            differ.
        mode: ``"continuous"`` or ``"sampled"``.
        dt: integration step (continuous mode), s, > 0.
        control_period: controller period (sampled mode), s, > 0.
        substeps: plant RK4 steps per control period (sampled mode), integer >= 1.
        baumgarte: rate ``a`` (1/s, >= 0) of the constraint stabilisation ``hddot + 2 a
            hdot + a^2 h = 0``; 0 disables it.
        contact_check: ``"raise"`` (default), ``"warn"`` or ``"ignore"`` when a surface
            row's multiplier says the end-effector pulls on the surface (contact lost) or
            the residual ``|h|`` exceeds ``residual_limit``.
        residual_limit: largest admissible ``max |h|`` (units of ``h``), > 0.
        pull_tolerance: largest admissible pull force on a surface row, N, >= 0.
        torque_limits: ``"clip"`` (default): the plant applies the commanded torque clipped
            to the plant URDF's effort limits; ``"ignore"``: no limit. Either way every
            instant where ``|tau|`` exceeds a limit is flagged in ``SimulationLog.saturated``
            and :attr:`SimulationLog.saturation_count` (never silently).
        contact: :class:`~motionforce.contact_models.RigidContact` (default, the KKT
            plant above) or :class:`~motionforce.contact_models.CompliantContact` (Kelvin-
            Voigt surface rows with lift-off; the run may start above the surface). The
            integration step (``dt``, or ``control_period / substeps``) must keep RK4
            stable on the spring ``sqrt(k / m_eff) h``: checked at the start state. A
            lift-off is reported per ``contact_check`` and counted in
            :attr:`SimulationLog.lift_offs`.
        friction: :class:`~motionforce.contact_models.Friction` (regularised Coulomb plus
            viscous at the end-effector origin), or None (frictionless).
        wrench_noise: sampled mode: white Gaussian noise added to every wrench the
            controller receives, standard deviation per workspace axis (a number for every
            axis, or ``workspace_dim`` values; N for forces, N m for moments), or None (an
            ideal sensor). The log's ``wrench_measured`` is the noisy reading; ``wrench``
            stays the true contact wrench. :class:`motionforce.sensor.SensorSimulator` models
            a whole sensor (rate, delay, frame, faults) for loops that read one.
        noise_seed: seed of the noise, an int; every :meth:`run` restarts it, so two runs
            see the same noise sequence.
        compiled: continuous mode: run each RK4 step in one C++ call (the controller's
            compiled kernel and the compiled plant, ``motionforce/_ext/plant.hpp``) where
            they apply: a controller with a compiled kernel and no torque limits, a plant
            surface of the built-in constraints (or none). Sampled mode: the plant's
            substeps of each period in one C++ call (``PinocchioPlant(compiled=True)``).
            ``False``, or any step the C++ declines, runs the Python path (the reference
            implementation); the two agree to round-off.

    Raises:
        SimulationOptionError: an option of the wrong type or out of its range, or a plant
            whose joints, workspace or end-effector frame differ from the controller's.

    With a compliant contact in sampled mode the controller's sampled-stability check
    receives the contact's stiffness and damping and the start configuration.
    """

    def __init__(
        self,
        controller: MotionForceController,
        constraint: Constraint | None = None,
        plant: Robot | None = None,
        *,
        mode: Literal["continuous", "sampled"] = "continuous",
        dt: float = 1e-3,
        control_period: float = 1e-3,
        substeps: int = 4,
        baumgarte: float = 20.0,
        contact_check: Literal["raise", "warn", "ignore"] = "raise",
        residual_limit: float = 1e-6,
        pull_tolerance: float = 1e-9,
        torque_limits: Literal["clip", "ignore"] = "clip",
        contact: ContactModel | None = None,
        friction: Friction | None = None,
        wrench_noise: float | ArrayLike | None = None,
        noise_seed: int = 0,
        compiled: bool = True,
    ) -> None:
        # every check first: a rejected construction changes nothing
        if not isinstance(controller, MotionForceController):
            raise SimulationOptionError(
                f"controller must be a MotionForceController, got {controller!r} (type "
                f"{type(controller).__name__}). Build one with MotionForceController(robot, "
                "constraint, motion, force, gains)."
            )
        if constraint is not None and not isinstance(constraint, Constraint):
            raise SimulationOptionError(
                f"constraint must be a motionforce Constraint or None, got {constraint!r} (type "
                f"{type(constraint).__name__}). Pass e.g. constraints.Plane(point, normal), or "
                "None for the controller's own surface."
            )
        if plant is not None and not isinstance(plant, Robot):
            raise SimulationOptionError(
                f"plant must be a motionforce Robot or None, got {plant!r} (type "
                f"{type(plant).__name__}). Load it with Robot.from_urdf(...), or pass None to "
                "simulate the controller's own robot."
            )
        mode_ = as_choice(mode, "mode", ("continuous", "sampled"), error=_OPT)
        check = as_choice(contact_check, "contact_check", ("raise", "warn", "ignore"), error=_OPT)
        limits = as_choice(torque_limits, "torque_limits", ("clip", "ignore"), error=_OPT)
        if not isinstance(compiled, bool | np.bool_):
            raise SimulationOptionError(
                f"compiled must be True or False, got {compiled!r} (type "
                f"{type(compiled).__name__}). Pass compiled=False to run the Python reference "
                "path."
            )
        self._compiled = bool(compiled)
        self._dt = as_positive(
            dt, "dt", what="the integration step in seconds", example="1e-3", error=_OPT
        )
        self._Tc = as_positive(
            control_period,
            "control_period",
            what="the controller period in seconds",
            example="1e-3",
            error=_OPT,
        )
        self._sub = as_int(
            substeps, "substeps", minimum=1, what="plant RK4 steps per period", example=4,
            error=_OPT,
        )  # fmt: skip
        self._a = as_positive(
            baumgarte,
            "baumgarte",
            allow_zero=True,
            what="the constraint stabilisation rate in 1/s",
            hint="Pass e.g. baumgarte=20.0, or 0.0 to disable the stabilisation.",
            error=_OPT,
        )
        self._res_lim = as_positive(
            residual_limit,
            "residual_limit",
            what="the largest admissible max|h|",
            example="1e-6",
            error=_OPT,
        )
        self._pull_tol = as_positive(
            pull_tolerance,
            "pull_tolerance",
            allow_zero=True,
            unit="N",
            what="the largest admissible pull on the surface",
            example="1e-9",
            error=_OPT,
        )
        r = controller.robot
        p = plant if plant is not None else r
        self._check_plant(p, r)
        self._noise = _check_noise(wrench_noise, noise_seed, mode_, r.workspace_dim)
        self._noise_seed = noise_seed

        self._ctrl = controller
        man = controller.manifold
        self._constraint = (
            constraint if constraint is not None else (man.constraint if man else None)
        )
        self._plant = p
        self._plant_model = p.model
        # the plant physics: a PinocchioPlant (sampled mode steps it; the continuous mode
        # solves its ContactDynamics at every RK4 stage, closing the force loop exactly)
        compliant = contact is not None and bool(getattr(contact, "compliant", False))
        self._pp = PinocchioPlant(
            p, self._constraint, contact=contact, friction=friction,
            step=self._Tc / self._sub, baumgarte=self._a, torque_limits=cast(Any, limits),
            contact_check=cast(Any, check if compliant else "ignore"),
            residual_limit=self._res_lim, pull_tolerance=self._pull_tol,
            compiled=self._compiled,
        )  # fmt: skip
        self._dyn = self._pp.dynamics
        # the plant reports a compliant contact's lift-offs (and its rigid rows) itself
        self._guard_sampled = not self._dyn.compliant
        self._lift = LiftOffCounter()  # continuous mode (the plant counts in sampled mode)
        # same robot and surface as the controller: share the terms it computes (read-only)
        self._shared = p is r and (man is None or self._constraint is man.constraint)
        self._mode = mode_
        self._check = check
        self._k = r.workspace_dim
        self._rows = r.workspace_rows.astype(int)
        self._m = 0 if self._constraint is None else int(self._constraint.dim)
        eff = np.array(p.model.effortLimit, dtype=float)
        self._effort = np.where(eff > 0, eff, np.inf)
        self._clip = limits == "clip"
        self._plant_kernel: Any = None  # the compiled plant (False: not available)
        self._compiled_steps = 0
        if mode_ == "sampled" and not self._dyn.compliant:
            # rigid contact: the stiff limit; a compliant one is checked at the run's start
            controller.check_sampled_stability(self._Tc)

    @property
    def compiled_steps(self) -> int:
        """How many steps of the last continuous :meth:`run` ran compiled (one C++ call per
        RK4 step, see ``compiled``); the others ran the Python path."""
        return self._compiled_steps

    @staticmethod
    def _check_plant(plant: Robot, robot: Robot) -> None:
        """The plant must be the controller's arm up to its inertias."""
        what = None
        if plant.joint_names != robot.joint_names or plant.nq != robot.nq or plant.nv != robot.nv:
            what = (
                f"joints {plant.joint_names} (nq={plant.nq}, nv={plant.nv}), the controller's "
                f"robot {robot.name!r} has {robot.joint_names} (nq={robot.nq}, nv={robot.nv})"
            )
        elif plant.workspace != robot.workspace:
            what = f"workspace {plant.workspace}, the controller's robot has {robot.workspace}"
        elif plant.ee_frame != robot.ee_frame:
            what = (
                f"end-effector frame {plant.ee_frame!r}, the controller's robot has "
                f"{robot.ee_frame!r}"
            )
        if what is not None:
            raise SimulationOptionError(
                f"the plant {plant.name!r} has {what}; the plant must have the same joints "
                "(names and order), workspace and end-effector frame as the controller's robot, "
                "only its inertias may differ. Load the plant from the same URDF with the same "
                "locked joints, workspace and ee frame (e.g. with other link masses)."
            )

    # ------------------------------------------------------------------ plant
    def _plant_terms(
        self, q: FloatArray, v: FloatArray, t: float, out: ControlOutput | None = None
    ) -> PlantTerms:
        """The plant's terms at ``(q, v, t)`` (:meth:`ContactDynamics.terms`).

        ``out`` is the controller's output just evaluated at this very ``(q, v, t)``. When
        the plant is the controller's robot and the surface is the controller's, the
        Pinocchio and constraint terms are the ones the controller computed: they are read
        (read-only) from :attr:`MotionForceController.state` and ``out.manifold`` instead of
        being computed twice; the mass matrix is factorised in the plant's own Data.
        """
        if self._shared and out is not None:
            return self._dyn.terms(q, v, t, (self._ctrl.state, out.manifold))
        return self._dyn.terms(q, v, t)

    def _step_hint(self) -> str:
        if self._mode == "continuous":
            return f"dt = {self._dt:.3g} s"
        return f"control_period = {self._Tc:.3g} s, substeps = {self._sub}"

    def _report(self, msg: str | None) -> None:
        if msg is None or self._check == "ignore":
            return
        if self._check == "raise":
            raise ContactLostError(msg)
        import warnings

        warnings.warn(msg, ContactWarning, stacklevel=5)

    def _contact_guard(self, P: PlantTerms, sol: ContactSolution) -> None:
        if self._check == "ignore" or not self._m:
            return
        self._report(self._dyn.check(P, sol, self._step_hint()))

    def _watch_lift_off(self, P: PlantTerms) -> None:
        """Continuous mode: count (and report) compliant rows that stop pressing."""
        self._report(self._lift.update(self._dyn, P))

    def _check_compliant_step(self, P: PlantTerms) -> None:
        if not self._dyn.compliant:
            return
        if self._mode == "continuous":
            self._dyn.check_step(P, self._dt, lambda hs: f"Use dt <= {hs:.3g} s")
        else:
            sub = self._sub

            def fix(hs: float) -> str:
                return (
                    f"Use substeps >= {math.ceil(self._Tc / hs)} (now {sub}) or a shorter "
                    "control_period"
                )

            self._dyn.check_step(P, self._Tc / sub, fix)

    # ------------------------------------------------------------------ run
    def run(
        self,
        q0: ArrayLike | None = None,
        v0: ArrayLike | None = None,
        t_final: float | None = None,
        *,
        t0: float = 0.0,
        progress: bool | None = None,
        log_every: int = 1,
    ) -> SimulationLog:
        """Simulate from ``(q0, v0)`` at ``t0`` to ``t_final`` (s).

        The log has one row per ``log_every`` steps of ``dt`` (continuous mode) or
        ``control_period`` (sampled mode) from ``t0``, and one at the last step, the last
        instant ``t0 + n step <= t_final``. The controller's integrals are reset first (after
        every check: a rejected run leaves the controller as it was).

        Args:
            q0, v0: the initial state (nq,), (nv,); it must satisfy the constraint
                (``ConstraintManifold.project`` gives one). Omit both to start from the motion
                reference at ``t0`` projected onto the surface (``controller.manifold.project``),
                or the reference itself without a surface. With a ``CompliantContact`` only
                the rigid (bilateral) rows must hold: the tool may start above the surface
                (or in it, on the spring).
            t_final: the end time, s (required; after ``t0`` by at least one step).
            t0: the start time, s.
            progress: show a tqdm progress bar; ``None`` (default): only for long runs
                (over 5000 steps) when standard error is a terminal.
            log_every: keep one row in this many steps (control periods in sampled mode),
                integer >= 1.

        Raises:
            SimulationOptionError: a missing or bad ``t_final``, ``t0``, ``log_every`` or
                ``progress``; a span shorter than one step; only one of ``q0``, ``v0``.
            ShapeError / NonFiniteError: a bad ``q0`` or ``v0``.
            ContactLostError: an initial state off the surface (rigid rows); see
                ``contact_check`` (a lost rigid contact, a compliant contact's lift-off).
            SimulationOptionError: also a step beyond RK4's stability on a compliant
                contact's spring at the start state (the message gives the largest stable
                step).
            SimulationError: singular constrained dynamics, a diverging simulation.
        """
        r = self._plant
        if t_final is None:
            raise SimulationOptionError(
                "run() needs t_final, the end time in seconds; got None. Call e.g. "
                "run(q0, v0, 2.0) or run(t_final=2.0)."
            )
        t0_ = as_real(
            t0, "t0", expected="(the start time in seconds)", hint="Pass e.g. t0=0.0.", error=_OPT
        )
        tf = as_real(
            t_final,
            "t_final",
            expected="(the end time in seconds)",
            hint="Pass e.g. t_final=2.0.",
            error=_OPT,
        )
        if not tf > t0_:
            raise SimulationOptionError(
                f"t_final = {tf!r} s must be after t0 = {t0_!r} s. Pass a later t_final, e.g. "
                f"t_final={t0_ + 1.0!r}."
            )
        every = as_int(
            log_every, "log_every", minimum=1, what="keep one row in this many steps", example=1,
            error=_OPT,
        )  # fmt: skip
        if progress is not None and not isinstance(progress, bool | np.bool_):
            raise SimulationOptionError(
                f"progress must be True, False or None, got {progress!r}. Pass progress=True "
                "for a progress bar."
            )
        if self._mode == "continuous":
            step, step_name = self._dt, "dt"
        else:
            step, step_name = self._Tc, "control_period"
        n = math.floor((tf - t0_) / step + 1e-9)  # never step past t_final
        if n < 1:
            raise SimulationOptionError(
                f"{step_name} = {step!r} s is longer than the simulated span t_final - t0 = "
                f"{tf - t0_!r} s, so not one step would be taken. Use a smaller {step_name} "
                f"(e.g. {step_name}={(tf - t0_) / 100:.3g}) or a later t_final."
            )
        q, v = self._initial_state(q0, v0, t0_)
        P = self._plant_terms(q, v, t0_)
        if not (all_finite(P.H) and all_finite(P.Minv)):
            raise SimulationOptionError(
                f"the plant's dynamics are not finite at the initial state (max |v0| = "
                f"{float(np.max(np.abs(v))):.3g}): the velocity or configuration is far out "
                "of the physical range. Start from a moderate state, e.g. v0 = "
                f"np.zeros({r.nv}), or omit q0 and v0 to start from the motion reference."
            )
        h_rigid = np.abs(P.h[self._dyn.rigid_rows])
        if h_rigid.size and float(np.max(h_rigid)) > self._res_lim:
            raise ContactLostError(
                f"the initial state is not on the surface: max|h| = "
                f"{float(np.max(h_rigid)):.3g} > residual_limit = {self._res_lim:.3g}"
                f"{' on the rigid rows' if self._dyn.compliant else ''}. "
                "Use ConstraintManifold.project(q0, t0, v0) to get a consistent initial "
                "state, or omit q0 and v0 to start from the motion reference projected "
                "onto the surface."
            )
        self._check_compliant_step(P)
        ctrl = self._ctrl
        if self._mode == "sampled" and self._dyn.compliant:
            cm = cast(CompliantContact, self._dyn.contact)
            ctrl.check_sampled_stability(self._Tc, stiffness=cm.stiffness, damping=cm.damping, q=q)
        self._lift.reset()
        ctrl.reset()
        m_dep = self._m if ctrl.manifold is None else ctrl.robot.nv - ctrl.l
        buf = LogBuffer(
            logged_rows(n, every), r.nq, r.nv, self._k, ctrl.l, self._m, m_dep,
            friction=self._dyn.friction is not None,
        )  # fmt: skip
        bar = None
        if progress is None:
            progress = n > 5000 and sys.stderr.isatty()
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n, desc=f"motionforce {self._mode}", unit="step")
        try:
            if self._mode == "continuous":
                self._run_continuous(q, v, t0_, n, buf, bar, every)
            else:
                self._run_sampled(q, v, t0_, n, buf, bar, every)
        finally:
            if bar is not None:
                bar.close()
        log = buf.to_log(
            r.workspace, tuple(r.joint_names),
            lift_offs=self._pp.lift_offs if self._mode == "sampled" else self._lift.count,
            compliant=self._dyn.compliant,
        )  # fmt: skip
        if log.saturation_count:
            import warnings

            first = float(log.t[np.argmax(np.any(log.saturated, axis=1))])
            warnings.warn(
                f"actuator torque limits were reached at {log.saturation_count} logged instants "
                f"(first at t = {first:.4g} s); see SimulationLog.saturated. The error law of "
                "eqn 4.20 does not hold while a torque saturates.",
                SaturationWarning,
                stacklevel=2,
            )
        return log

    def _initial_state(
        self, q0: ArrayLike | None, v0: ArrayLike | None, t0: float
    ) -> tuple[FloatArray, FloatArray]:
        """The checked ``(q0, v0)``, or the reference's start projected onto the surface."""
        r = self._plant
        if (q0 is None) != (v0 is None):
            given, missing = ("q0", "v0") if v0 is None else ("v0", "q0")
            raise SimulationOptionError(
                f"{given} was given but {missing} is None; pass both q0 and v0, or neither "
                "(the run then starts from the motion reference at t0, projected onto the "
                "surface)."
            )
        if q0 is not None and v0 is not None:
            q = _state_vector(q0, r.nq, "q0", r, "configuration (nq)")
            return q, _state_vector(v0, r.nv, "v0", r, "velocity (nv)")
        ref = self._ctrl.motion.sample(t0)
        q = _state_vector(ref.q, r.nq, "the motion reference's q_D(t0)", r, "configuration (nq)")
        v = _state_vector(ref.v, r.nv, "the motion reference's qd_D(t0)", r, "velocity (nv)")
        if self._constraint is None:
            return q, v
        man = self._ctrl.manifold
        if man is None or man.constraint is not self._constraint:
            # the real surface is not the controller's: project onto the plant's surface
            man = ConstraintManifold(r, self._constraint)
        qp, vp = man.project(q, t0, v)
        return np.array(qp, dtype=float), np.array(vp, dtype=float)

    def _record(
        self,
        buf: LogBuffer,
        t: float,
        q: FloatArray,
        v: FloatArray,
        out: ControlOutput,
        measured: FloatArray,
        P: PlantTerms,
        sol: ContactSolution,
    ) -> None:
        ms = out.manifold
        buf.write(
            t, q, v, sol.tau, sol.wrench, measured, out.wrench_desired, out.e, out.e_dot,
            out.integral, sol.lam, P.h, P.hdot,
            0.0 if ms is None else float(np.linalg.norm(ms.J.T @ sol.wrench)), P.position,
            None if ms is None else ms.partition.dependent, np.abs(sol.tau) >= self._effort,
            self._dyn.summary(P, sol),
        )  # fmt: skip

    def _rhs(self, t: float, q: FloatArray, v: FloatArray, Z: FloatArray, W: FloatArray) -> _Stage:
        out = self._ctrl.evaluate(t, q, v, Z, W)
        P = self._plant_terms(q, v, t, out)
        sol = self._dyn.solve(P, out.tau_free, out.wrench_gain)
        tau = out.torque(sol.wrench)
        if tau is not sol.tau and (tau != sol.tau).any():
            # the controller's torque is not its affine law here (e.g. its own saturation
            # rule): the plant gets that torque, held fixed
            sol = self._dyn.solve(P, tau, None)
        if self._clip and np.any(np.abs(sol.tau) > self._effort):
            # the actuators saturate: the plant gets the clipped torque (logged as saturated)
            sol = self._dyn.solve(P, np.clip(sol.tau, -self._effort, self._effort), None)
        wrench = sol.wrench
        return _Stage(
            sol.qdd, out.integral_rate, out.force_error(wrench), out, wrench, sol.lam, sol.tau,
            P, sol,
        )  # fmt: skip

    def _compiled_stage(self, t: float, q: FloatArray, v: FloatArray) -> CompiledStage | None:
        """The compiled RK4 step of the continuous mode, or None (the Python path): it
        needs the controller's compiled kernel, a plant surface the C++ knows and no
        controller torque limits (their saturation rule stays in Python)."""
        ctrl = self._ctrl
        kernel = ctrl.compiled_kernel
        if kernel is None or not self._compiled:
            return None
        if self._plant_kernel is None:
            self._plant_kernel = make_plant_kernel(self._dyn, self._effort, self._clip) or False
        if self._plant_kernel is False:
            return None
        r = self._plant
        # the controller's output at the start: its limits, and its partition in the kernel
        out = ctrl.evaluate(t, q, v, np.zeros(r.nv), np.zeros(self._k))
        if out.limits is not None:
            return None
        return CompiledStage(
            kernel, self._plant_kernel, ctrl.motion,
            check=self._check != "ignore" and self._m > 0, nq=r.nq, nv=r.nv,
        )  # fmt: skip

    def _python_step(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        Z: FloatArray,
        W: FloatArray,
        record: bool,
        last: bool,
        buf: LogBuffer,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """One RK4 step of the continuous mode in Python (the reference path)."""
        model, dt = self._plant_model, self._dt
        h2 = 0.5 * dt
        s1 = self._rhs(t, q, v, Z, W)
        self._contact_guard(s1.plant, s1.sol)
        if self._dyn.compliant:
            self._watch_lift_off(s1.plant)
        if record:
            self._record(buf, t, q, v, s1.out, s1.wrench, s1.plant, s1.sol)
        if last:
            return q, v, Z, W
        a1, z1, w1 = s1.qdd, s1.integral_rate, s1.force_error
        q2 = pin.integrate(model, q, h2 * v)
        v2, Z2, W2 = v + h2 * a1, Z + h2 * z1, W + h2 * w1
        s2 = self._rhs(t + h2, q2, v2, Z2, W2)
        a2, z2, w2 = s2.qdd, s2.integral_rate, s2.force_error
        q3 = pin.integrate(model, q, h2 * v2)
        v3, Z3, W3 = v + h2 * a2, Z + h2 * z2, W + h2 * w2
        s3 = self._rhs(t + h2, q3, v3, Z3, W3)
        a3, z3, w3 = s3.qdd, s3.integral_rate, s3.force_error
        q4 = pin.integrate(model, q, dt * v3)
        v4, Z4, W4 = v + dt * a3, Z + dt * z3, W + dt * w3
        s4 = self._rhs(t + dt, q4, v4, Z4, W4)
        a4, z4, w4 = s4.qdd, s4.integral_rate, s4.force_error
        q = pin.integrate(model, q, dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
        v = v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        Z = Z + dt / 6.0 * (z1 + 2 * z2 + 2 * z3 + z4)
        W = W + dt / 6.0 * (w1 + 2 * w2 + 2 * w3 + w4)
        return q, v, Z, W

    def _run_continuous(
        self, q: FloatArray, v: FloatArray, t: float, n: int, buf: LogBuffer, bar: Any, every: int
    ) -> None:
        dt = self._dt
        Z = np.zeros(self._plant.nv)
        W = np.zeros(self._k)
        fast = self._compiled_stage(t, q, v)
        self._compiled_steps = 0
        watch = self._dyn.compliant
        lift = self._lift
        if fast is None:
            for i in range(n + 1):
                last = i == n
                q, v, Z, W = self._python_step(t, q, v, Z, W, last or i % every == 0, last, buf)
                if last:
                    break
                t = t + dt
                if bar is not None:
                    bar.update(1)
        else:
            x = fast.views  # the state lives in the compiled step's buffer
            xq, xv, xZ, xW = x["q"], x["v"], x["Z"], x["W"]
            xq[:], xv[:], xZ[:], xW[:] = q, v, Z, W
            rows = x["rows_contact"]
            kernel = self._ctrl.compiled_kernel
            leak = kernel.check_projection  # the controller warns of a projected wrench once
            fast.bind_log(buf, self._effort)  # a step writes its log row itself
            for i in range(n + 1):
                last = i == n
                record = last or i % every == 0
                if fast.step(t, dt, not last, buf.row if record else -1) == 0:
                    self._compiled_steps += 1
                    if watch:
                        self._report(lift.update_rows(rows > 0.5 if rows.size else None, t))
                    if record:
                        buf.row += 1
                    if leak and kernel.leak():
                        # the controller's own evaluation warns (the compiled step does not)
                        te = t if last else t + dt  # the flag is from the step's last stage
                        self._ctrl.evaluate(te, xq.copy(), xv.copy(), xZ.copy(), xW.copy())
                        leak = False
                else:  # declined: the Python path takes this step (and reports)
                    sync_partition(self._ctrl)
                    out = self._python_step(
                        t, xq.copy(), xv.copy(), xZ.copy(), xW.copy(), record, last, buf
                    )
                    xq[:], xv[:], xZ[:], xW[:] = out
                if last:
                    break
                t = t + dt
                if bar is not None:
                    bar.update(1)
            sync_partition(self._ctrl)
            q, v = xq.copy(), xv.copy()
        if not (all_finite(q) and all_finite(v)):
            raise SimulationError(
                f"the simulation diverged before t = {t:.6g} s (non-finite state). Reduce dt "
                f"(now {dt:.3g} s), or check the gains and the contact stiffness."
            )

    def _run_sampled(
        self, q: FloatArray, v: FloatArray, t: float, n: int, buf: LogBuffer, bar: Any, every: int
    ) -> None:
        ctrl, plant = self._ctrl, self._pp
        h = self._Tc / self._sub
        plant.reset(q, v, t)
        # initial measurement: the consistent wrench of the continuous law at t0
        out0 = ctrl.evaluate(t, q, v)
        measured = self._dyn.solve(plant.terms(), out0.tau_free, out0.wrench_gain).wrench
        std = self._noise
        if std is not None:
            rng = np.random.default_rng(self._noise_seed)
            measured = measured + std * rng.standard_normal(std.size)
        for i in range(n + 1):
            tau_cmd = ctrl.compute(t, q, v, measured)
            tau = plant.clip(tau_cmd)
            out = ctrl.last_output  # what compute() evaluated (same state, same integrals)
            P, sol = plant.evaluate(tau)
            if self._guard_sampled:
                self._contact_guard(P, sol)
            if i % every == 0 or i == n:
                self._record(buf, t, q, v, out, measured, P, sol)
            if i == n:
                break
            plant.integrate(tau, h, self._sub)
            q, v = plant.state()
            t = plant.time
            measured = plant.contact_wrench()
            if std is not None:
                measured = measured + std * rng.standard_normal(std.size)
            if bar is not None:
                bar.update(1)
