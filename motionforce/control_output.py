"""The record of one evaluation of the control law: :class:`ControlOutput`.

:meth:`MotionForceController.evaluate <motionforce.MotionForceController.evaluate>` returns
one, and :attr:`~motionforce.MotionForceController.last_output` keeps the last one of
:meth:`~motionforce.MotionForceController.compute`. The torque is affine in the measured
wrench (eqn 4.24), so a simulator can close the force loop exactly. Shapes and frames per
:mod:`motionforce.conventions`.

**Torque and velocity limits** (controller options ``torque_limits``, ``velocity_limits``):
:meth:`ControlOutput.torque` applies the saturation rule of :mod:`motionforce.saturation`
(the motion part ``tau_motion = D J_g u`` is scaled until the torque fits; ``H``, the drift,
the force loop and the friction compensation are kept whole). The torque is then no longer
affine in the wrench: a simulator that closes the force loop through ``wrench_gain`` must
re-solve with :meth:`torque`'s result (``saturated``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._validation import FloatArray
from .manifold import ManifoldState
from .saturation import motion_scale

__all__ = ["ControlOutput"]


class ControlOutput:
    """One evaluation of the control law; the torque is affine in the measured wrench.

    A plain record (for speed in the control loop): treat it as read-only. The controller
    fills it with what its step computed; ``wrench_gain`` may be given as a function of no
    arguments, which is called (once) on the first read, so a step that does not need the
    matrix does not build it.

    ``tau = tau_free + wrench_gain @ omega_c`` for a measured wrench ``omega_c`` (k,).

    Attributes:
        t: time, s.
        tau_free: torque for a zero measured wrench (nv,), N m / N.
        e: motion error ``q1D - q1`` (l,) (eqn 4.18).
        e_dot: ``q1D_d - qd1`` (l,).
        integral: ``int e`` used (l,).
        integral_rate: ``d/dt`` of the joint-space integral state (nv,): ``J_g e``.
        u: ``q1D_dd + K_P e + K_D e_d + K_I int e`` (l,).
        qdd_command: ``J_g u + accel_drift`` (nv,): the joint acceleration the law imposes.
        wrench_desired: ``Pi_f omega_cD`` (k,).
        wrench_desired_raw: ``omega_cD`` as the reference gave it (k,).
        manifold: the manifold terms (None in free motion).
        tau_motion: ``D J_g u`` (nv,), the part the saturation rule scales (None without
            torque limits).
        limits: the effort limits (nv,), N m / N (inf: none), or None.
        saturation: the motion scale ``s`` of the last :meth:`torque` call (1: not saturated).
        saturated: the last :meth:`torque` call hit the limits (``s < 1`` or clipped).
        clipped: the last :meth:`torque` call had to clip (even ``s = 0`` did not fit).
        velocity_scale: the velocity governor's ``sigma`` (1: not governed; see
            :mod:`motionforce.saturation`).
    """

    __slots__ = (
        "_wrench_gain",
        "clipped",
        "e",
        "e_dot",
        "integral",
        "integral_rate",
        "limits",
        "manifold",
        "qdd_command",
        "saturated",
        "saturation",
        "t",
        "tau_free",
        "tau_motion",
        "u",
        "velocity_scale",
        "wrench_desired",
        "wrench_desired_raw",
    )  # fmt: skip

    def __init__(
        self,
        t: float,
        tau_free: FloatArray,
        wrench_gain: FloatArray | Callable[[], FloatArray],
        e: FloatArray,
        e_dot: FloatArray,
        integral: FloatArray,
        integral_rate: FloatArray,
        u: FloatArray,
        qdd_command: FloatArray,
        wrench_desired: FloatArray,
        wrench_desired_raw: FloatArray,
        manifold: ManifoldState | None,
        tau_motion: FloatArray | None = None,
        limits: FloatArray | None = None,
        saturation: float = 1.0,
        saturated: bool = False,
        clipped: bool = False,
        velocity_scale: float = 1.0,
    ) -> None:
        self.t = t
        self.tau_free = tau_free
        self._wrench_gain = wrench_gain
        self.e = e
        self.e_dot = e_dot
        self.integral = integral
        self.integral_rate = integral_rate
        self.u = u
        self.qdd_command = qdd_command
        self.wrench_desired = wrench_desired
        self.wrench_desired_raw = wrench_desired_raw
        self.manifold = manifold
        self.tau_motion = tau_motion
        self.limits = limits
        self.saturation = saturation
        self.saturated = saturated
        self.clipped = clipped
        self.velocity_scale = velocity_scale

    @property
    def wrench_gain(self) -> FloatArray:
        """``d tau / d omega_c`` (nv, k): ``-J_E' Pi_f K_F Pi_f`` (plus ``J_E' Pi_m`` with the
        measured friction compensation); built on first read when the step deferred it."""
        gain = self._wrench_gain
        if callable(gain):
            gain = gain()
            self._wrench_gain = gain
        return gain

    @wrench_gain.setter
    def wrench_gain(self, value: FloatArray) -> None:
        self._wrench_gain = value

    def __repr__(self) -> str:
        return (
            f"ControlOutput(t={self.t!r}, tau_free={self.tau_free!r}, "
            f"wrench_desired={self.wrench_desired!r}, saturated={self.saturated!r})"
        )

    def torque(self, wrench: FloatArray) -> FloatArray:
        """``tau`` for the measured wrench ``omega_c`` (k,), with the saturation rule of the
        module docstring when the controller has torque limits (sets :attr:`saturation`,
        :attr:`saturated`, :attr:`clipped`)."""
        tau = np.asarray(self.tau_free + self.wrench_gain @ wrench, dtype=float)
        L = self.limits
        if L is None:
            return tau
        if bool(np.all(np.abs(tau) <= L)):
            self.saturation, self.saturated, self.clipped = 1.0, False, False
            return tau
        b = self.tau_motion if self.tau_motion is not None else np.zeros_like(tau)
        a = tau - b  # the part kept whole
        s, clipped = motion_scale(a, b, L)
        out = a + s * b
        if clipped:
            out = np.clip(out, -L, L)
        self.saturation, self.saturated, self.clipped = s, True, clipped
        return out

    def force_error(self, wrench: FloatArray) -> FloatArray:
        """``Pi_f omega_cD - Pi_f omega_c`` (k,)."""
        if self.manifold is None:
            return np.zeros_like(self.wrench_desired)
        return np.asarray(self.wrench_desired - self.manifold.Pi_f @ wrench, dtype=float)
