"""Friction at the contact: compensation options of the controller (issue 13).

The paper's law (eqn 4.24) keeps only the force-subspace part ``Pi_f omega_c`` of the
measured wrench. On a real surface the end-effector also drags the surface along: the
wrench it exerts ON the surface has a motion-subspace part ``Pi_m omega_c`` (friction, and
any tangential wrench), whose reaction ``-J_E' Pi_m omega_c`` disturbs the motion.
:class:`~motionforce.MotionForceController` offers two answers (``friction=``):

* ``"measured"`` (default, :class:`MeasuredFriction` ``()``): add ``J_E' omega_f`` with
  ``omega_f = Pi_m [f_m; r x f_m]``, the measured friction force ``f_m`` (the linear part of
  ``Pi_m omega_c``) with its moment about the contact point ``r``; the part of that torque
  which acts through the constraint force (``A' lambda_f`` in the dynamically consistent
  split) is low-passed (10 Hz), the motion part is not. It cancels the friction's effect
  on the motion as far as the measurement is the acting friction (one period old in a
  sampled loop); no model, no coefficient, and the sensor's noise on the moments and on
  the contact force does not enter. ``MeasuredFriction("all", force_cutoff=None)`` is the
  plain ``J_E' Pi_m omega_c``. See ``docs/real-contacts.md`` (sections 1, 1b).
* a model-based feed-forward, :class:`CoulombViscous` (coefficients given) or
  :class:`FrictionEstimator` (coefficients estimated online by recursive least squares):
  ``J_E' w_f`` with ``w_f`` the friction force the end-effector exerts on the surface::

      f_f = mu F_n v_t / sqrt(|v_t|^2 + v_eps^2) + b v_t        (N, world axes)

  ``F_n`` is the measured normal force (N, > 0 when pressing; from the measured wrench
  along the constraint normals), ``v_t`` the tangential linear velocity of the
  end-effector (m/s: its velocity with the components along the normals removed, so a
  surface moving along its normal does not count as sliding; a tangential motion of the
  surface itself is not in the constraint ``h`` and is not accounted for). ``v_eps``
  regularises the Coulomb term near zero velocity. The feed-forward is affine in the
  measured wrench (``F_n`` enters linearly), so the torque stays affine in it.

Conventions: SI; forces in world axes (``LOCAL_WORLD_ALIGNED``); ``omega_c`` is ON the
surface (:mod:`motionforce.conventions`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ._small import inv_small
from ._validation import FloatArray, as_real, as_vector
from .errors import FrictionModelError

if TYPE_CHECKING:  # annotations only (the controller imports this module)
    from .manifold import ManifoldState
    from .robot import RobotState

__all__ = [
    "WRENCH_PARTS",
    "CoulombViscous",
    "FrictionEstimator",
    "FrictionStep",
    "MeasuredCompensation",
    "MeasuredFriction",
    "compensation_state",
    "coulomb_viscous_force",
    "friction_feedforward",
    "sliding",
    "update_estimator",
]


def _nonneg(value: object, name: str, unit: str, example: str) -> float:
    x = as_real(value, name, error=FrictionModelError)
    if not (x >= 0 and math.isfinite(x)):
        raise FrictionModelError(
            f"{name} must be a finite number >= 0 ({unit}), got {value!r}; e.g. {example}."
        )
    return x


def coulomb_viscous_force(
    mu: float, viscous: float, regularization: float, normal_force: float, v_t: FloatArray
) -> FloatArray:
    """``mu F_n v_t / sqrt(|v_t|^2 + v_eps^2) + b v_t`` (3,), N: the friction force the
    end-effector exerts ON the surface (the surface's force on it is the opposite)."""
    speed2 = float(v_t @ v_t)
    return (mu * normal_force / math.sqrt(speed2 + regularization**2) + viscous) * v_t


#: the parts of the measured wrench :class:`MeasuredFriction` can compensate
WRENCH_PARTS = ("contact", "all")


@dataclass(frozen=True)
class MeasuredFriction:
    """The measured friction compensation; ``friction="measured"`` is ``MeasuredFriction()``.

    The controller adds ``J_E' omega_f`` with ``omega_f = S omega_c`` the part of the measured
    wrench friction can be (``wrench``), and low-passes the part of that torque that acts
    through the constraint force (``force_cutoff``)::

        tau_c = J_E' omega_f - A' (lambda_k - y_k),   lambda_k = (A D^-1 A')^-1 A D^-1 J_E' omega_f
        y_k = y_{k-1} + alpha_k (lambda_k - y_{k-1}),  alpha_k = 1 - exp(-2 pi f_c dt_k)

    ``A' lambda_k`` is the constraint-force part of ``J_E' omega_f`` in the dynamically
    consistent split ``I = D J_g (J_g' D J_g)^-1 J_g' + A' (A D^-1 A')^-1 A D^-1``: the
    motion part (which cancels the friction's effect on ``q1``) is applied unfiltered, the
    part that would change the contact force (m numbers, one per constraint row) filtered.
    ``y`` starts at the first sample's ``lambda``; ``dt_k`` is the time since the previous
    :meth:`~motionforce.MotionForceController.compute`. Derivation, assumptions and
    measurements: ``docs/real-contacts.md``.

    Attributes:
        wrench: ``"contact"`` (default): the friction of a contact point: the linear force
            ``f_m`` of the motion-subspace wrench ``Pi_m omega_c`` (the tangential force of a
            surface contact) with its moment ``r x f_m`` about the end-effector origin,
            ``omega_f = Pi_m [f_m; r x f_m]``; the measured moments are not used, so their
            noise never enters. ``"all"``: the whole ``Pi_m omega_c``, measured moments
            included (a tool that takes tangential moments: a face's torsional friction, a
            dragged cable).
        contact_point: ``r`` in the end-effector frame (3,), m: where the tool touches the
            surface (the tip of a sphere, ``(0, 0, radius)`` with the frame's z axis into
            the surface). Default: the frame origin. Used with ``wrench="contact"``.
        force_cutoff: ``f_c``, Hz (> 0): the low-pass of the constraint-force part; None:
            unfiltered (``tau_c = J_E' omega_f``). ``MeasuredFriction("all", force_cutoff=None)``
            is the plain ``J_E' Pi_m omega_c``.

    Raises:
        FrictionModelError: an option out of range.
    """

    wrench: str = "contact"
    contact_point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force_cutoff: float | None = 10.0

    def __post_init__(self) -> None:
        if not (isinstance(self.wrench, str) and self.wrench in WRENCH_PARTS):
            raise FrictionModelError(
                f"MeasuredFriction wrench must be 'contact' or 'all', got {self.wrench!r}; "
                "'contact' compensates the measured linear friction force with its moment "
                "about contact_point, 'all' the whole measured motion-subspace wrench."
            )
        r = as_vector(
            self.contact_point, 3, "MeasuredFriction contact_point", error=FrictionModelError,
            hint="Give the contact point in the end-effector frame, m, e.g. (0.0, 0.0, 0.015).",
        )  # fmt: skip
        object.__setattr__(self, "contact_point", tuple(float(x) for x in r))
        fc = self.force_cutoff
        if fc is not None:
            x = as_real(fc, "MeasuredFriction force_cutoff", error=FrictionModelError)
            if not (x > 0.0 and math.isfinite(x)):
                raise FrictionModelError(
                    f"MeasuredFriction force_cutoff must be a finite number > 0 (Hz) or None "
                    f"(no filter), got {fc!r}; e.g. 10.0."
                )
            object.__setattr__(self, "force_cutoff", x)


@dataclass(frozen=True)
class CoulombViscous:
    """Regularised Coulomb plus viscous friction, coefficients given by the user.

    Attributes:
        mu: Coulomb coefficient (dimensionless, >= 0).
        viscous: viscous coefficient ``b``, N s/m (>= 0).
        regularization: ``v_eps``, m/s (> 0): below it the Coulomb force is ramped to zero
            (``|f| = mu F_n |v| / sqrt(|v|^2 + v_eps^2)``).

    Raises:
        FrictionModelError: a coefficient out of range.
    """

    mu: float
    viscous: float = 0.0
    regularization: float = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", _nonneg(self.mu, "mu", "dimensionless", "0.1"))
        object.__setattr__(
            self, "viscous", _nonneg(self.viscous, "viscous", "N s/m", "viscous=5.0")
        )
        eps = _nonneg(self.regularization, "regularization", "m/s", "1e-3")
        if eps == 0.0:
            raise FrictionModelError(
                "regularization must be > 0 m/s (the Coulomb term is not defined at zero "
                "velocity without it), got 0; e.g. 1e-3."
            )
        object.__setattr__(self, "regularization", eps)

    @property
    def coefficients(self) -> tuple[float, float]:
        """``(mu, viscous)``."""
        return self.mu, self.viscous

    def force(self, normal_force: float, sliding_velocity: npt.ArrayLike) -> FloatArray:
        """The friction force ON the surface (3,), N, for ``F_n`` (N) and ``v_t`` (3,), m/s."""
        fn = as_real(normal_force, "normal_force", error=FrictionModelError)
        v = as_vector(sliding_velocity, 3, "sliding_velocity", error=FrictionModelError)
        return coulomb_viscous_force(self.mu, self.viscous, self.regularization, fn, v)


class FrictionEstimator:
    """Online estimate of ``(mu, b)`` by recursive least squares with forgetting.

    Along the sliding direction ``s = v_t / |v_t|`` the measured tangential force is
    ``y = s' f_t = mu phi_1 + b phi_2`` with the regressor
    ``phi = [F_n |v_t| / sqrt(|v_t|^2 + v_eps^2), |v_t|]``. Each :meth:`update` with
    ``|v_t| >= min_speed`` does one RLS step with forgetting factor ``lambda``::

        k = P phi / (lambda + phi' P phi);  theta += k (y - phi' theta);
        P = (P - k phi' P) / lambda

    The estimate is clamped to ``theta >= 0`` (a friction coefficient is not negative).
    Used as ``friction=`` of the controller, it is updated in every
    :meth:`~motionforce.MotionForceController.compute` from the measured wrench (restored
    if the step fails) and drives the feed-forward of :class:`CoulombViscous`.

    Args:
        mu, viscous: the initial estimate (dimensionless, N s/m).
        forgetting: ``lambda`` in (0, 1] (1: no forgetting; 0.999 at 1 kHz forgets in ~1 s).
        regularization: ``v_eps``, m/s (> 0).
        min_speed: no update below this sliding speed, m/s (no excitation there).
        covariance: the initial ``P = covariance * I`` (> 0): large means "unsure".

    Raises:
        FrictionModelError: an option out of range.
    """

    def __init__(
        self,
        mu: float = 0.0,
        viscous: float = 0.0,
        *,
        forgetting: float = 0.999,
        regularization: float = 1e-3,
        min_speed: float = 1e-3,
        covariance: float = 1e3,
    ) -> None:
        initial = CoulombViscous(mu, viscous, regularization)
        lam = as_real(forgetting, "forgetting", error=FrictionModelError)
        if not 0.0 < lam <= 1.0:
            raise FrictionModelError(
                f"forgetting must be in (0, 1], got {forgetting!r}; e.g. 0.999 (1: no forgetting)."
            )
        vmin = _nonneg(min_speed, "min_speed", "m/s", "1e-3")
        p0 = as_real(covariance, "covariance", error=FrictionModelError)
        if not (p0 > 0 and math.isfinite(p0)):
            raise FrictionModelError(
                f"covariance must be a finite number > 0, got {covariance!r}; e.g. 1e3."
            )
        self._initial = initial
        self._lambda = lam
        self._min_speed = vmin
        self._p0 = p0
        self._eps = initial.regularization
        self._theta = np.array([initial.mu, initial.viscous])
        self._P = p0 * np.eye(2)
        self._updates = 0

    @property
    def estimate(self) -> CoulombViscous:
        """The current estimate as a :class:`CoulombViscous`."""
        return CoulombViscous(float(self._theta[0]), float(self._theta[1]), self._eps)

    @property
    def mu(self) -> float:
        return float(self._theta[0])

    @property
    def viscous(self) -> float:
        return float(self._theta[1])

    @property
    def regularization(self) -> float:
        return self._eps

    @property
    def updates(self) -> int:
        """Number of RLS steps taken (samples above ``min_speed``)."""
        return self._updates

    @property
    def state(self) -> tuple[FloatArray, FloatArray, int]:
        """``(theta, P, updates)`` copies (to save and restore)."""
        return self._theta.copy(), self._P.copy(), self._updates

    @state.setter
    def state(self, value: tuple[FloatArray, FloatArray, int]) -> None:
        theta, P, n = value
        self._theta = np.array(theta, dtype=float)
        self._P = np.array(P, dtype=float)
        self._updates = int(n)

    def reset(self) -> None:
        """Back to the initial estimate and covariance."""
        self._theta = np.array([self._initial.mu, self._initial.viscous])
        self._P = self._p0 * np.eye(2)
        self._updates = 0

    def update(
        self, normal_force: float, sliding_velocity: npt.ArrayLike, tangential_force: npt.ArrayLike
    ) -> CoulombViscous:
        """One RLS step from a measurement; returns the new estimate.

        Args:
            normal_force: ``F_n``, N (> 0 when pressing).
            sliding_velocity: ``v_t`` (3,), m/s.
            tangential_force: the measured tangential force ON the surface (3,), N.

        Raises:
            FrictionModelError: a non-finite or wrongly sized input.
        """
        fn = as_real(normal_force, "normal_force", error=FrictionModelError)
        v = as_vector(sliding_velocity, 3, "sliding_velocity", error=FrictionModelError)
        f = as_vector(tangential_force, 3, "tangential_force", error=FrictionModelError)
        self._step(fn, v, f)
        return self.estimate

    def _step(self, fn: float, v: FloatArray, f: FloatArray) -> None:
        speed = math.sqrt(float(v @ v))
        if speed < self._min_speed or speed == 0.0:
            return
        y = float(f @ v) / speed
        phi = np.array([fn * speed / math.sqrt(speed * speed + self._eps**2), speed])
        P = self._P
        Pphi = P @ phi
        gain = Pphi / (self._lambda + float(phi @ Pphi))
        theta = self._theta + gain * (y - float(phi @ self._theta))
        self._theta = np.maximum(theta, 0.0)
        self._P = (P - np.outer(gain, Pphi)) / self._lambda
        self._updates += 1


# ------------------------------------------------------------------ the controller's terms
def sliding(
    state: RobotState,
    ms: ManifoldState,
    surface_rows: npt.NDArray[np.intp],
    lin: npt.NDArray[np.intp],
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(N, v_t, n_sum)``: the unit surface normals (rows, linear workspace axes), the
    end-effector's tangential linear velocity and ``sum_i n_i`` (so that the normal
    force is ``F_n = -n_sum' f``: ``omega_c`` is ON the surface, the normal points out
    of it)."""
    Gl = ms.G_w[surface_rows][:, lin]
    N = Gl / np.linalg.norm(Gl, axis=1)[:, None]
    v_lin = (state.J_E @ state.v)[lin]
    if N.shape[0] == 1:
        v_t = v_lin - (N[0] @ v_lin) * N[0]
    else:
        Q = np.linalg.qr(N.T)[0]
        v_t = v_lin - Q @ (Q.T @ v_lin)
    return N, v_t, N.sum(axis=0)


def friction_feedforward(
    model: CoulombViscous | FrictionEstimator,
    state: RobotState,
    ms: ManifoldState,
    surface_rows: npt.NDArray[np.intp],
    lin: npt.NDArray[np.intp],
    tau_free: FloatArray,
    gain: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Add ``J_E' w_f`` of :mod:`motionforce.friction`: the viscous part to
    ``tau_free``, the Coulomb part (linear in the measured normal force) to the gain."""
    mu, b, eps = model.mu, model.viscous, model.regularization
    _, v_t, n_sum = sliding(state, ms, surface_rows, lin)
    J_lin = state.J_E[lin]
    c = mu / math.sqrt(float(v_t @ v_t) + eps * eps)
    tau_free = tau_free + J_lin.T @ (b * v_t)
    row = np.zeros(gain.shape[1])
    row[lin] = -n_sum
    gain = gain + np.outer(J_lin.T @ (c * v_t), row)
    return tau_free, gain


def update_estimator(
    estimator: FrictionEstimator,
    state: RobotState,
    ms: ManifoldState,
    surface_rows: npt.NDArray[np.intp],
    lin: npt.NDArray[np.intp],
    w: FloatArray,
) -> None:
    """One RLS step of ``estimator`` from this step's measured wrench ``w`` (k,)."""
    N, v_t, n_sum = sliding(state, ms, surface_rows, lin)
    f = w[lin]
    fn = -float(n_sum @ f)
    f_t = (
        f - N.T @ np.linalg.lstsq(N.T, f, rcond=None)[0]
        if N.shape[0] > 1
        else (f - (N[0] @ f) * N[0])
    )
    v3, f3 = np.zeros(3), np.zeros(3)
    v3[: v_t.size], f3[: f_t.size] = v_t, f_t
    estimator.update(fn, v3, f3)


def _skew(r: FloatArray) -> FloatArray:
    """``[r]_x`` (3, 3): ``[r]_x f = r x f``."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


#: the compensation's filter state: ``(t of the last compute, y (m,))``; y None: no sample yet
CompensationState = tuple[float, "FloatArray | None"]


class MeasuredCompensation:
    """The controller's terms of :class:`MeasuredFriction` and its filter state.

    The compensation adds to the affine law ``tau = tau_free + gain omega``
    ``gain += J_E' S - (1 - alpha) A' L``, ``tau_free += (1 - alpha) A' y_{k-1}``, with
    ``L = (A D^-1 A')^-1 A D^-1 J_E' S`` (m, k) so that ``lambda = L omega``. :meth:`step`
    computes the factors of one step (a :class:`FrictionStep`, the compensation's state not
    changed), :meth:`tau_term` and :meth:`gain_term` the two terms (the lean law computes
    ``lambda`` from :meth:`motion_wrench` instead of ``L``); :meth:`commit` advances ``y``
    with the step's ``lambda`` once the step has succeeded (the controller's
    :meth:`~motionforce.MotionForceController.compute` calls it; ``evaluate`` does not).

    Args:
        options: the :class:`MeasuredFriction`.
        workspace_rows: the robot's workspace rows (k,) among the 6 twist axes.
    """

    def __init__(self, options: MeasuredFriction, workspace_rows: npt.ArrayLike) -> None:
        rows = np.asarray(workspace_rows, dtype=int)
        self.options = options
        self._lin = np.flatnonzero(rows < 3)
        self._ang = np.flatnonzero(rows >= 3)
        self._axes_lin = rows[self._lin]
        self._axes_ang = rows[self._ang] - 3
        self._k = rows.size
        # the angular rows as a slice when they are the last ones (no fancy indexing per step)
        n_ang = self._ang.size
        self._ang_rows: slice | npt.NDArray[np.intp] = (
            slice(self._k - n_ang, self._k)
            if n_ang and np.array_equal(self._ang, np.arange(self._k - n_ang, self._k))
            else self._ang
        )
        self._r = np.array(options.contact_point, dtype=float)
        self._contact = options.wrench == "contact"
        self._moment = self._contact and bool(np.any(self._r)) and n_ang > 0
        # the spatial workspace [linear; angular] in order: the m = 1 law's float form
        self._six = bool(np.array_equal(rows, np.arange(6)))
        fc = options.force_cutoff
        self._rate = None if fc is None else 2.0 * math.pi * fc  # 1/s
        self._t = 0.0
        self._y: FloatArray | None = None

    @property
    def six(self) -> bool:
        """True for the spatial workspace, rows ``[0, ..., 5]`` (:meth:`six_motion_wrench`)."""
        return self._six

    @property
    def filtered(self) -> bool:
        """True when the constraint-force part is low-passed (``force_cutoff`` set)."""
        return self._rate is not None

    @property
    def state(self) -> CompensationState:
        """``(t, y)``: the time of the last committed step and ``y`` (a copy)."""
        return self._t, None if self._y is None else self._y.copy()

    @state.setter
    def state(self, value: CompensationState) -> None:
        t, y = value
        self._t, self._y = float(t), None if y is None else np.array(y, dtype=float)

    def reset(self) -> None:
        """Forget the filter state (the next step is unfiltered and starts it)."""
        self._t, self._y = 0.0, None

    def alpha(self, t: float) -> float:
        """``alpha`` of a step at ``t`` (s): 1 before the first sample."""
        if self._y is None or self._rate is None:
            return 1.0
        return 1.0 - math.exp(-self._rate * max(t - self._t, 0.0))

    def step(self, state: RobotState, A: FloatArray, t: float) -> FrictionStep:
        """The factors of a step at ``t`` with ``state`` (updated) and ``A = dh/dq`` (m, nv):
        ``b = D^-1 A'``, ``A D^-1 A'`` and ``J_E D^-1 A'`` (filtered only), ``R r``."""
        Rr = self.arm(state)
        if self._rate is None:
            return FrictionStep(1.0, None, Rr, None, None)
        J_E = state.J_E
        if A.shape[0] == 1:
            b = state.mass_solve(A[0])
            AbT = A.dot(b[:, None])
            jb = J_E.dot(b)[None, :]
        else:  # b' = (D^-1 A')' row by row (D symmetric)
            bt = np.array([state.mass_solve(row) for row in A])
            AbT = A.dot(bt.T)
            jb = bt.dot(J_E.T)
        return FrictionStep(self.alpha(t), self._y, Rr, AbT, jb)

    def motion_wrench(self, w: FloatArray, Pfw: FloatArray, Pi_f: Any, Rr: Any) -> FloatArray:
        """``omega_f = S omega_c`` (k,), a new array, from ``w = omega_c`` and
        ``Pfw = Pi_f omega_c``; ``Pi_f`` maps a wrench to its force-subspace part (a
        projector matrix's ``dot``), ``Rr`` the contact point in world axes (or None)."""
        x = w - Pfw  # Pi_m omega_c
        if not self._contact:
            return x
        if self._moment:
            f3 = np.zeros(3)
            f3[self._axes_lin] = x[self._lin]
            x[self._ang_rows] = np.cross(Rr, f3)[self._axes_ang]
        elif self._ang.size:
            x[self._ang_rows] = 0.0
        out: FloatArray = x - Pi_f(x)
        return out

    def six_motion_wrench(
        self, w: list[float], g: list[float], sw: float, cg: float, Rr: FloatArray | None
    ) -> tuple[float, float, float, float, float, float]:
        """:meth:`motion_wrench` of one equation on the spatial workspace (:attr:`six`), in
        Python floats: ``omega_f`` (6 floats) from ``w = omega_c`` and the workspace gradient
        ``g`` (6 floats each), ``sw = g . omega_c / (g . g)`` (so ``Pi_f omega_c = sw g``),
        ``cg = 1 / (g . g)`` and ``Rr`` (the contact point in world axes (3,), or None)."""
        g0, g1, g2, g3, g4, g5 = g
        x0, x1, x2 = w[0] - sw * g0, w[1] - sw * g1, w[2] - sw * g2  # Pi_m omega_c
        if not self._contact:
            return x0, x1, x2, w[3] - sw * g3, w[4] - sw * g4, w[5] - sw * g5
        if self._moment:  # [f_m; r x f_m]
            rx, ry, rz = Rr.tolist()  # type: ignore[union-attr]
            x3, x4, x5 = ry * x2 - rz * x1, rz * x0 - rx * x2, rx * x1 - ry * x0
        else:
            x3 = x4 = x5 = 0.0
        p = (g0 * x0 + g1 * x1 + g2 * x2 + g3 * x3 + g4 * x4 + g5 * x5) * cg
        return x0 - p * g0, x1 - p * g1, x2 - p * g2, x3 - p * g3, x4 - p * g4, x5 - p * g5

    def arm(self, state: RobotState) -> FloatArray | None:
        """``R r``, the contact point in world axes (3,), m, or None (not used)."""
        return state.rotation @ self._r if self._moment else None

    # the m = 1 step of the Python law (motionforce._row_law): its filter state as floats
    def row_filter(self, t: float) -> tuple[float, float | None]:
        """``(alpha, y_{k-1})`` of a step at ``t`` for ``m = 1`` (y None: no sample yet)."""
        y = self._y
        return self.alpha(t), None if y is None else float(y[0])

    def row_commit(self, t: float, alpha: float, lam: float) -> None:
        """Advance ``y`` (m = 1) with a successful step's ``lambda``: ``y = lambda`` on the
        first sample, then ``y + alpha (lambda - y)`` (filtered compensation only; what
        :meth:`commit` does for one equation)."""
        y = self._y
        if y is None:
            self._y = np.array([lam])
        else:
            y0 = float(y[0])
            self._y = np.array([y0 + alpha * (lam - y0)])
        self._t = t

    def shape(self, Pi_m: FloatArray, Rr: FloatArray | None) -> FloatArray:
        """``S`` (k, k): ``omega_f = S omega_c`` (``Pi_m``, or ``Pi_m [f_m; r x f_m]``)."""
        P = Pi_m
        if not self._contact:
            return P
        X = np.zeros((self._k, self._k))
        X[self._lin] = P[self._lin]
        if self._moment:
            F3 = np.zeros((3, self._k))
            F3[self._axes_lin] = P[self._lin]
            X[self._ang] = _skew(Rr)[self._axes_ang] @ F3  # type: ignore[arg-type]
        return P @ X

    @staticmethod
    def tau_term(fs: FrictionStep, A: FloatArray) -> FloatArray | None:
        """The step's ``tau_free`` term ``(1 - alpha) A' y_{k-1}`` (nv,), or None (zero)."""
        if fs.alpha >= 1.0 or fs.y is None:
            return None
        out: FloatArray = (1.0 - fs.alpha) * (A.T @ fs.y)
        return out

    def gain_term(
        self, fs: FrictionStep, J_E: FloatArray, A: FloatArray, Pi_m: FloatArray
    ) -> FloatArray:
        """The step's gain term ``J_E' S - (1 - alpha) A' L`` (nv, k)."""
        S = self.shape(Pi_m, fs.Rr)
        gain: FloatArray = J_E.T @ S
        if fs.alpha >= 1.0 or fs.AbT is None or fs.jb is None:
            return gain
        X = fs.jb @ S
        L = X / fs.AbT[0, 0] if A.shape[0] == 1 else np.linalg.solve(fs.AbT, X)
        out: FloatArray = gain - (1.0 - fs.alpha) * (A.T @ L)
        return out

    def commit(self, t: float, fs: FrictionStep, wrench: FloatArray, ms: ManifoldState) -> None:
        """Advance ``y`` after a successful step: with the step's ``lambda`` (``fs.lam``),
        else with that of the measured wrench ``wrench`` (``ms``: the step's manifold
        terms, whose ``Pi_f`` is read only then)."""
        if fs.AbT is None:
            return
        lam = fs.lam
        if lam is None:
            P = ms.Pi_f
            lam = fs.constraint_force(self.motion_wrench(wrench, P.dot(wrench), P.dot, fs.Rr))
        if lam.shape[0] == 1:
            self.row_commit(t, fs.alpha, float(lam[0]))
            return
        y = self._y
        self._y = lam if y is None else y + fs.alpha * (lam - y)
        self._t = t

    def kernel_options(self) -> tuple[int, FloatArray, float | None]:
        """``(mode, contact point (3,), force_cutoff)`` for the compiled kernel: mode 1 is
        ``"all"``, 2 ``"contact"``; ``force_cutoff`` None: not low-passed."""
        return (2 if self._contact else 1), self._r.copy(), self.options.force_cutoff


class FrictionStep:
    """The factors of :class:`MeasuredCompensation` at one step (a plain record).

    Attributes:
        alpha: the filter's ``alpha`` (1: no filtering this step).
        y: the filter state ``y_{k-1}`` (m,) the step started from, or None.
        Rr: the contact point in world axes (3,), m, or None (not used).
        AbT: ``A D^-1 A'`` (m, m), or None when not filtered; jb: ``J_E D^-1 A'``' (m, k).
        lam: ``lambda = L omega`` (m,) once the controller has computed it.
    """

    __slots__ = ("AbT", "Rr", "alpha", "jb", "lam", "y")

    def __init__(
        self,
        alpha: float,
        y: FloatArray | None,
        Rr: FloatArray | None,
        AbT: FloatArray | None,
        jb: FloatArray | None,
    ) -> None:
        self.alpha = alpha
        self.y = y
        self.Rr = Rr
        self.AbT = AbT
        self.jb = jb
        self.lam: FloatArray | None = None

    def constraint_force(self, Sw: FloatArray) -> FloatArray:
        """``lambda = (A D^-1 A')^-1 (J_E D^-1 A')' omega_f`` (m,) for ``omega_f = Sw``."""
        AbT, jb = self.AbT, self.jb
        if AbT is None or jb is None:
            raise ValueError("constraint_force needs a filtered step")
        if AbT.shape[0] == 1:
            return np.array([float(jb[0].dot(Sw)) / float(AbT[0, 0])])
        inv = inv_small(AbT)
        if inv is None:  # (A D^-1 A' is positive definite wherever A has full rank)
            return np.asarray(np.linalg.solve(AbT, jb.dot(Sw)), dtype=np.float64)
        out: FloatArray = inv.dot(jb.dot(Sw))
        return out


@contextmanager
def compensation_state(
    comp: MeasuredCompensation | None, state: CompensationState | None
) -> Iterator[None]:
    """Evaluate with ``comp`` temporarily in ``state`` (the compiled step's lazy
    ``last_output`` replays the step from the state it started from)."""
    if comp is None or state is None:
        yield
        return
    now = comp.state
    comp.state = state
    try:
        yield
    finally:
        comp.state = now
