"""The Python law of eqn 4.24 for a one-equation constraint (``m = 1``), its scalars in
Python floats.

:class:`RowLaw` is the lean step of :class:`~motionforce.MotionForceController` with
``compiled=False`` (and every step the compiled kernel declines) when the constraint has
one equation (a plane, a sphere, a cylinder, a circle, a moving one, any one-row user
surface): the same law as :class:`~motionforce._python_law.PythonLaw`, term for term, with
fewer calls. On the control loop's small arrays a numpy call costs about 1 us and a float
operation about 40 ns; with ``m = 1`` the law's matrices are vectors and its small
matrices scalars, so:

* the manifold gives ``A = dh/dq`` (nv,), ``gamma``, the dependent index ``d`` and the
  conditioning as floats (:meth:`~motionforce.manifold.ConstraintManifold.evaluate_row`;
  the built-in plane, sphere and cylinder give their terms as floats, ``row_terms``);
* the motion law: ``U = [u; 0]`` on the ``q1`` entries (eqn 4.17), one product of the gains
  stacked per partition, then ``U_d = -(A . U + gamma) / A_d`` (eqns 3.5, 3.7''), and the
  integral rate ``E`` likewise;
* the force subspace is the span of the workspace gradient ``g`` (k,):
  ``Pi_f x = g (g . x) / (g . g)`` (eqn 3.9), so the desired wrench, the force loop's
  wrench and the force integral's term are multiples of ``g``, formed as their
  coefficients; only the friction compensation's wrench ``omega_f`` is a general vector
  (6 floats on the spatial workspace,
  :meth:`~motionforce.friction.MeasuredCompensation.six_motion_wrench`), and its
  constraint force ``lambda = (J_E D^-1 A') . omega_f / (A D^-1 A')`` a float.

``tests/test_row_law.py`` holds it to :class:`~motionforce._python_law.PythonLaw` on
random states for every option; the controller's ``last_output`` is built by the array
law's :meth:`~motionforce._python_law.PythonLaw.record` from this step's terms.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ._python_law import LawBase, LawOptions, LawStep, PythonLaw
from ._validation import FloatArray
from .control_output import ControlOutput
from .friction import FrictionStep
from .manifold import ConstraintManifold, ManifoldRow, ManifoldState
from .references import ConstraintForce, ForceReference
from .robot import RobotState

__all__ = ["RowLaw", "RowStep", "projector"]


def projector(g: FloatArray, cg: float) -> Callable[[FloatArray], FloatArray]:
    """``x -> Pi_f x = g (g . x) cg`` (k,) -> (k,), the force-subspace projector of one
    equation with the workspace gradient ``g`` (k,) and ``cg = 1 / (g . g)`` (eqn 3.9)."""

    def proj(x: FloatArray) -> FloatArray:
        out: FloatArray = g * (float(g.dot(x)) * cg)
        return out

    return proj


class RowStep:
    """What one step of :class:`RowLaw` computed (a plain record; read-only).

    With ``m = 1`` every wrench of the force loop but the friction compensation's is a
    multiple of the workspace gradient ``g``: the step keeps their coefficients.

    Attributes:
        t: time, s. D, H: the robot state's terms of the step. row: the manifold's
            :class:`~motionforce.partition.ManifoldRow` (with the workspace gradient
            ``g = row.G_w`` and ``J_E``). partition: its partition.
        err, err_dot: ``q_D (-) q`` and ``qd_D - qd`` (nv,). Z: the joint-space integral
            state used (nv,). U: ``J_g u + accel_drift`` (nv,). rate: ``J_g e`` (nv,).
        cg: ``1 / (g . g)``.
        w_raw: ``omega_cD`` (k,). c_des: ``Pi_f omega_cD = c_des g``. f0: the force loop's
            wrench for a zero measurement (k,), ``c0 g`` with a scalar ``K_F``. For a
            ``ConstraintForce`` (``w_raw = c_des g``) and a scalar ``K_F`` these two are
            formed when they are read.
        Rr: the contact point in world axes (3,) or None; alpha, y_prev, AbT, jb: the
            filtered friction compensation's factors (``AbT`` None: not filtered); lam:
            its ``lambda`` (None: not filtered).
    """

    __slots__ = (
        "AbT", "D", "H", "Rr", "U", "Z", "_f0", "_w_raw", "alpha", "c0", "c_des", "cg", "err",
        "err_dot", "jb", "lam", "partition", "rate", "row", "t", "y_prev",
    )  # fmt: skip

    def __init__(
        self,
        t: float,
        st: RobotState,
        row: ManifoldRow,
        err: FloatArray,
        err_dot: FloatArray,
        Z: FloatArray,
        U: FloatArray,
        rate: FloatArray,
        w_raw: FloatArray | None,
        c_des: float,
        f0: FloatArray | None,
        c0: float,
        cg: float,
        Rr: FloatArray | None,
        alpha: float,
        y_prev: float | None,
        AbT: float | None,
        jb: FloatArray | None,
        lam: float | None,
    ) -> None:
        self.t = t
        self.D, self.H = st.D, st.H
        self.row, self.partition, self.cg = row, row.partition, cg
        self.err, self.err_dot, self.Z, self.U, self.rate = err, err_dot, Z, U, rate
        self._w_raw, self.c_des, self._f0, self.c0 = w_raw, c_des, f0, c0
        self.Rr, self.alpha, self.y_prev, self.AbT, self.jb, self.lam = (
            Rr, alpha, y_prev, AbT, jb, lam
        )  # fmt: skip

    @property
    def ms(self) -> ManifoldState:
        """The step's manifold terms as a :class:`~motionforce.partition.ManifoldState`."""
        return self.row.manifold_state()

    @property
    def w_raw(self) -> FloatArray:
        """``omega_cD`` (k,)."""
        if self._w_raw is None:
            out: FloatArray = self.row.G_w * self.c_des
            return out
        return self._w_raw

    @property
    def f0(self) -> FloatArray:
        """The force loop's wrench for a zero measurement (k,)."""
        if self._f0 is None:
            out: FloatArray = self.row.G_w * self.c0
            return out
        return self._f0

    @property
    def w_des(self) -> FloatArray:
        """``omega_cD`` projected on the force subspace, ``Pi_f omega_cD`` (k,)."""
        out: FloatArray = self.row.G_w * self.c_des
        return out


