"""A constrained-dynamics plant: the stiff contact as the holonomic constraint itself.

The plant solves, at every evaluation, the KKT system of the constrained dynamics
(eqn 2.8 with ``tau_c = A' lambda``)::

    [[D, A'], [A, 0]] [qdd; lambda] = [tau - H; -gamma - 2 a hdot - a^2 h]

where ``A = G J_E``, ``hddot = A qdd + gamma`` and ``a`` is a Baumgarte rate that pulls
integration drift back onto the surface. The contact wrench the end-effector exerts on
the surface is ``omega_c = G' lambda`` (workspace components; :mod:`motionforce.conventions`).

Two modes:

* ``"continuous"``: fixed-step RK4; the controller is evaluated at every stage and the
  force loop (torque affine in the measured wrench, wrench affine in the torque) is solved
  exactly; the controller's integral of ``e`` is part of the ODE state.
* ``"sampled"``: the controller runs every ``control_period`` through its real-time
  :meth:`~motionforce.MotionForceController.compute` with the wrench measured at the
  sample instant (it reflects the previous period's torque), the torque is held (zero-order
  hold) and the plant is integrated in ``substeps`` RK4 steps per period.

The plant may use a different :class:`~motionforce.Robot` from the controller (e.g. a mass
error) for robustness studies. The simulator owns the plant: its own
:class:`~motionforce.RobotState` and ``pinocchio.Data`` of the plant robot, even when the
plant is the controller's robot; it uses only the controller's public API and never writes
the controller's state or Data.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ._validation import (
    FloatArray,
    all_finite,
    as_choice,
    as_int,
    as_positive,
    as_real,
    as_vector,
)
from .constraints.base import Constraint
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
from .robot import Robot

__all__ = ["Simulator"]


# ---------------------------------------------------------------------- internal records
@dataclass(slots=True)
class _PlantTerms:
    """The plant's dynamics and contact terms at one ``(q, v, t)``.

    Computed by the simulator's own :class:`~motionforce.RobotState` of the plant robot, or
    read from the controller's outputs at the same ``(q, v, t)`` when the plant and the
    surface are the controller's; ``D^-1`` is always factorised in the plant's own
    ``pinocchio.Data``. Shapes: ``nv`` plant
    velocities, ``m`` surface equations (0 without a surface), ``k`` workspace axes; frames
    per :mod:`motionforce.conventions`. ``H`` and ``position`` are read-only views into the
    plant state, valid until its next update (copy what you keep).

    Attributes:
        t: time, s.
        H: Coriolis, centrifugal and gravity torques (nv,), N m (N for prismatic joints).
        Minv: inverse of the plant's mass matrix ``D^-1`` (nv, nv), from Pinocchio's
            Cholesky factorisation of ``D`` in the plant's Data.
        position: end-effector origin in the world (3,), m.
        A: constraint Jacobian ``dh/dq = G J_E`` (m, nv).
        rhs: constraint row of the KKT system, ``-gamma - 2 a hdot - a^2 h`` (m,).
        G_w: workspace columns of ``dh/dchi`` (m, k): the wrench ON the surface is
            ``G_w' lambda``.
        h: constraint residual (m,), units of ``h``.
        hdot: its rate ``A v + h_t`` (m,).
    """

    t: float
    H: FloatArray
    Minv: FloatArray
    position: FloatArray
    A: FloatArray
    rhs: FloatArray
    G_w: FloatArray
    h: FloatArray
    hdot: FloatArray


class _Solution(NamedTuple):
    """The constrained dynamics solved for one torque law (see :meth:`Simulator._solve`).

    Attributes:
        qdd: joint acceleration (nv,), rad/s^2 (m/s^2 for prismatic joints).
        lam: constraint multipliers (m,).
        wrench: contact wrench ``omega_c = G_w' lambda`` the end-effector exerts ON the
            surface (k,), workspace components, N and N m.
    """

    qdd: FloatArray
    lam: FloatArray
    wrench: FloatArray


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
    """

    qdd: FloatArray
    integral_rate: FloatArray
    force_error: FloatArray
    out: ControlOutput
    wrench: FloatArray
    lam: FloatArray
    tau: FloatArray
    plant: _PlantTerms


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


