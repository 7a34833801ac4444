"""The Python law of eqn 4.24 on a constraint manifold: the reference implementation.

:class:`PythonLaw` is the step of :class:`~motionforce.MotionForceController` with
``compiled=False`` (and every step the compiled kernel declines); for a one-equation
constraint, ``compute()`` runs its float form :class:`~motionforce._row_law.RowLaw` (the
same law, held to this one in ``tests/test_row_law.py``), and ``evaluate()``, torque
limits, a friction model and the velocity governor run this one. Its structural facts (the
gains, the force reference's kind, the friction compensation, the partition's index arrays
and the gains scattered to them) are fixed at construction or when the partition changes;
a step does the arithmetic only. With the joint-space vectors

    U = [u; 0],  u = q1D_dd + K_P e + K_D e_d + K_I int e      (eqn 4.17, q1 entries)

the commanded acceleration is ``qdd = J_g u + accel_drift = U + [0; -A2^-1 (A U + gamma)]``
(eqns 3.5, 3.7''; ``A U = A1 u``), and the integral rate ``J_g e`` likewise
(:meth:`PythonLaw.step`). With the measured wrench ``omega_c`` (the controller's
``compute``) the torque ``tau_free + wrench_gain omega_c`` is formed directly, with one
``J_E'`` product and without the (nv, k) gain (:meth:`PythonLaw.torque`); the
:class:`~motionforce.control_output.ControlOutput` is built from the step's
:class:`LawStep` only when it is read (:meth:`PythonLaw.record`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ._validation import FloatArray, as_vector
from .control_output import ControlOutput
from .errors import InvalidReferenceError
from .friction import FrictionStep, MeasuredCompensation
from .manifold import ConstraintManifold, ManifoldState
from .partition import Partition
from .references import ForceReference
from .robot import RobotState

__all__ = ["LawBase", "LawOptions", "LawStep", "PythonLaw"]


class LawStep:
    """What one step of :class:`PythonLaw` computed (a plain record; read-only).

    Attributes:
        t: time, s. D, H, J_E: the robot state's terms of the step.
        ms: the manifold terms. err, err_dot: ``q_D (-) q`` and ``qd_D - qd`` (nv,).
        Z: the joint-space integral state used (nv,).
        qdd: ``J_g u + accel_drift`` (nv,); its ``q1`` entries are ``u``.
        rate: ``J_g e`` (nv,). w_raw, w_des: ``omega_cD`` and ``Pi_f omega_cD`` (k,).
        f0: the force loop's wrench for a zero measurement (k; before the outer ``Pi_f``
            with a vector ``K_F``). fs: the friction compensation's factors, or None.
        proj: ``x -> Pi_f x`` (k,) -> (k,) of the step.
    """

    __slots__ = (
        "D", "H", "J_E", "Z", "err", "err_dot", "f0", "fs", "ms", "proj", "qdd", "rate", "t",
        "w_des", "w_raw",
    )  # fmt: skip

    def __init__(
        self,
        t: float,
        D: FloatArray,
        H: FloatArray,
        J_E: FloatArray,
        ms: ManifoldState,
        err: FloatArray,
        err_dot: FloatArray,
        Z: FloatArray,
        qdd: FloatArray,
        rate: FloatArray,
        w_raw: FloatArray,
        w_des: FloatArray,
        f0: FloatArray,
        fs: FrictionStep | None,
        proj: Callable[[FloatArray], FloatArray],
    ) -> None:
        self.t = t
        self.D, self.H, self.J_E = D, H, J_E
        self.ms = ms
        self.err, self.err_dot, self.Z = err, err_dot, Z
        self.qdd, self.rate = qdd, rate
        self.w_raw, self.w_des, self.f0 = w_raw, w_des, f0
        self.fs = fs
        self.proj = proj

    @property
    def partition(self) -> Partition:
        """The step's partition (``ms.partition``)."""
        return self.ms.partition