class RowLaw(LawBase):
    """The ``m = 1`` law of one controller (see the module docstring).

    Args:
        law: the controller's :class:`~motionforce._python_law.PythonLaw`, whose
            :meth:`~motionforce._python_law.PythonLaw.record` builds the step's
            :class:`~motionforce.control_output.ControlOutput`.
        manifold, model, force, options: as for :class:`~motionforce._python_law.LawBase`.

    Raises:
        ValueError: the manifold's constraint does not have one equation.
    """

    def __init__(
        self,
        law: PythonLaw,
        manifold: ConstraintManifold,
        model: pin.Model,
        force: ForceReference,
        options: LawOptions,
    ) -> None:
        if manifold.m != 1:
            raise ValueError(
                f"RowLaw is the law of a one-equation constraint, not m = {manifold.m}"
            )
        super().__init__(manifold, model, force, options)
        self._law = law
        # a ConstraintForce of one magnitude: w_raw = -(f s(t)) g / |g|, formed here
        # (one magnitude: the controller rejects more for m = 1 at construction)
        self._cf = force if type(force) is ConstraintForce else None
        self._cf_f = 0.0 if self._cf is None else float(self._cf.magnitudes[0])
        self._filtered = self._measured is not None and self._measured.filtered

    def run(
        self, st: RobotState, ref: Any, t: float, Z: FloatArray, W: FloatArray, w: FloatArray
    ) -> tuple[FloatArray, FloatArray, RowStep]:
        """One step at the updated state ``st``, the reference sample ``ref``, the integral
        states ``Z`` (nv,), ``W`` (k,) and the measured wrench ``w = omega_c`` (k,):
        ``(tau, force_error, step)`` with ``tau`` (nv,), N m or N, and ``force_error =
        Pi_f (omega_cD - omega_c)`` (k,). The manifold's partition and the friction
        filter are not changed (the controller commits them once the step has succeeded:
        :meth:`commit`)."""
        err = pin.difference(self._model, st.q, ref.q)  # q_D (-) q, tangent (nv,)
        err_dot = ref.v - st.v
        man = self._man
        row = man.evaluate_row(st, t)
        gamma = (
            row.gamma
            if self._surface_terms
            else float(man.frozen_gamma(st, row.manifold_state(), t)[0])
        )
        if row.partition is not self._part:
            self._set_partition(row.partition)
        # U = qdd_D + K_P e + K_D e_d (+ K_I z) on q1, zero on q2: one product
        stacked = (ref.a, err, err_dot, Z) if self._has_ki else (ref.a, err, err_dot)
        U = self._K.dot(np.concatenate(stacked))
        E = self._mask * err
        A, d0 = row.A, row.dep
        inv = -1.0 / float(A[d0])
        U[d0] = inv * (float(A.dot(U)) + gamma)
        E[d0] = inv * float(A.dot(E))
        g = row.G_w
        gg = row.gg if g.size == 6 else float(g.dot(g))
        cg = 1.0 / gg
        if self._cf is not None:  # w_raw = c g: in the force subspace
            c_des = -(self._cf_f * self._cf.scale(t)) / math.sqrt(gg)
            w_raw: FloatArray | None = None  # c_des g, formed if it is read
        else:
            w_raw = self._wrench(st, t, g[None, :])
            c_des = float(g.dot(w_raw)) * cg
            if not self._warned:
                self._warned = self._warn(w_raw, g * c_des, t)
        sw = float(g.dot(w)) * cg  # Pi_f omega_c = sw g
        kf = self._kf_scalar
        tau: FloatArray = st.D.dot(U)
        tau += st.H
        Rr = jb = lam = y_prev = AbT = None
        alpha = 1.0
        comp = self._measured
        if kf is not None:
            # scalar K_F: Pi_f {(1 + K_F) w_des} = (1 + K_F) w_des, Pi_f K_F Pi_f = K_F Pi_f
            c0 = (1.0 + kf) * c_des
            if self._has_kfi:
                c0 += float(g.dot(self._integral_term(W, g, cg))) * cg
            f0 = None  # c0 g, formed if it is read
            coef = c0 - kf * sw  # the force loop's wrench: coef g
        else:
            f0 = (1.0 + self._kf) * (g * c_des)
            if self._has_kfi:
                f0 += self._integral_term(W, g, cg)
            z = f0 - self._kf * (g * sw)
            c0, coef = 0.0, float(g.dot(z)) * cg
        if comp is None:
            y = g * coef
        else:  # + J_E' omega_f - A' (1 - alpha) (lambda - y)
            Rr = comp.arm(st)
            six = comp.six
            if six:  # g and omega_f in floats
                gl = g.tolist()
                g0, g1, g2, g3, g4, g5 = gl
                s0, s1, s2, s3, s4, s5 = comp.six_motion_wrench(w.tolist(), gl, sw, cg, Rr)
            else:
                Sw = comp.motion_wrench(w, g * sw, projector(g, cg), Rr)
            if self._filtered:
                b = st.mass_solve(A)  # D^-1 A'
                AbT = float(A.dot(b))
                jb = row.J_E.dot(b)
                alpha, y_prev = comp.row_filter(t)
                if six:
                    j0, j1, j2, j3, j4, j5 = jb.tolist()
                    lam = (j0 * s0 + j1 * s1 + j2 * s2 + j3 * s3 + j4 * s4 + j5 * s5) / AbT
                else:
                    lam = float(jb.dot(Sw)) / AbT
                if alpha < 1.0 and y_prev is not None:
                    if six:  # A = G J6 = g J_E: the term joins the coefficient of g
                        coef += (1.0 - alpha) * (y_prev - lam)
                    else:
                        tau += A * ((1.0 - alpha) * (y_prev - lam))
            if six:
                y = np.array((
                    g0 * coef + s0, g1 * coef + s1, g2 * coef + s2,
                    g3 * coef + s3, g4 * coef + s4, g5 * coef + s5,
                ))  # fmt: skip
            else:
                y = g * coef
                y += Sw
        tau += row.J_E.T.dot(y)
        step = RowStep(
            t, st, row, err, err_dot, Z, U, E, w_raw, c_des, f0, c0, cg, Rr, alpha, y_prev,
            AbT, jb, lam,
        )  # fmt: skip
        return tau, g * (c_des - sw), step

    def _integral_term(self, W: FloatArray, g: FloatArray, cg: float) -> FloatArray:
        """``K_FI Pi_f W`` clipped to ``[-kfi_limit, kfi_limit]`` (the anti-windup clamp)."""
        x: FloatArray = self._kfi * (g * (float(g.dot(W)) * cg))
        if self._clamp:
            np.clip(x, -self._kfi_limit, self._kfi_limit, out=x)
        return x

    def commit(self, t: float, s: RowStep, w: FloatArray) -> None:
        """Advance the friction filter after the successful step ``s`` (``w``: its measured
        wrench, unused: ``s.lam`` is the step's ``lambda``)."""
        comp = self._measured
        if comp is not None and s.AbT is not None and s.lam is not None:
            comp.row_commit(t, s.alpha, s.lam)

    def record(self, s: RowStep, limits: FloatArray | None) -> ControlOutput:
        """The :class:`ControlOutput` of the step ``s``: its terms recorded by the array
        law's :meth:`~motionforce._python_law.PythonLaw.record`."""
        ms = s.ms
        fs = None
        if self._measured is not None:
            if s.AbT is None:
                fs = FrictionStep(1.0, None, s.Rr, None, None)
            else:
                y_prev = None if s.y_prev is None else np.array([s.y_prev])
                fs = FrictionStep(s.alpha, y_prev, s.Rr, np.array([[s.AbT]]), s.jb[None, :])  # type: ignore[index]
                fs.lam = None if s.lam is None else np.array([s.lam])
        step = LawStep(
            s.t, s.D, s.H, s.row.J_E, ms, s.err, s.err_dot, s.Z, s.U, s.rate, s.w_raw,
            s.w_des, s.f0, fs, projector(s.row.G_w, s.cg),
        )  # fmt: skip
        return self._law.record(step, limits)
