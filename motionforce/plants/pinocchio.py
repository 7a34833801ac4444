"""The package's own plant on Pinocchio: :class:`PinocchioPlant`.

It integrates the contact law of :mod:`motionforce.plants.contact_dynamics` (rigid or
compliant contact, friction; derivation there) with fixed-step RK4 and a zero-order-hold
torque, behind the :class:`~motionforce.plants.base.Plant` interface, with effort-limit
clipping and lift-off counting. :class:`~motionforce.Simulator` steps one in its sampled
mode. Frames, units and signs per :mod:`motionforce.conventions`; the contact models are
those of :mod:`motionforce.contact_models`.

A contact-task loop (approach, touch, press, slide, the table taken away)::

    plant = PinocchioPlant(robot, table, contact=CompliantContact(1e5, 300.0),
                           friction=Friction(0.2), step=2.5e-4, contact_check="warn")
    plant.reset(q_above, v0)
    while plant.time < t_end:
        q, v = plant.state()
        tau = controller.compute(plant.time, q, v, plant.contact_wrench())
        plant.advance(tau, 1e-3)
        if plant.time > t_remove:
            plant.remove_surface()
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._compiled_plant import make_plant_kernel
from .._validation import FloatArray, all_finite, as_choice, as_positive, as_vector
from ..constraints.base import Constraint
from ..contact_models import ContactModel, Friction
from ..errors import ContactLostError, ContactWarning, SimulationError, SimulationOptionError
from ..robot import Robot
from .contact_dynamics import (
    ContactDynamics,
    ContactSolution,
    ContactSummary,
    LiftOffCounter,
    PlantTerms,
)

__all__ = ["PinocchioPlant"]

_OPT = SimulationOptionError


# ---------------------------------------------------------------------- the plant
class PinocchioPlant:
    """The package's plant behind the :class:`~motionforce.plants.base.Plant` interface.

    Rigid or compliant contact, friction, effort-limit clipping (see the module docstring);
    :meth:`advance` integrates with fixed-step RK4, the torque held constant.

    Args:
        robot: the plant's arm (it may differ from a controller's by its inertias).
        constraint: the surface, or None.
        contact: :class:`~motionforce.contact_models.RigidContact` (default) or
            :class:`~motionforce.contact_models.CompliantContact`.
        friction: :class:`~motionforce.contact_models.Friction` or None.
        step: largest RK4 step, s, > 0: :meth:`advance` takes ``ceil(duration / step)``
            equal steps. With a compliant contact it must keep RK4 stable on the spring:
            checked at the first :meth:`advance` with each step length (after a
            :meth:`reset`), at the configuration then.
        baumgarte: stabilisation rate of the rigid rows, 1/s, >= 0.
        torque_limits: ``"clip"`` (default): the torque is clipped to the URDF's effort
            limits; ``"ignore"``: applied as given.
        contact_check: ``"raise"`` (default), ``"warn"`` or ``"ignore"``: what a lost rigid
            contact (a pull, a residual beyond ``residual_limit``) or a lift-off of a
            compliant contact does, checked at every RK4 step.
        residual_limit: largest admissible ``max |h|`` of a rigid row, > 0.
        pull_tolerance: largest admissible pull on a rigid surface row, N, >= 0.
        compiled: run the RK4 steps of :meth:`advance` in one C++ call
            (``motionforce/_ext/plant.hpp``) where the surface is built in (or absent);
            any call whose steps would report a lost contact or a lift-off, or fail, runs
            the Python steps (the reference implementation), which report it. ``False``:
            always the Python steps.

    Raises:
        SimulationOptionError: an option of the wrong type or out of range.
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint | None = None,
        *,
        contact: ContactModel | None = None,
        friction: Friction | None = None,
        step: float = 2.5e-4,
        baumgarte: float = 20.0,
        torque_limits: Literal["clip", "ignore"] = "clip",
        contact_check: Literal["raise", "warn", "ignore"] = "raise",
        residual_limit: float = 1e-6,
        pull_tolerance: float = 1e-9,
        compiled: bool = True,
    ) -> None:
        if not isinstance(compiled, bool | np.bool_):
            raise SimulationOptionError(
                f"compiled must be True or False, got {compiled!r} (type "
                f"{type(compiled).__name__}). Pass compiled=False for the Python steps."
            )
        self._step = as_positive(
            step, "step", what="the largest RK4 step in seconds", example="2.5e-4", error=_OPT
        )
        limits = as_choice(torque_limits, "torque_limits", ("clip", "ignore"), error=_OPT)
        self._check = as_choice(
            contact_check, "contact_check", ("raise", "warn", "ignore"), error=_OPT
        )
        self._dyn = ContactDynamics(
            robot, constraint, contact=contact, friction=friction, baumgarte=baumgarte,
            pull_tolerance=pull_tolerance, residual_limit=residual_limit,
        )  # fmt: skip
        self._robot = robot
        self._model = robot.model
        eff = np.array(robot.model.effortLimit, dtype=float)
        self._effort = np.where(eff > 0, eff, np.inf)
        self._clip = limits == "clip"
        self._q = np.array(robot.q_ref, dtype=float)
        self._v = np.zeros(robot.nv)
        self._t = 0.0
        self._tau = np.zeros(robot.nv)
        self._cache: tuple[PlantTerms, ContactSolution] | None = None
        self._terms: PlantTerms | None = None
        self._lift = LiftOffCounter()
        self._checked_step: float | None = None
        self._compiled = bool(compiled)
        self._fast: Any = None if compiled else False  # the compiled plant (False: none)

    # ------------------------------------------------------------------ Plant protocol
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def time(self) -> float:
        return self._t

    @property
    def dynamics(self) -> ContactDynamics:
        """The contact law this plant integrates (shared with the Simulator)."""
        return self._dyn

    @property
    def step(self) -> float:
        """The largest RK4 step, s."""
        return self._step

    @property
    def lift_offs(self) -> int:
        """Compliant surface rows that lost contact (pressing, then not) since :meth:`reset`."""
        return self._lift.count

    @property
    def effort_limits(self) -> FloatArray:
        """The effort limits used for clipping (nv,) (inf where the URDF has none)."""
        return self._effort.copy()

    def reset(self, q: npt.ArrayLike, v: npt.ArrayLike, t: float = 0.0) -> None:
        """Put the arm at ``(q, v)`` at time ``t``, no torque applied until :meth:`advance`.

        Raises:
            ShapeError / NonFiniteError: a bad ``q`` or ``v``.
            SimulationOptionError: a non-finite ``t``.
        """
        r = self._robot
        qq = as_vector(q, r.nq, "q", hint=f"The plant {r.name!r} has nq={r.nq}.").copy()
        vv = as_vector(v, r.nv, "v", hint=f"The plant {r.name!r} has nv={r.nv}.").copy()
        if not (isinstance(t, int | float) and math.isfinite(t)) or isinstance(t, bool):
            raise SimulationOptionError(f"t must be a finite time in seconds, got {t!r}.")
        self._q, self._v, self._t = qq, vv, float(t)
        self._tau = np.zeros(r.nv)
        self._cache = None
        self._terms = None
        self._checked_step = None
        self._lift.reset()
        self._lift.update(self._dyn, self.terms())

    def state(self) -> tuple[FloatArray, FloatArray]:
        return self._q.copy(), self._v.copy()

    def terms(self) -> PlantTerms:
        """The plant's terms at the current state (cached until the state changes)."""
        if self._terms is None:
            self._terms = self._dyn.terms(self._q, self._v, self._t)
        return self._terms

    def evaluate(self, tau: FloatArray) -> tuple[PlantTerms, ContactSolution]:
        """Terms and solution at the current state for the torque ``tau`` (nv,), as given
        (not clipped); cached until the state changes."""
        if self._cache is not None and tau is self._cache[1].tau:
            return self._cache
        P = self.terms()
        sol = self._dyn.solve(P, tau)
        self._cache = (P, sol)
        return P, sol

    def contact_wrench(self) -> FloatArray:
        return self.evaluate(self._tau)[1].wrench.copy()

    def in_contact(self) -> bool:
        P, sol = self.evaluate(self._tau)
        return self._dyn.summary(P, sol).in_contact

    def summary(self) -> ContactSummary:
        """In contact, penetration, normal force and friction now (with the applied torque)."""
        return self._dyn.summary(*self.evaluate(self._tau))

    def remove_surface(self) -> None:
        self._dyn.remove_surface()
        self._fast = None if self._compiled else False
        self._cache = None
        self._terms = None
        self._lift.reset()

    def clip(self, tau: FloatArray) -> FloatArray:
        """``tau`` clipped to the effort limits (as given with ``torque_limits="ignore"``)."""
        return np.clip(tau, -self._effort, self._effort) if self._clip else tau

    def advance(self, tau: npt.ArrayLike, duration: float) -> None:
        """Hold ``tau`` (nv,), N m, for ``duration`` s: ``ceil(duration / step)`` RK4 steps.

        Raises:
            ShapeError / NonFiniteError: a bad ``tau``.
            SimulationOptionError: a non-positive ``duration``; a step beyond RK4's
                stability on a compliant contact.
            ContactLostError: a lost contact, with ``contact_check="raise"``.
            SimulationError: singular dynamics, a diverging state.
        """
        r = self._robot
        tau_ = self.clip(
            as_vector(tau, r.nv, "tau", hint=f"Pass {r.nv} joint torques in N m.").copy()
        )
        T = as_positive(duration, "duration", what="the time to hold the torque in seconds",
                        example="1e-3", error=_OPT)  # fmt: skip
        n = max(1, math.ceil(T / self._step - 1e-9))
        self.integrate(tau_, T / n, n)

    def integrate(self, tau: FloatArray, h: float, n: int) -> None:
        """``n`` RK4 steps of ``h`` seconds with the torque ``tau`` (already clipped)."""
        model, dyn = self._model, self._dyn
        q, v, t = self._q, self._v, self._t
        self._tau = tau
        if self._checked_step != h and dyn.compliant:
            P1, _ = self.evaluate(tau)
            dyn.check_step(P1, h, lambda hs: f"Build the plant with step <= {hs:.3g} s")
            self._checked_step = h
        if self._integrate_compiled(tau, h, n):
            return
        P1, s1 = self.evaluate(tau)
        for i in range(n):
            if i:
                P1 = dyn.terms(q, v, t)
                s1 = dyn.solve(P1, tau)
            self._watch(P1, s1)
            a1 = s1.qdd
            q2 = pin.integrate(model, q, 0.5 * h * v)
            v2 = v + 0.5 * h * a1
            a2 = dyn.solve(dyn.terms(q2, v2, t + 0.5 * h), tau).qdd
            q3 = pin.integrate(model, q, 0.5 * h * v2)
            v3 = v + 0.5 * h * a2
            a3 = dyn.solve(dyn.terms(q3, v3, t + 0.5 * h), tau).qdd
            q4 = pin.integrate(model, q, h * v3)
            v4 = v + h * a3
            a4 = dyn.solve(dyn.terms(q4, v4, t + h), tau).qdd
            q = pin.integrate(model, q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
            v = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            t = t + h
        if not (all_finite(q) and all_finite(v)):
            raise SimulationError(
                f"the plant diverged before t = {t:.6g} s (non-finite state). Reduce the step "
                f"(now {h:.3g} s), or check the torque and the contact stiffness."
            )
        self._q, self._v, self._t = np.asarray(q, dtype=float), v, t
        self._cache = None
        self._terms = None

    def _integrate_compiled(self, tau: FloatArray, h: float, n: int) -> bool:
        """:meth:`integrate` in one C++ call (``motionforce/_ext/plant.hpp``), where the
        plant's surface is built in; False (nothing changed) where it is not, or where a
        step would report a lost contact or a lift-off, or fail: the Python steps then run
        and report it."""
        if self._fast is None:
            self._fast = make_plant_kernel(self._dyn, self._effort, False) or False
        fast = self._fast
        if fast is False or type(tau) is not np.ndarray or tau.dtype != np.float64:
            return False
        q, v = self._q.copy(), self._v.copy()
        ns = fast.soft_rows()
        prev = self._lift.previous
        have = prev is not None and prev.shape == (ns,)
        rows = np.asarray(prev, dtype=float) if have else np.zeros(ns)
        check = self._check != "ignore"
        if fast.hold(self._t, h, n, q, v, np.ascontiguousarray(tau), rows, have, check) != 0:
            return False
        t = self._t
        for _ in range(n - 1):
            t = t + h  # the start of the last step (as the Python steps count time)
        self._lift.update_rows(rows > 0.5 if ns else None, t)
        self._q, self._v, self._t = q, v, t + h
        self._cache = None
        self._terms = None
        return True

    def _watch(self, P: PlantTerms, sol: ContactSolution) -> None:
        """Count lift-offs and report a lost contact per ``contact_check``."""
        msg = self._lift.update(self._dyn, P)
        if msg is None and self._check != "ignore":
            msg = self._dyn.check(P, sol, f"step = {self._step:.3g} s")
        if msg is not None and self._check != "ignore":
            if self._check == "raise":
                raise ContactLostError(msg)
            warnings.warn(msg, ContactWarning, stacklevel=4)
