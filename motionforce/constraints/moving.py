"""A surface carried by a rigid motion of time: ``h(chi, t) = c(M_s(t)^-1 chi, t)`` (eqn 3.1').

The inner constraint ``c`` is described in the surface frame (its "world" is the surface
frame); :class:`Moving` places it in the world with the motion ``M_s(t)`` of
:mod:`motionforce.constraints.motion`. When ``M_s(t)`` is the identity the two
descriptions coincide (e.g. at ``t = 0`` for :class:`~.motion.Oscillation` with zero
phase and for :class:`~.motion.Rotation`).

Derivation (all in the conventions of :mod:`motionforce.constraints.base`). Write
``M_s = (R_s, p_s)`` with twist ``[v_s; omega_s]`` and classical acceleration
``[a_s; alpha_s]`` (world axes, at the surface origin), the end-effector at ``(R, p)``
with twist ``[v; omega]``, and ``d = p - p_s``. The relative placement
``X = M_s^-1 chi = (R_s' R, R_s' d)`` has, in surface axes, the twist

    ``nu_r = [R_s' (v - v_s - omega_s x d);  R_s' (omega - omega_s)]``

(from ``d/dt R_s' = -R_s' [omega_s]x``) and, when the end-effector's own classical
acceleration is zero, the classical acceleration::

    nudot_r = [R_s' (-2 omega_s x (v - v_s) + omega_s x (omega_s x d) - a_s - alpha_s x d);
               R_s' (-omega_s x omega - alpha_s)]

(Coriolis, centripetal, transport and Euler terms; a non-zero end-effector acceleration
``nudot`` adds ``diag(R_s', R_s') nudot``). Then ``hdot = G_c nu_r + c_t`` and
``hddot = G_c (nudot_r + diag(R_s', R_s') nudot) + c_drift(X, t, nu_r)``, which give

* ``G = G_c diag(R_s', R_s')`` (m x 6);
* ``h_t = c_t + G_c nu_r0`` with ``nu_r0 = [R_s' (-v_s - omega_s x d); -R_s' omega_s]``
  (``nu_r`` at ``nu = 0``);
* ``drift = c_drift(X, t, nu_r) + G_c nudot_r``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._validation import as_vector
from ..errors import ConstraintError, NonFiniteError
from .base import Constraint, ConstraintTerms, FloatArray
from .motion import RigidMotion

__all__ = ["Moving"]


class Moving(Constraint):
    """A constraint carried by a rigid motion: ``h(chi, t) = c(M_s(t)^-1 chi, t)`` (eqn 3.1').

    Args:
        constraint: the surface ``c`` described in the surface frame (any
            :class:`~motionforce.constraints.base.Constraint`, itself possibly moving).
        motion: the surface frame's placement in the world, a
            :class:`~motionforce.constraints.motion.RigidMotion`.

    ``dim`` and ``unilateral`` are those of ``constraint``; ``is_stationary`` is False.
    ``G``, ``h_t`` and the drift are exact given the inner constraint's terms (see the
    module docstring for the chain rule). Examples: a plane oscillating ``0.05 sin(2 t)``
    along its normal is ``Moving(Plane((0, 0, 0), (0, 0, 1)), Oscillation((0, 0, 1),
    0.05, 2.0))``; a drum of radius 0.3 m turning at 1 rad/s about z is
    ``Moving(Cylinder((0, 0, 0), (0, 0, 1), 0.3), Rotation((0, 0, 1), (0, 0, 0), 1.0))``.

    Raises:
        ConstraintError: ``constraint`` is not a Constraint or ``motion`` not a RigidMotion.
    """

    def __init__(self, constraint: Constraint, motion: RigidMotion) -> None:
        if not isinstance(constraint, Constraint):
            raise ConstraintError(
                f"Moving constraint must be a Constraint (e.g. Plane(...)), got "
                f"{type(constraint).__name__} ({constraint!r:.80}). Pass the surface in its "
                "own frame, e.g. Moving(Plane((0, 0, 0), (0, 0, 1)), Oscillation(...))."
            )
        if not isinstance(motion, RigidMotion):
            raise ConstraintError(
                f"Moving motion must be a RigidMotion (Oscillation, Rotation, FunctionMotion "
                f"or a subclass), got {type(motion).__name__} ({motion!r:.80}). Pass e.g. "
                "Oscillation(direction=(0, 0, 1), amplitude=0.01, angular_frequency=3.14)."
            )
        self._c = constraint
        self._motion = motion

    @property
    def constraint(self) -> Constraint:
        """The inner constraint, in the surface frame."""
        return self._c

    @property
    def motion(self) -> RigidMotion:
        """The motion of the surface frame."""
        return self._motion

    @property
    def dim(self) -> int:
        return self._c.dim

    @property
    def unilateral(self) -> tuple[bool, ...]:
        return self._c.unilateral

    @property
    def is_stationary(self) -> bool:
        return False

    @staticmethod
    def _rotate_G(G_c: FloatArray, Rs: FloatArray) -> FloatArray:
        m = G_c.shape[0]
        G: FloatArray = (G_c.reshape(m, 2, 3) @ Rs.T).reshape(m, 6)
        return G

    @staticmethod
    def _relative_velocities(
        placement: pin.SE3,
        Ms: pin.SE3,
        vel: FloatArray,
        acc: FloatArray,
        twist: FloatArray | None,
    ) -> FloatArray:
        """``[nu_r0; nu_r; nudot_r]`` (18,) in surface axes (the last two zero if no twist);
        the module docstring's formulas, in scalar arithmetic (one step's cost)."""
        vs0, vs1, vs2, ws0, ws1, ws2 = vel.tolist()
        as0, as1, as2, al0, al1, al2 = acc.tolist()
        d0, d1, d2 = (placement.translation - Ms.translation).tolist()
        x0, x1, x2 = ws1 * d2 - ws2 * d1, ws2 * d0 - ws0 * d2, ws0 * d1 - ws1 * d0  # ws x d
        cols = [(-vs0 - x0, -vs1 - x1, -vs2 - x2), (-ws0, -ws1, -ws2)]
        if twist is None:
            cols += [(0.0, 0.0, 0.0)] * 4
        else:
            v0, v1, v2, w0, w1, w2 = twist.tolist()
            e0, e1, e2 = v0 - vs0, v1 - vs1, v2 - vs2  # v - v_s
            cols.append((e0 - x0, e1 - x1, e2 - x2))
            cols.append((w0 - ws0, w1 - ws1, w2 - ws2))
            cols.append(  # -2 ws x (v - vs) + ws x (ws x d) - a_s - alpha_s x d
                (
                    -2.0 * (ws1 * e2 - ws2 * e1) + (ws1 * x2 - ws2 * x1) - as0
                    - (al1 * d2 - al2 * d1),
                    -2.0 * (ws2 * e0 - ws0 * e2) + (ws2 * x0 - ws0 * x2) - as1
                    - (al2 * d0 - al0 * d2),
                    -2.0 * (ws0 * e1 - ws1 * e0) + (ws0 * x1 - ws1 * x0) - as2
                    - (al0 * d1 - al1 * d0),
                )
            )  # fmt: skip
            cols.append(  # -ws x w - alpha_s
                (
                    -(ws1 * w2 - ws2 * w1) - al0,
                    -(ws2 * w0 - ws0 * w2) - al1,
                    -(ws0 * w1 - ws1 * w0) - al2,
                )
            )
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = Ms.rotation.tolist()
        out: list[float] = []
        for c0, c1, c2 in cols:  # R_s' c
            out += (
                r00 * c0 + r10 * c1 + r20 * c2,
                r01 * c0 + r11 * c1 + r21 * c2,
                r02 * c0 + r12 * c1 + r22 * c2,
            )
        return np.array(out)

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._c.value(self._motion.placement(t).actInv(placement), t)

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        Ms = self._motion.placement(t)
        return self._rotate_G(self._c.jacobian(Ms.actInv(placement), t), Ms.rotation)

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        Ms, vel, acc = self._motion.state(t)
        X = Ms.actInv(placement)
        nu_r0 = self._relative_velocities(placement, Ms, vel, acc, None)[:6]
        result: FloatArray = self._c.time_derivative(X, t) + self._c.jacobian(X, t) @ nu_r0
        return result

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return self.evaluate(placement, t, twist).drift

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        nu = as_vector(twist, 6, "twist")
        Ms, vel, acc = self._motion.state(t)
        X = Ms.actInv(placement)
        flat = self._relative_velocities(placement, Ms, vel, acc, nu)
        try:
            inner = self._c.evaluate(X, t, flat[6:12])
        except NonFiniteError:  # the relative twist is finite unless the placement is not
            if not np.all(np.isfinite(placement.homogeneous)):
                raise NonFiniteError(
                    f"placement contains a non-finite value: translation "
                    f"{placement.translation.tolist()}, rotation "
                    f"{placement.rotation.tolist()}; pass a finite pose (a pinocchio.SE3)."
                ) from None
            raise
        G_c = inner.G
        return ConstraintTerms(
            h=inner.h,
            G=self._rotate_G(G_c, Ms.rotation),
            h_t=inner.h_t + G_c.dot(flat[0:6]),
            drift=inner.drift + G_c.dot(flat[12:18]),
        )

    def __repr__(self) -> str:
        return f"Moving({self._c!r}, {self._motion!r})"