class Simulator:
    """Simulate a controller against the constrained plant (see the module docstring).

    The simulator owns the plant: its own :class:`~motionforce.RobotState` (and
    ``pinocchio.Data``) of the plant robot, where it factorises the mass matrix. It reads the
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

    Raises:
        SimulationOptionError: an option of the wrong type or out of its range, or a plant
            whose joints, workspace or end-effector frame differ from the controller's.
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

        self._ctrl = controller
        man = controller.manifold
        self._constraint = (
            constraint if constraint is not None else (man.constraint if man else None)
        )
        self._plant = p
        self._plant_model = p.model
        self._pstate = p.create_state()  # the plant's own RobotState and pinocchio.Data
        self._pdata = self._pstate.data
        # same robot and surface as the controller: share the terms it computes (read-only)
        self._shared = p is r and (man is None or self._constraint is man.constraint)
        self._mode = mode_
        self._check = check
        self._k = r.workspace_dim
        self._rows = r.workspace_rows.astype(int)
        self._m = 0 if self._constraint is None else int(self._constraint.dim)
        self._unilateral = (
            np.array(self._constraint.unilateral, dtype=bool)
            if self._constraint
            else np.zeros(0, bool)
        )
        eff = np.array(p.model.effortLimit, dtype=float)
        self._effort = np.where(eff > 0, eff, np.inf)
        self._clip = limits == "clip"
        self._no_rows = (np.zeros(0), np.zeros((0, r.nv)), np.zeros((0, self._k)))
        if mode_ == "sampled":
            controller.check_sampled_stability(self._Tc)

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
    ) -> _PlantTerms:
        """The plant's terms at ``(q, v, t)`` (see :class:`_PlantTerms`).

        ``out`` is the controller's output just evaluated at this very ``(q, v, t)``. When
        the plant is the controller's robot and the surface is the controller's, the
        Pinocchio and constraint terms are the ones the controller computed: they are read
        (read-only) from :attr:`MotionForceController.state` and ``out.manifold`` instead of
        being computed twice. The mass matrix is copied into the plant's own Data for the
        factorisation, so the controller's Data is never written. Otherwise the plant's own
        state computes everything.
        """
        ms = None if out is None else out.manifold
        data = self._pdata
        if self._shared and out is not None and (ms is not None or not self._m):
            st = self._ctrl.state
            data.M[:, :] = st.D
            pin.cholesky.decompose(self._plant_model, data)
            Minv = pin.cholesky.computeMinv(self._plant_model, data)
            if ms is None:
                h0, A0, G0 = self._no_rows
                return _PlantTerms(t, st.H, Minv, st.position, A0, h0, G0, h0, h0)
            hdot = ms.A @ v + ms.h_t
            rhs = -ms.gamma - 2 * self._a * hdot - self._a**2 * ms.h
            return _PlantTerms(t, st.H, Minv, st.position, ms.A, rhs, ms.G_w, ms.h, hdot)
        st = self._pstate.update(q, v)
        # D^-1 from the Cholesky factors of the D that crba left in the plant's own Data
        pin.cholesky.decompose(self._plant_model, data)
        Minv = pin.cholesky.computeMinv(self._plant_model, data)
        if not self._m:
            h0, A0, G0 = self._no_rows
            return _PlantTerms(t, st.H, Minv, st.position, A0, h0, G0, h0, h0)
        c = self._constraint
        if c is None:  # pragma: no cover - _m > 0 implies a constraint
            raise SimulationError("internal: constraint rows without a constraint")
        terms = c.evaluate(st.placement, t, st.twist6)
        A = terms.G @ st.J6
        hdot = A @ v + terms.h_t
        rhs = -(terms.G @ st.drift6 + terms.drift) - 2 * self._a * hdot - self._a**2 * terms.h
        G_w = terms.G if self._k == 6 else terms.G[:, self._rows]
        return _PlantTerms(t, st.H, Minv, st.position, A, rhs, G_w, terms.h, hdot)

    def _solve(self, P: _PlantTerms, tau_free: FloatArray, B: FloatArray | None) -> _Solution:
        """``qdd``, ``lambda`` and the wrench for ``tau = tau_free + B omega`` (exact loop).

        Schur complement of the KKT system: ``qdd = D^-1 (tau - H - A' lambda)``,
        ``A qdd = rhs``; with the measured wrench ``omega = G_w' lambda`` fed back through
        ``B`` the system stays linear in ``lambda``.
        """
        Minv = P.Minv
        a0 = Minv @ (tau_free - P.H)
        if not self._m:
            return _Solution(a0, np.zeros(0), np.zeros(self._k))
        A, G_w = P.A, P.G_w
        MA = Minv @ A.T
        C = Minv @ (B @ G_w.T) - MA if B is not None else -MA
        S = A @ C
        r = P.rhs - A @ a0
        if self._m == 1:
            s00 = float(S[0, 0])
            if not abs(s00) > 1e-300:
                raise SimulationError(self._singular_message(P, f"A D^-1 A' = {s00!r}"))
            lam = r / s00
        else:
            try:
                lam = np.linalg.solve(S, r)
            except np.linalg.LinAlgError:
                raise SimulationError(
                    self._singular_message(P, f"A D^-1 A' = {np.round(S, 6).tolist()} is singular")
                ) from None
        qdd: FloatArray = a0 + C @ lam
        return _Solution(qdd, lam, np.asarray(G_w.T @ lam, dtype=float))

    def _singular_message(self, P: _PlantTerms, what: str) -> str:
        return (
            f"the constrained dynamics are singular at t = {P.t:.6g} s, end-effector at "
            f"{np.round(P.position, 6).tolist()} m: {what} (the constraint gradients are zero "
            "or dependent in joint space at this configuration, e.g. the arm is stretched "
            "along the surface normal or two surface rows are parallel). Start the arm away "
            "from this configuration, or remove the dependent constraint rows."
        )

    def _contact_guard(self, P: _PlantTerms, lam: FloatArray) -> None:
        if self._check == "ignore" or not self._m:
            return
        t, h = P.t, P.h
        msg = None
        press = -lam * np.linalg.norm(P.G_w, axis=1)
        pulling = self._unilateral & (press < -self._pull_tol)
        if np.any(pulling):
            i = int(np.argmax(pulling))
            msg = (
                f"contact lost at t = {t:.6g} s: constraint row {i} would need a pull of "
                f"{-press[i]:.3g} N on the surface (a real contact can only push; "
                f"pull_tolerance = {self._pull_tol:.3g} N). Raise the desired normal force, "
                "slow the motion, or ramp the force in."
            )
        elif float(np.max(np.abs(h))) > self._res_lim:
            msg = (
                f"the end-effector left the surface at t = {t:.6g} s: constraint residual "
                f"max|h| = {float(np.max(np.abs(h))):.3g} > residual_limit = "
                f"{self._res_lim:.3g}. Reduce the step (dt = {self._dt:.3g} s, control_period "
                f"= {self._Tc:.3g} s) or raise the Baumgarte rate (baumgarte = {self._a:.3g})."
            )
        if msg is not None:
            if self._check == "raise":
                raise ContactLostError(msg)
            import warnings

            warnings.warn(msg, ContactWarning, stacklevel=4)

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
                or the reference itself without a surface.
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
            ContactLostError: an initial state off the surface; see ``contact_check``.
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
        if self._m and float(np.max(np.abs(P.h))) > self._res_lim:
            raise ContactLostError(
                f"the initial state is not on the surface: max|h| = "
                f"{float(np.max(np.abs(P.h))):.3g} > residual_limit = {self._res_lim:.3g}. "
                "Use ConstraintManifold.project(q0, t0, v0) to get a consistent initial "
                "state, or omit q0 and v0 to start from the motion reference projected "
                "onto the surface."
            )
        ctrl = self._ctrl
        ctrl.reset()
        m_dep = self._m if ctrl.manifold is None else ctrl.robot.nv - ctrl.l
        buf = LogBuffer(logged_rows(n, every), r.nq, r.nv, self._k, ctrl.l, self._m, m_dep)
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
        log = buf.to_log(r.workspace, tuple(r.joint_names))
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
        tau: FloatArray,
        out: ControlOutput,
        wrench: FloatArray,
        measured: FloatArray,
        lam: FloatArray,
        P: _PlantTerms,
    ) -> None:
        ms = out.manifold
        i = buf.row
        buf.row = i + 1
        buf.t[i] = t
        buf.q[i] = q
        buf.v[i] = v
        buf.tau[i] = tau
        buf.wrench[i] = wrench
        buf.wrench_measured[i] = measured
        buf.wrench_desired[i] = out.wrench_desired
        buf.e[i] = out.e
        buf.e_dot[i] = out.e_dot
        buf.integral[i] = out.integral
        buf.lam[i] = lam
        buf.h[i] = P.h
        buf.hdot[i] = P.hdot
        buf.motion_leak[i] = 0.0 if ms is None else float(np.linalg.norm(ms.J.T @ wrench))
        buf.position[i] = P.position
        if ms is not None:
            buf.dependent[i] = ms.partition.dependent
        buf.saturated[i] = np.abs(tau) >= self._effort

    def _rhs(self, t: float, q: FloatArray, v: FloatArray, Z: FloatArray, W: FloatArray) -> _Stage:
        out = self._ctrl.evaluate(t, q, v, Z, W)
        P = self._plant_terms(q, v, t, out)
        qdd, lam, wrench = self._solve(P, out.tau_free, out.wrench_gain)
        tau = out.torque(wrench)
        if self._clip and np.any(np.abs(tau) > self._effort):
            # the actuators saturate: the plant gets the clipped torque (logged as saturated)
            tau = np.clip(tau, -self._effort, self._effort)
            qdd, lam, wrench = self._solve(P, tau, None)
        return _Stage(qdd, out.integral_rate, out.force_error(wrench), out, wrench, lam, tau, P)

    def _run_continuous(
        self, q: FloatArray, v: FloatArray, t: float, n: int, buf: LogBuffer, bar: Any, every: int
    ) -> None:
        model, dt = self._plant_model, self._dt
        Z = np.zeros(self._plant.nv)
        W = np.zeros(self._k)
        h2 = 0.5 * dt
        for i in range(n + 1):
            s1 = self._rhs(t, q, v, Z, W)
            self._contact_guard(s1.plant, s1.lam)
            if i % every == 0 or i == n:
                self._record(buf, t, q, v, s1.tau, s1.out, s1.wrench, s1.wrench, s1.lam, s1.plant)
            if i == n:
                break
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
            t = t + dt
            if bar is not None:
                bar.update(1)

    def _plant_accel(self, t: float, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        return self._solve(self._plant_terms(q, v, t), tau, None).qdd

    def _run_sampled(
        self, q: FloatArray, v: FloatArray, t: float, n: int, buf: LogBuffer, bar: Any, every: int
    ) -> None:
        model = self._plant_model
        ctrl = self._ctrl
        h = self._Tc / self._sub
        # initial measurement: the consistent wrench of the continuous law at t0
        out0 = ctrl.evaluate(t, q, v)
        measured = self._solve(self._plant_terms(q, v, t), out0.tau_free, out0.wrench_gain).wrench
        for i in range(n + 1):
            tau_cmd = ctrl.compute(t, q, v, measured)
            tau = np.clip(tau_cmd, -self._effort, self._effort) if self._clip else tau_cmd
            out = ctrl.last_output  # what compute() evaluated (same state, same integrals)
            P = self._plant_terms(q, v, t, out)
            _, lam, wrench = self._solve(P, tau, None)
            self._contact_guard(P, lam)
            if i % every == 0 or i == n:
                self._record(buf, t, q, v, tau, out, wrench, measured, lam, P)
            if i == n:
                break
            for _ in range(self._sub):
                a1 = self._plant_accel(t, q, v, tau)
                q2 = pin.integrate(model, q, 0.5 * h * v)
                v2 = v + 0.5 * h * a1
                a2 = self._plant_accel(t + 0.5 * h, q2, v2, tau)
                q3 = pin.integrate(model, q, 0.5 * h * v2)
                v3 = v + 0.5 * h * a2
                a3 = self._plant_accel(t + 0.5 * h, q3, v3, tau)
                q4 = pin.integrate(model, q, h * v3)
                v4 = v + h * a3
                a4 = self._plant_accel(t + h, q4, v4, tau)
                q = pin.integrate(model, q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
                v = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
                t = t + h
            measured = self._solve(self._plant_terms(q, v, t), tau, None).wrench
            if bar is not None:
                bar.update(1)