class LawOptions:
    """The structural facts of a controller's law, fixed at its construction (a plain
    record, read-only; shared by :class:`PythonLaw` and the ``m = 1`` float form
    :class:`~motionforce._row_law.RowLaw`).

    Attributes:
        trusted_force: the force reference validates its own outputs.
        gains: kp, kd, ki (size 1 or l). kf (k,), kfi (k,), kf_scalar (the scalar ``K_F``
            or None), kfi_limit: the force loop's gains and the anti-windup clamp.
        measured: the measured friction compensation, or None.
        surface_terms: keep the moving-surface terms of the drift (eqn 16').
        in_range: the reference's wrench lies in the force subspace by construction (no
            projection).
        warn: called with ``(w_raw, w_des, t)`` while a projected wrench may warn (returns
            True once it has warned).
    """

    __slots__ = (
        "gains", "in_range", "kf", "kf_scalar", "kfi", "kfi_limit", "measured", "surface_terms",
        "trusted_force", "warn",
    )  # fmt: skip

    def __init__(
        self,
        *,
        trusted_force: bool,
        gains: tuple[FloatArray, FloatArray, FloatArray],
        kf: FloatArray,
        kfi: FloatArray,
        kf_scalar: float | None,
        kfi_limit: float,
        measured: MeasuredCompensation | None,
        surface_terms: bool,
        in_range: bool,
        warn: Callable[[FloatArray, FloatArray, float], bool],
    ) -> None:
        self.trusted_force, self.gains = trusted_force, gains
        self.kf, self.kfi, self.kf_scalar, self.kfi_limit = kf, kfi, kf_scalar, kfi_limit
        self.measured, self.surface_terms = measured, surface_terms
        self.in_range, self.warn = in_range, warn


class LawBase:
    """What :class:`PythonLaw` and :class:`~motionforce._row_law.RowLaw` share: the
    options read into attributes and the gains scattered to a partition.

    Args:
        manifold: the controller's manifold; model: its ``pinocchio.Model``.
        force: the force reference; options: the :class:`LawOptions`.
    """

    def __init__(
        self,
        manifold: ConstraintManifold,
        model: pin.Model,
        force: ForceReference,
        options: LawOptions,
    ) -> None:
        o = options
        self._man = manifold
        self._model = model
        self._force = force
        self._trusted_force = o.trusted_force
        self._k = o.kf.size
        self._m = manifold.m
        self._nv = model.nv
        self._gains = o.gains
        self._has_ki = bool(np.any(o.gains[2]))
        self._kf, self._kfi, self._kf_scalar = o.kf, o.kfi, o.kf_scalar
        self._has_kfi = bool(np.any(o.kfi))
        self._kfi_limit = o.kfi_limit
        self._clamp = self._has_kfi and bool(np.isfinite(o.kfi_limit))
        self._measured = o.measured
        self._surface_terms = o.surface_terms
        self._in_range = o.in_range
        self._warn = o.warn
        self._warned = o.in_range
        self._part: Partition | None = None
        self._mask = self._K = np.zeros(0)
        self._dep = np.zeros(0, dtype=np.intp)
        self._d0 = 0

    def _wrench(self, st: RobotState, t: float, G_w: FloatArray) -> FloatArray:
        """The force reference's ``omega_cD`` (k,) at the state's placement, checked unless
        the reference checks its own outputs."""
        w_raw = self._force.wrench(st.placement, t, G_w)
        if not self._trusted_force:
            w_raw = as_vector(
                w_raw,
                self._k,
                f"the force reference's wrench at t = {t}",
                error=InvalidReferenceError,
                hint=f"Fix {type(self._force).__name__}.wrench (one value per workspace "
                "coordinate, [force; torque]).",
            )
        return w_raw

    def _set_partition(self, part: Partition) -> None:
        """The gains scattered to the ``q1`` entries of ``part`` (zero at ``q2``), stacked
        as ``K`` (nv, 3 nv or 4 nv) so that ``K [qdd_D; e; e_d(; z)]`` is ``U``."""
        lay = self._man.layout(part)
        scattered = []
        for gain in (np.ones(1), *self._gains):
            x = np.zeros(self._nv)
            x[lay.ind] = gain
            x.flags.writeable = False
            scattered.append(x)
        self._mask = scattered[0]
        K = np.hstack([np.diag(x) for x in scattered[: 4 if self._has_ki else 3]])
        K.flags.writeable = False
        self._K = K
        self._dep, self._d0 = lay.dep, int(lay.dep[0])
        self._part = part


