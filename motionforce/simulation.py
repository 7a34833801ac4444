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
error) for robustness studies.
"""

from __future__ import annotations

import csv
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from ._validation import FloatArray, as_scalar, as_vector
from .constraints.base import Constraint
from .controller import MotionForceController
from .conventions import AXES
from .errors import ContactLostError, ContactWarning, SaturationWarning, SimulationError
from .robot import Robot

__all__ = ["SimulationLog", "Simulator"]


@dataclass
class SimulationLog:
    """Arrays of one simulation, one row per logged instant.

    Attributes:
        t: (N,) s.
        q: (N, nq); v: (N, nv); tau: (N, nv) applied torque.
        wrench: (N, k) contact wrench ``omega_c`` (ON the surface) with the applied torque.
        wrench_measured: (N, k) what the controller was given (sampled mode: at the sample
            instant, before the new torque; continuous mode: equal to ``wrench``).
        wrench_desired: (N, k) ``Pi_f omega_cD`` at the actual pose.
        e, e_dot, integral: (N, l) motion error, its rate, ``int e`` (eqn 4.18).
        lam: (N, m) constraint multipliers (``omega_c = G' lambda``).
        h: (N, m) constraint residual; hdot: (N, m) its rate.
        motion_leak: (N,) ``|J' omega_c|`` (zero for a stiff contact, eqn 3.7).
        position: (N, 3) end-effector origin, m.
        dependent: (N, m) velocity indices of ``q2`` (changes when re-partitioned).
        saturated: (N, nv) True where ``|tau|`` exceeded the plant's effort limit.
        workspace: workspace axis names; joint_names: the plant's joints.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    tau: FloatArray
    wrench: FloatArray
    wrench_measured: FloatArray
    wrench_desired: FloatArray
    e: FloatArray
    e_dot: FloatArray
    integral: FloatArray
    lam: FloatArray
    h: FloatArray
    hdot: FloatArray
    motion_leak: FloatArray
    position: FloatArray
    dependent: FloatArray
    saturated: FloatArray
    workspace: tuple[str, ...] = field(default=AXES)
    joint_names: tuple[str, ...] = ()

    @property
    def saturation_count(self) -> int:
        """Number of logged instants where at least one joint torque hit its limit."""
        return int(np.count_nonzero(np.any(self.saturated, axis=1)))

    @property
    def force_error(self) -> FloatArray:
        """``wrench_desired - wrench`` (N, k)."""
        return self.wrench_desired - self.wrench

    def columns(self) -> dict[str, FloatArray]:
        """Named 1-D columns, in CSV order.

        Leading columns: ``t, q1..qn, dq1..dqn, tau1..taun``, the measured wrench
        ``f<axis>`` (``fx, fy, fz`` for forces, ``mx, my, mz`` for moments), the desired
        wrench ``fd<axis>`` / ``md<axis>``, then ``e, de, int_e`` (numbered ``e1, ...`` when
        ``l > 1``), then ``h``, ``lambda`` and ``motion_leak``.
        """
        cols: dict[str, FloatArray] = {"t": self.t}
        nq, nv = self.q.shape[1], self.v.shape[1]
        for i in range(nq):
            cols[f"q{i + 1}"] = self.q[:, i]
        for i in range(nv):
            cols[f"dq{i + 1}"] = self.v[:, i]
        for i in range(nv):
            cols[f"tau{i + 1}"] = self.tau[:, i]
        names = [("f" + a) if not a.startswith("r") else ("m" + a[1]) for a in self.workspace]
        for j, n in enumerate(names):
            cols[n] = self.wrench_measured[:, j]
        for j, n in enumerate(names):
            cols[n[0] + "d" + n[1:]] = self.wrench_desired[:, j]
        l = self.e.shape[1]  # noqa: E741
        sfx = [""] if l == 1 else [str(i + 1) for i in range(l)]
        for i, s in enumerate(sfx):
            cols["e" + s] = self.e[:, i]
        for i, s in enumerate(sfx):
            cols["de" + s] = self.e_dot[:, i]
        for i, s in enumerate(sfx):
            cols["int_e" + s] = self.integral[:, i]
        m = self.h.shape[1]
        for i in range(m):
            cols["h" if m == 1 else f"h{i + 1}"] = self.h[:, i]
        for i in range(m):
            cols["lambda" if m == 1 else f"lambda{i + 1}"] = self.lam[:, i]
        cols["motion_leak"] = self.motion_leak
        return cols

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`columns` as CSV with a header row (full float precision)."""
        cols = self.columns()
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(list(cols))
            data = np.column_stack(list(cols.values()))
            for row in data:
                w.writerow([repr(float(x)) for x in row])


@dataclass
class _Rows:
    """Accumulates log rows (lists of arrays), converted once at the end."""

    data: dict[str, list[Any]] = field(default_factory=dict)

    def add(self, **kw: Any) -> None:
        for k, v in kw.items():
            self.data.setdefault(k, []).append(np.array(v, dtype=float, copy=True))

    def array(self, key: str) -> FloatArray:
        return np.array(self.data[key], dtype=float)


class Simulator:
    """Simulate a controller against the constrained plant (see the module docstring).

    Args:
        controller: the :class:`~motionforce.MotionForceController`.
        constraint: the real surface (default: the controller's constraint).
        plant: the plant's robot (default: the controller's robot). Must have the same
            joints and end-effector frame; its masses may differ.
        mode: ``"continuous"`` or ``"sampled"``.
        dt: integration step (continuous mode), s.
        control_period: controller period (sampled mode), s.
        substeps: plant RK4 steps per control period (sampled mode).
        baumgarte: rate ``a`` (1/s) of the constraint stabilisation ``hddot + 2 a hdot +
            a^2 h = 0``; 0 disables it.
        contact_check: ``"raise"`` (default), ``"warn"`` or ``"ignore"`` when a surface
            row's multiplier says the end-effector pulls on the surface (contact lost) or
            the residual ``|h|`` exceeds ``residual_limit``.
        residual_limit: largest admissible ``max |h|`` (units of ``h``).
        torque_limits: ``"clip"`` (default): the plant applies the commanded torque clipped
            to the plant URDF's effort limits; ``"ignore"``: no limit. Either way every
            instant where ``|tau|`` exceeds a limit is flagged in ``SimulationLog.saturated``
            and :attr:`SimulationLog.saturation_count` (never silently).
        pull_tolerance: largest admissible pull force on a surface row, N.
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
        if mode not in ("continuous", "sampled"):
            raise SimulationError(f"mode must be 'continuous' or 'sampled', got {mode!r}.")
        if contact_check not in ("raise", "warn", "ignore"):
            raise SimulationError(
                f"contact_check must be 'raise', 'warn' or 'ignore', got {contact_check!r}."
            )
        self._ctrl = controller
        man = controller.manifold
        self._constraint = (
            constraint if constraint is not None else (man.constraint if man else None)
        )
        self._plant = plant if plant is not None else controller.robot
        r = controller.robot
        if self._plant.nq != r.nq or self._plant.nv != r.nv or self._plant.workspace != r.workspace:
            raise SimulationError(
                f"plant {self._plant!r} and controller robot {r!r} differ in size or workspace; "
                "the plant must have the same joints and workspace."
            )
        self._reuse = self._plant is r and (man is None or self._constraint is man.constraint)
        self._pos = np.zeros(3)
        self._pstate = self._plant.create_state()
        self._plant_model = self._plant.model
        self._mode = mode
        self._dt = as_scalar(dt, "dt")
        self._Tc = as_scalar(control_period, "control_period")
        if self._dt <= 0 or self._Tc <= 0:
            raise SimulationError(f"dt and control_period must be > 0, got {dt}, {control_period}.")
        if not isinstance(substeps, int) or substeps < 1:
            raise SimulationError(f"substeps must be a positive integer, got {substeps!r}.")
        self._sub = substeps
        self._a = as_scalar(baumgarte, "baumgarte")
        self._check = contact_check
        self._res_lim = float(residual_limit)
        self._pull_tol = float(pull_tolerance)
        self._k = r.workspace_dim
        self._rows = r.workspace_rows.astype(int)
        self._m = 0 if self._constraint is None else int(self._constraint.dim)
        self._unilateral = (
            np.array(self._constraint.unilateral, dtype=bool)
            if self._constraint
            else np.zeros(0, bool)
        )
        eff = np.array(self._plant.model.effortLimit, dtype=float)
        self._effort = np.where(eff > 0, eff, np.inf)
        if torque_limits not in ("clip", "ignore"):
            raise SimulationError(
                f"torque_limits must be 'clip' or 'ignore', got {torque_limits!r}."
            )
        self._clip = torque_limits == "clip"
        if mode == "sampled":
            controller.check_sampled_stability(self._Tc)

    # ------------------------------------------------------------------ plant
    def _plant_terms(
        self, q: FloatArray, v: FloatArray, t: float, out: Any | None = None
    ) -> dict[str, Any]:
        ms = None if out is None else out.manifold
        if self._reuse and (ms is not None or not self._m):
            # plant == controller model and surface: reuse the terms the controller computed
            st = self._ctrl.state
            self._pos = st.position
            P: dict[str, Any] = {
                "D": st.D,
                "H": st.H,
                "J_E": st.J_E,
                "model": self._plant_model,
                "data": st.data,
            }
            if ms is not None:
                hdot = ms.A @ v + ms.h_t
                rhs = -ms.gamma - 2 * self._a * hdot - self._a**2 * ms.h
                P.update(A=ms.A, rhs=rhs, G_w=ms.G_w, h=ms.h, hdot=hdot)
            return P
        st = self._pstate.update(q, v)
        self._pos = st.position
        terms_out: dict[str, Any] = {
            "D": st.D,
            "H": st.H,
            "J_E": st.J_E,
            "model": self._plant_model,
            "data": st.data,
        }
        if self._m:
            c = self._constraint
            if c is None:  # pragma: no cover - _m > 0 implies a constraint
                raise SimulationError("internal: constraint rows without a constraint")
            terms = c.evaluate(st.placement, t, st.twist6)
            A = terms.G @ st.J6
            hdot = A @ v + terms.h_t
            rhs = -(terms.G @ st.drift6 + terms.drift) - 2 * self._a * hdot - self._a**2 * terms.h
            G_w = terms.G if self._k == 6 else terms.G[:, self._rows]
            terms_out.update(A=A, rhs=rhs, G_w=G_w, h=terms.h, hdot=hdot)
        return terms_out

    def _solve(
        self, P: dict[str, Any], tau_free: FloatArray, B: FloatArray | None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``qdd``, ``lambda`` and the wrench for ``tau = tau_free + B omega`` (exact loop).

        Schur complement of the KKT system with ``D^-1`` from Pinocchio's Cholesky
        factorisation of the ``D`` that ``crba`` left in the state's data:
        ``qdd = D^-1 (tau - H - A' lambda)``, ``A qdd = rhs``; with the measured wrench
        ``omega = G_w' lambda`` fed back through ``B`` the system stays linear in ``lambda``.
        """
        model, data = P["model"], P["data"]
        pin.cholesky.decompose(model, data)
        Minv = pin.cholesky.computeMinv(model, data)
        a0 = Minv @ (tau_free - P["H"])
        if not self._m:
            return a0, np.zeros(0), np.zeros(self._k)
        A, G_w = P["A"], P["G_w"]
        MA = Minv @ A.T
        C = Minv @ (B @ G_w.T) - MA if B is not None else -MA
        S = A @ C
        r = P["rhs"] - A @ a0
        if self._m == 1:
            s00 = float(S[0, 0])
            if not abs(s00) > 1e-300:
                raise SimulationError(
                    "the constrained dynamics are singular: A D^-1 A' = 0 (the constraint "
                    "gradient vanishes in joint space at this configuration)."
                )
            lam = r / s00
        else:
            try:
                lam = np.linalg.solve(S, r)
            except np.linalg.LinAlgError:
                raise SimulationError(
                    "the constrained dynamics are singular: A D^-1 A' is not invertible (the "
                    "constraint gradients are dependent at this configuration)."
                ) from None
        qdd: FloatArray = a0 + C @ lam
        return qdd, lam, np.asarray(G_w.T @ lam, dtype=float)

    def _contact_guard(self, t: float, lam: FloatArray, h: FloatArray, G_w: FloatArray) -> None:
        if self._check == "ignore" or not self._m:
            return
        msg = None
        press = -lam * np.linalg.norm(G_w, axis=1)
        pulling = self._unilateral & (press < -self._pull_tol)
        if np.any(pulling):
            i = int(np.argmax(pulling))
            msg = (
                f"contact lost at t = {t:.6g} s: constraint row {i} would need a pull of "
                f"{-press[i]:.3g} N on the surface (a real contact can only push). Raise the "
                "desired normal force, slow the motion, or ramp the force in."
            )
        elif float(np.max(np.abs(h))) > self._res_lim:
            msg = (
                f"the end-effector left the surface at t = {t:.6g} s: constraint residual "
                f"max|h| = {float(np.max(np.abs(h))):.3g} > {self._res_lim:.3g}. Reduce the "
                "step or raise the Baumgarte rate."
            )
        if msg is not None:
            if self._check == "raise":
                raise ContactLostError(msg)
            import warnings

            warnings.warn(msg, ContactWarning, stacklevel=3)

    # ------------------------------------------------------------------ run
    def run(
        self,
        q0: Any,
        v0: Any,
        t_final: float,
        *,
        t0: float = 0.0,
        progress: bool | None = None,
        log_every: int = 1,
    ) -> SimulationLog:
        """Simulate from ``(q0, v0)`` at ``t0`` to ``t_final`` (s).

        The initial state must satisfy the constraint (``ConstraintManifold.project``
        gives one). The controller's integrals are reset first.

        Args:
            progress: show a tqdm progress bar; ``None`` (default): only for long runs
                (over 5000 steps) when standard error is a terminal.
            log_every: keep one row in this many steps (control periods in sampled mode).

        Raises:
            ContactLostError: see ``contact_check``.
            SimulationError: singular constrained dynamics.
        """
        r = self._plant
        q = as_vector(q0, r.nq, "q0").copy()
        v = as_vector(v0, r.nv, "v0").copy()
        t0 = as_scalar(t0, "t0")
        t_final = as_scalar(t_final, "t_final")
        if t_final <= t0:
            raise SimulationError(f"t_final = {t_final} must be after t0 = {t0}.")
        self._ctrl.reset()
        if self._m:
            P = self._plant_terms(q, v, t0)
            if float(np.max(np.abs(P["h"]))) > self._res_lim:
                raise ContactLostError(
                    f"the initial state is not on the surface: max|h| = "
                    f"{float(np.max(np.abs(P['h']))):.3g}. Use ConstraintManifold.project(q0, t0, "
                    "v0) to get a consistent initial state."
                )
        step = self._dt if self._mode == "continuous" else self._Tc
        n = math.floor((t_final - t0) / step + 1e-9)  # never step past t_final
        rows = _Rows()
        bar = None
        if progress is None:
            progress = n > 5000 and sys.stderr.isatty()
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n, desc=f"motionforce {self._mode}", unit="step")
        try:
            if self._mode == "continuous":
                self._run_continuous(q, v, t0, n, rows, bar, log_every)
            else:
                self._run_sampled(q, v, t0, n, rows, bar, log_every)
        finally:
            if bar is not None:
                bar.close()
        log = self._make_log(rows)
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

    def _record(
        self,
        rows: _Rows,
        t: float,
        q: FloatArray,
        v: FloatArray,
        tau: FloatArray,
        out: Any,
        wrench: FloatArray,
        measured: FloatArray,
        lam: FloatArray,
        P: dict[str, Any],
    ) -> None:
        ms = out.manifold
        leak = 0.0 if ms is None else float(np.linalg.norm(ms.J.T @ wrench))
        dep = np.zeros(self._m) if ms is None else np.array(ms.partition.dependent, dtype=float)
        rows.add(
            t=t,
            q=q,
            v=v,
            tau=tau,
            wrench=wrench,
            wrench_measured=measured,
            wrench_desired=out.wrench_desired,
            e=out.e,
            e_dot=out.e_dot,
            integral=out.integral,
            lam=lam,
            h=P.get("h", np.zeros(0)),
            hdot=P.get("hdot", np.zeros(0)),
            motion_leak=leak,
            position=self._pos,
            dependent=dep,
            saturated=np.abs(tau) >= self._effort,
        )

    def _rhs(
        self, t: float, q: FloatArray, v: FloatArray, Z: FloatArray, W: FloatArray
    ) -> tuple[
        FloatArray, FloatArray, FloatArray, Any, FloatArray, FloatArray, FloatArray, dict[str, Any]
    ]:
        out = self._ctrl.evaluate(t, q, v, Z, W)
        P = self._plant_terms(q, v, t, out)
        qdd, lam, wrench = self._solve(P, out.tau_free, out.wrench_gain)
        tau = out.torque(wrench)
        if self._clip and np.any(np.abs(tau) > self._effort):
            # the actuators saturate: the plant gets the clipped torque (logged as saturated)
            tau = np.clip(tau, -self._effort, self._effort)
            qdd, lam, wrench = self._solve(P, tau, None)
        return qdd, out.integral_rate, out.force_error(wrench), out, wrench, lam, tau, P

    def _run_continuous(
        self, q: FloatArray, v: FloatArray, t: float, n: int, rows: _Rows, bar: Any, every: int
    ) -> None:
        model, dt = self._plant.model, self._dt
        Z = np.zeros(self._plant.nv)
        W = np.zeros(self._k)
        for i in range(n + 1):
            a1, z1, w1, out, wrench, lam, tau, P = self._rhs(t, q, v, Z, W)
            self._contact_guard(t, lam, P.get("h", np.zeros(0)), P.get("G_w", np.zeros((0, 1))))
            if i % every == 0 or i == n:
                self._record(rows, t, q, v, tau, out, wrench, wrench, lam, P)
            if i == n:
                break
            h2 = 0.5 * dt
            q2 = pin.integrate(model, q, h2 * v)
            v2, Z2, W2 = v + h2 * a1, Z + h2 * z1, W + h2 * w1
            a2, z2, w2 = self._rhs(t + h2, q2, v2, Z2, W2)[:3]
            q3 = pin.integrate(model, q, h2 * v2)
            v3, Z3, W3 = v + h2 * a2, Z + h2 * z2, W + h2 * w2
            a3, z3, w3 = self._rhs(t + h2, q3, v3, Z3, W3)[:3]
            q4 = pin.integrate(model, q, dt * v3)
            v4, Z4, W4 = v + dt * a3, Z + dt * z3, W + dt * w3
            a4, z4, w4 = self._rhs(t + dt, q4, v4, Z4, W4)[:3]
            q = pin.integrate(model, q, dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
            v = v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            Z = Z + dt / 6.0 * (z1 + 2 * z2 + 2 * z3 + z4)
            W = W + dt / 6.0 * (w1 + 2 * w2 + 2 * w3 + w4)
            t = t + dt
            if bar is not None:
                bar.update(1)

    def _plant_accel(self, t: float, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        P = self._plant_terms(q, v, t)
        return self._solve(P, tau, None)[0]

    def _run_sampled(
        self, q: FloatArray, v: FloatArray, t: float, n: int, rows: _Rows, bar: Any, every: int
    ) -> None:
        model = self._plant.model
        ctrl = self._ctrl
        h = self._Tc / self._sub
        # initial measurement: the consistent wrench of the continuous law at t0
        out0 = ctrl.evaluate(t, q, v)
        P = self._plant_terms(q, v, t)
        _, _, measured = self._solve(P, out0.tau_free, out0.wrench_gain)
        for i in range(n + 1):
            tau_cmd = ctrl.compute(t, q, v, measured)
            tau = np.clip(tau_cmd, -self._effort, self._effort) if self._clip else tau_cmd
            out = ctrl.last_output  # what compute() evaluated (same state, same integrals)
            P = self._plant_terms(q, v, t, out)
            _, lam, wrench = self._solve(P, tau, None)
            self._contact_guard(t, lam, P.get("h", np.zeros(0)), P.get("G_w", np.zeros((0, 1))))
            if i % every == 0 or i == n:
                self._record(rows, t, q, v, tau, out, wrench, measured, lam, P)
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
            P = self._plant_terms(q, v, t)
            measured = self._solve(P, tau, None)[2]
            if bar is not None:
                bar.update(1)

    def _make_log(self, rows: _Rows) -> SimulationLog:
        def arr(key: str, width: int) -> FloatArray:
            a = rows.array(key)
            return a.reshape(len(a), width) if width else np.zeros((len(a), 0))

        N = len(rows.data["t"])
        r = self._plant
        l = self._ctrl.l  # noqa: E741
        return SimulationLog(
            t=rows.array("t").reshape(N),
            q=arr("q", r.nq),
            v=arr("v", r.nv),
            tau=arr("tau", r.nv),
            wrench=arr("wrench", self._k),
            wrench_measured=arr("wrench_measured", self._k),
            wrench_desired=arr("wrench_desired", self._k),
            e=arr("e", l),
            e_dot=arr("e_dot", l),
            integral=arr("integral", l),
            lam=arr("lam", self._m),
            h=arr("h", self._m),
            hdot=arr("hdot", self._m),
            motion_leak=rows.array("motion_leak").reshape(N),
            position=arr("position", 3),
            dependent=arr("dependent", self._m),
            saturated=arr("saturated", r.nv).astype(bool),
            workspace=r.workspace,
            joint_names=tuple(r.joint_names),
        )
