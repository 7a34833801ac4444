"""Torque and velocity limits of the control law: the saturation rule (issue 13).

Controller options ``torque_limits`` and ``velocity_limits``
(:class:`~motionforce.MotionForceController`); shapes and units per
:mod:`motionforce.conventions`.

**Torque limits** (:meth:`ControlOutput.torque <motionforce.ControlOutput.torque>`). The
torque of eqn 4.24 is split into the motion part ``tau_m = D J_g u`` (the feedback and
feed-forward acceleration of the independent coordinates ``q1``) and the rest, kept whole:

* ``H`` (gravity, Coriolis) and the drift ``D (Jdot_g qd1 + d gbar/dt)``: they give the
  dependent joints the acceleration that keeps the tool on the surface at the present
  velocity. Scaling them would leave the surface (the tool lifts off or digs in) with no
  saving in the motion: they are not what drives the step;
* the force part ``J_E' Pi_f {...}`` and the friction compensation ``J_E' Pi_m omega_c``:
  the force loop keeps its authority.

``tau_m`` is scaled by the largest ``s`` in ``[0, 1]`` with ``|tau - (1 - s) tau_m| <= L``
in every joint (:func:`motion_scale`). As ``J_g (s u)`` is still a motion on the manifold,
the scaled torque keeps the contact: the constraint force stays the desired one (with a
rigid model), only the motion along the surface is slower. If even ``s = 0`` does not fit
in a joint, ``s`` is the largest value that fits the other joints and the torque is
clipped (``ControlOutput.clipped``): the force is no longer guaranteed. The integrals do not
advance while saturated (anti-windup).

**Velocity limits** (:class:`VelocityGovernor`). Torque scaling alone lets a large step
accelerate at the torque limit until the error is nearly gone: a 0.4 rad step with poles
-60 drives the Panda's and the UR5's joints to 2.4 times their URDF ``velocityLimit``
(5.3 and 7.7 rad/s). The governor writes the motion command as a velocity loop,
``u = K_D (w - qd1)`` with the velocity command ``w = qd1 + u / K_D`` (the velocity the
command reaches in one velocity-loop time constant ``1 / K_D``), and scales ``w`` by the
largest ``sigma`` in ``[0, 1]`` with ``|J_g (sigma w) + gbar| <= V`` in every joint (the
dependent joints included): the command becomes ``sigma u - (1 - sigma) K_D qd1``. With
``sigma = 1`` the law is unchanged; with ``sigma < 1`` the joints approach the target on a
straight joint-space line at (at most) the velocity limits, and the motion integral is
held (no windup). The surface's own motion ``gbar`` is never scaled.

**A note on MuJoCo** (``benchmarks/bench_real_contacts.py``, table 3; docs/real-contacts.md).
MuJoCo's contact constrains ``J qacc`` (not ``J qacc + Jdot qvel``): the velocity-product
normal acceleration ``c = n' Jdot v`` of a fast-sliding tool shifts its soft contact's
equilibrium by ``c / k`` (``k = 1 / (dmax^2 timeconst^2 dampratio^2)``), and the tool hops
once ``c > (1 - d) / d F / m_eff``. With the default solimp (``d = 0.99``) that is
~0.03 m/s^2 at 10 N: the step's 2.7 (Panda) and 5.5 m/s^2 (UR5) lift the tool, while the
package's Simulator, whose contact includes ``Jdot v``, keeps it (rigid or Kelvin-Voigt
at MuJoCo's stiffness).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ._validation import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from .control_output import ControlOutput

__all__ = ["VelocityGovernor", "motion_scale"]


def motion_scale(kept: FloatArray, scaled: FloatArray, limits: FloatArray) -> tuple[float, bool]:
    """The largest ``s`` in ``[0, 1]`` with ``|kept + s scaled| <= limits`` in every row.

    Args:
        kept: the part kept whole (n,); scaled: the part scaled by ``s`` (n,);
        limits: the bounds (n,), > 0 (``inf``: none).

    Returns:
        ``(s, clipped)``: ``clipped`` is True when some row's ``kept`` alone exceeds its
        limit; ``s`` is then the largest value that fits the other rows (0 if none fit) and
        the caller must clip.
    """
    fits = np.abs(kept) <= limits
    with np.errstate(divide="ignore", invalid="ignore"):
        hi = np.where(
            scaled > 0,
            (limits - kept) / scaled,
            np.where(scaled < 0, (-limits - kept) / scaled, np.inf),
        )
    s = float(min(1.0, max(0.0, float(np.min(hi[fits]))))) if np.any(fits) else 0.0
    return s, not bool(np.all(fits))


class VelocityGovernor:
    """A controller's law evaluation with the velocity governor (module docstring).

    Args:
        evaluate: the law as a function of the controller,
            ``evaluate(controller, t, q, v, integral, force_integral) -> ControlOutput``,
            evaluated at the controller's ``state`` (updated in place).
        controller: the :class:`~motionforce.MotionForceController` (its public
            ``state``, ``manifold`` and ``gains`` are read at each call).
        limits: joint velocity limits ``V`` (nv,), rad/s or m/s, > 0 (``inf``: none).

    Calling it evaluates the governed law: ``u``, ``qdd_command``, ``tau_free`` and
    ``tau_motion`` follow the governed command, ``integral_rate`` is zero while governed
    and ``ControlOutput.velocity_scale`` is ``sigma``.
    """

    def __init__(
        self, evaluate: Callable[..., ControlOutput], controller: Any, limits: FloatArray
    ) -> None:
        self._law, self._ctrl, self._limits = evaluate, controller, limits
        self._kd = np.asarray(controller.gains.kd, dtype=float)

    def __call__(self, *args: Any) -> ControlOutput:
        ctrl, kd = self._ctrl, self._kd
        out = self._law(ctrl, *args)
        state, ms = ctrl.state, out.manifold
        v = state.v
        if ms is None:
            qd1, ju, jw = v, out.u, v + out.u / kd
            gbar = np.zeros_like(v)
        else:
            qd1 = v[ctrl.manifold.partition_indices(ms.partition)[0]]
            J_g, gbar = ms.J_g, ms.gbar
            ju, jw = J_g @ out.u, J_g @ (qd1 + out.u / kd)
        sigma, _ = motion_scale(gbar, jw, self._limits)
        if sigma < 1.0:
            u = sigma * out.u - (1.0 - sigma) * kd * qd1
            du = (u - out.u) if ms is None else ms.J_g @ u - ju
            Ddu = state.D @ du
            out.u = u
            out.qdd_command = out.qdd_command + du
            out.tau_free = out.tau_free + Ddu
            if out.tau_motion is not None:
                out.tau_motion = out.tau_motion + Ddu
            out.integral_rate = np.zeros_like(out.integral_rate)
            out.velocity_scale = sigma
        return out