class PythonLaw(LawBase):
    """The constrained law of one controller (see the module docstring; the arguments are
    those of :class:`LawBase`)."""

    def step(
        self,
        st: RobotState,
        ref: Any,
        t: float,
        Z: FloatArray,
        W: FloatArray,
    ) -> LawStep:
        """One step at the updated state ``st``, the reference sample ``ref`` and the
        integral states ``Z`` (nv,), ``W`` (k,): everything but the measured wrench's terms
        (:meth:`torque`). The manifold's partition and the friction compensation's filter
        are not changed (the controller commits them once the step has succeeded)."""
        q, v = st.q, st.v
        err = pin.difference(self._model, q, ref.q)  # q_D (-) q, tangent (nv,)
        err_dot = ref.v - v
        man = self._man
        ms = man.evaluate(st, t, commit=False)
        gamma = ms.gamma if self._surface_terms else man.frozen_gamma(st, ms, t)
        if ms.partition is not self._part:
            self._set_partition(ms.partition)
        # U = qdd_D + K_P e + K_D e_d (+ K_I z) on q1, zero on q2: one product
        stacked = (ref.a, err, err_dot, Z) if self._has_ki else (ref.a, err, err_dot)
        U = self._K.dot(np.concatenate(stacked))
        E = self._mask * err
        A = ms.A
        if self._m == 1:  # scalar A2: no small matrix products
            d0, a0 = self._d0, A[0]
            inv = -1.0 / float(a0[d0])
            U[d0] = inv * (float(a0.dot(U)) + float(gamma[0]))
            E[d0] = inv * float(a0.dot(E))
        else:
            inv2 = ms.A2inv
            U[self._dep] = -inv2.dot(A.dot(U) + gamma)
            E[self._dep] = -inv2.dot(A.dot(E))
        G_w = ms.G_w
        w_raw = self._wrench(st, t, G_w)
        proj: Callable[[FloatArray], FloatArray]
        if self._m == 1:  # Pi_f x = g (g'x) / (g'g)
            g = G_w[0]
            c = 1.0 / float(g.dot(g))

            def proj(x: FloatArray) -> FloatArray:
                return g * (float(g.dot(x)) * c)

        else:
            Pi_f = ms.Pi_f

            def proj(x: FloatArray) -> FloatArray:
                out: FloatArray = Pi_f.dot(x)
                return out

        if self._in_range:
            w_des = w_raw
        else:
            w_des = proj(w_raw)
            if not self._warned:
                self._warned = self._warn(w_raw, w_des, t)
        kf = self._kf_scalar
        if kf is not None:
            # scalar K_F: Pi_f {(1 + K_F) w_des} = (1 + K_F) w_des, Pi_f K_F Pi_f = K_F Pi_f
            f0 = (1.0 + kf) * w_des
            if self._has_kfi:
                f0 = f0 + proj(self._integral_term(proj(W)))
        else:
            f0 = (1.0 + self._kf) * w_des
            if self._has_kfi:
                f0 = f0 + self._integral_term(proj(W))
        comp = self._measured
        fs = None if comp is None else comp.step(st, A, t)
        return LawStep(
            t, st.D, st.H, st.J_E, ms, err, err_dot, Z, U, E, w_raw, w_des, f0, fs, proj
        )  # fmt: skip

    def torque(self, s: LawStep, w: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(tau, force_error)`` of the step ``s`` for the measured wrench ``w = omega_c``
        (k,): ``tau = tau_free + wrench_gain omega_c`` (nv,), N m or N, with one ``J_E'``
        product and no (nv, k) matrix, and ``force_error = Pi_f (omega_cD - omega_c)`` (k,).
        With a filtered friction compensation, the step's ``lambda`` is stored in ``s.fs``
        (for its commit)."""
        proj, kf, fs, A = s.proj, self._kf_scalar, s.fs, s.ms.A
        Pfw = proj(w)
        force_error = s.w_des - Pfw
        y = s.f0 - kf * Pfw if kf is not None else proj(s.f0 - self._kf * Pfw)
        tau: FloatArray = s.D.dot(s.qdd)
        tau += s.H
        comp = self._measured
        if fs is not None and comp is not None:  # J_E' omega_f - A' (1 - alpha) (lambda - y)
            Sw = comp.motion_wrench(w, Pfw, proj, fs.Rr)
            y += Sw
            if fs.AbT is not None:
                lam = fs.lam = fs.constraint_force(Sw)
                if fs.alpha < 1.0 and fs.y is not None:  # (alpha < 1 only once y is set)
                    if self._m == 1:
                        tau += A[0] * ((1.0 - fs.alpha) * (float(fs.y[0]) - float(lam[0])))
                    else:
                        tau += A.T.dot((1.0 - fs.alpha) * (fs.y - lam))
        tau += s.J_E.T.dot(y)
        return tau, force_error

    def run(
        self, st: RobotState, ref: Any, t: float, Z: FloatArray, W: FloatArray, w: FloatArray
    ) -> tuple[FloatArray, FloatArray, LawStep]:
        """:meth:`step` then :meth:`torque`: ``(tau, force_error, step)``."""
        s = self.step(st, ref, t, Z, W)
        tau, force_error = self.torque(s, w)
        return tau, force_error, s

    def commit(self, t: float, s: LawStep, w: FloatArray) -> None:
        """Advance the friction filter after the successful step ``s`` with the measured
        wrench ``w`` (k,)."""
        if self._measured is not None and s.fs is not None:
            self._measured.commit(t, s.fs, w, s.ms)

    def _integral_term(self, W: FloatArray) -> FloatArray:
        """``K_FI W`` clipped to ``[-kfi_limit, kfi_limit]`` (the anti-windup clamp)."""
        x = self._kfi * W
        if self._clamp:
            np.clip(x, -self._kfi_limit, self._kfi_limit, out=x)
        return x

    def wrench_gain(self, J_E: FloatArray, ms: ManifoldState) -> FloatArray:
        """``d tau / d omega_c`` of the force loop (nv, k); the friction terms are added after."""
        Pi_f = ms.Pi_f
        kf = self._kf_scalar
        if kf is not None:
            return (-kf) * J_E.T.dot(Pi_f)
        gain: FloatArray = -(J_E.T.dot(Pi_f * self._kf).dot(Pi_f))
        return gain

    def record(self, s: LawStep, limits: FloatArray | None) -> ControlOutput:
        """The :class:`ControlOutput` of the step ``s`` (``wrench_gain`` built on first
        read; ``limits``: the controller's torque limits, for ``tau_motion``)."""
        ms, J_E = s.ms, s.J_E
        ind = self._man.layout(ms.partition).ind
        f0 = s.f0 if self._kf_scalar is not None else ms.Pi_f.dot(s.f0)
        tau_free = s.D.dot(s.qdd) + s.H + J_E.T.dot(f0)
        fs, comp = s.fs, self._measured
        if fs is not None and comp is not None:
            tau_c = comp.tau_term(fs, ms.A)
            if tau_c is not None:
                tau_free = tau_free + tau_c

        def gain() -> FloatArray:  # d tau / d omega_c (nv, k), built on first read
            G = self.wrench_gain(J_E, ms)
            if fs is not None and comp is not None:
                G = G + comp.gain_term(fs, J_E, ms.A, ms.Pi_m)
            return G

        u = s.qdd[ind]
        return ControlOutput(
            s.t, tau_free, gain, s.err[ind], s.err_dot[ind], s.Z[ind], s.rate, u, s.qdd,
            s.w_des, s.w_raw, ms, None if limits is None else s.D.dot(ms.J_g.dot(u)), limits,
        )  # fmt: skip
