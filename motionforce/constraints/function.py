"""A constraint from any user function ``h(placement, t)``, differentiated numerically.

The derivatives the user does not supply are computed by central finite differences
along the twist of :mod:`motionforce.constraints.base` (``p + s pdot``,
``exp(s [omega]x) R``, ``t + s``), Richardson-extrapolated once (steps ``h`` and
``2 h``, i.e. the 5-point stencils, error ``O(h^4)``). The same helpers differentiate
:class:`~motionforce.constraints.motion.FunctionMotion` and serve
:func:`~motionforce.constraints.check.check_derivatives`.

Error of the 5-point stencils for a function varying on a length (or time) scale ``L``
(``|f^(n)| ~ |f| n! / L^n``, e.g. ``L = 1/k`` for ``sin(k x)``, the distance to the centre
for a sphere), with ``eps = 2.2e-16``:

* first derivative, step ``h``: truncation ``h^4 |f^(5)| / 30 ~ 4 (h / L)^4`` relative to
  the derivative, plus round-off ``~ 1.5 eps |f| / h``;
* second derivative, step ``h``: truncation ``h^4 |f^(6)| / 90 ~ 4 (h / L)^4`` relative,
  plus round-off ``~ 5 eps |f| / h^2``.

Hence the two defaults: ``1e-4`` for ``G`` and ``h_t``, ``1e-3`` for the drift (whose
round-off grows as ``1 / h^2``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import as_scalar, as_vector
from ..errors import ConstraintError, ConstraintOutputError
from .base import Constraint, ConstraintTerms, FloatArray

__all__ = ["FunctionConstraint"]

#: Default step of the first derivatives (G, h_t): metres for translations, radians for
#: rotations, seconds for time.
DEFAULT_STEP = 1e-4
#: Default step of the drift (second derivative along the twist), same units.
DEFAULT_DRIFT_STEP = 1e-3

#: 5-point stencils at offsets -2h, -h, h, 2h (one Richardson extrapolation of the 3-point
#: central differences): rows (offset / h, weight of f in h f', weight in h^2 f'').
STENCIL: tuple[tuple[float, float, float], ...] = (
    (-2.0, 1.0 / 12.0, -1.0 / 12.0),
    (-1.0, -8.0 / 12.0, 16.0 / 12.0),
    (1.0, 8.0 / 12.0, 16.0 / 12.0),
    (2.0, -1.0 / 12.0, -1.0 / 12.0),
)
#: Weight of f(0) in h^2 f'' (it has none in h f').
D2_CENTER = -30.0 / 12.0

ValueFn = Callable[[pin.SE3, float], FloatArray]


def checked_output(
    value: Any, shape: tuple[int, ...], what: str, where: Callable[[], str] | None = None
) -> FloatArray:
    """``value`` as a finite float array of ``shape``, or :class:`ConstraintOutputError`.

    A scalar is accepted for shape ``(1,)``, and a 6-vector for shape ``(1, 6)``.
    ``what`` names the function in the message; ``where()``, called only to build an error
    message, describes the point it was called at.
    """

    def at() -> str:
        return f" {where()}" if where is not None else ""

    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise ConstraintOutputError(
            f"{what} must return a numeric array of shape {shape}; got {value!r:.120}{at()} "
            f"({exc}). Return a flat list or numpy array of numbers (no ragged or nested "
            "lists of different lengths)."
        ) from None
    if raw.dtype.kind not in "iuf":
        raise ConstraintOutputError(
            f"{what} must return a real numeric array of shape {shape}; got {value!r:.120} "
            f"(dtype {raw.dtype}){at()}. Return int or float values (no strings, complex "
            "numbers, booleans or None)."
        )
    arr = np.asarray(raw, dtype=np.float64)
    if arr.shape != shape:
        if arr.size == 1 and shape == (1,):
            arr = arr.reshape(1)
        elif arr.shape == (6,) and shape == (1, 6):
            arr = arr.reshape(1, 6)
        else:
            raise ConstraintOutputError(
                f"{what} returned an array of shape {arr.shape}{at()}, expected shape {shape}; "
                "return one entry per constraint equation (and 6 columns [pdot; omega] for "
                "a Jacobian)."
            )
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        index = bad[0] if len(bad) == 1 else bad
        raise ConstraintOutputError(
            f"{what} returned a non-finite value ({arr[bad]!r} at index {index}){at()}; "
            "it must return finite numbers (is the placement outside the function's domain?)."
        )
    return arr


def moved(placement: pin.SE3, twist: FloatArray, s: float) -> pin.SE3:
    """The placement after ``s`` along ``twist``: ``(exp(s [omega]x) R, p + s pdot)``."""
    return pin.SE3(
        pin.exp3(s * twist[3:]) @ placement.rotation, placement.translation + s * twist[:3]
    )


def fd_jacobian(fun: ValueFn, placement: pin.SE3, t: float, m: int, step: float) -> FloatArray:
    """``dh/dchi`` (m x 6) by 5-point central differences (24 calls of ``fun``)."""
    G = np.empty((m, 6))
    e = np.zeros(6)
    for j in range(6):
        e[j] = 1.0
        col = np.zeros(m)
        for k, c, _ in STENCIL:
            col += c * fun(moved(placement, e, k * step), t)
        G[:, j] = col / step
        e[j] = 0.0
    return G


def fd_time_derivative(
    fun: ValueFn, placement: pin.SE3, t: float, m: int, step: float
) -> FloatArray:
    """``dh/dt`` (m) at fixed placement by 5-point central differences (4 calls)."""
    d = np.zeros(m)
    for k, c, _ in STENCIL:
        d += c * fun(placement, t + k * step)
    result: FloatArray = d / step
    return result


def fd_drift(
    fun: ValueFn,
    placement: pin.SE3,
    t: float,
    twist: FloatArray,
    step: float,
    *,
    h0: FloatArray | None = None,
    stationary: bool = False,
) -> FloatArray:
    """``d^2/ds^2 h(p + s pdot, exp(s [omega]x) R, t + s)`` at 0 by the 5-point stencil.

    The step in ``s`` is ``step / |(pdot, omega, 1)|`` so that the placement moves by at
    most ``step`` (m or rad) and time by at most ``step`` (s); with ``stationary`` the time
    is held fixed. ``h0`` is ``fun(placement, t)`` if already known. 4 or 5 calls.
    """
    speed2 = float(twist @ twist) + (0.0 if stationary else 1.0)
    if h0 is None:
        h0 = fun(placement, t)
    if speed2 == 0.0:
        return np.zeros_like(h0)
    hs = step / math.sqrt(speed2)
    dt = 0.0 if stationary else 1.0
    d = D2_CENTER * h0
    for k, _, c in STENCIL:
        s = k * hs
        d = d + c * fun(moved(placement, twist, s), t + dt * s)
    result: FloatArray = d / (hs * hs)
    return result


def positive_step(step: Any, name: str) -> float:
    """``step`` as a positive float, or :class:`ConstraintError` naming ``name``."""
    h = as_scalar(step, name)
    if h <= 0.0:
        raise ConstraintError(
            f"{name} must be > 0 (m, rad and s of the finite differences), got {h!r}. "
            "Pass a small positive step, e.g. 1e-6, or omit it for the default."
        )
    return h


def _describe(fn: Any) -> str:
    name = getattr(fn, "__name__", None)
    return str(name) if name else repr(fn)


class FunctionConstraint(Constraint):
    """A constraint ``h(placement, t) = 0`` given by a user function (eqns 3.1, 3.1').

    Args:
        h: ``h(placement, t) -> array (m,)``: ``placement`` a :class:`pinocchio.SE3`
            (end-effector in the world frame, m), ``t`` in s. A scalar is accepted for
            ``m = 1``. Surface rows must be positive in free space (see
            :mod:`motionforce.constraints.base`).
        m: the number of equations, a positive int.
        jacobian: optional ``(placement, t) -> (m, 6)``, ``dh/dchi`` w.r.t. the
            ``LOCAL_WORLD_ALIGNED`` twist ``[pdot; omega]`` (world axes).
        time_derivative: optional ``(placement, t) -> (m,)``, the partial ``dh/dt``.
        drift: optional ``(placement, t, twist) -> (m,)``, see
            :meth:`Constraint.drift <motionforce.constraints.base.Constraint.drift>`.
        stationary: True when ``h`` does not depend on ``t`` (then ``h_t = 0`` and the
            numerical drift holds ``t`` fixed).
        unilateral: per-row surface flags (a sequence of m bools, or one bool for all);
            default all True.
        step: the step of ``G`` and ``h_t`` (m, rad, s), default 1e-4.
        drift_step: the step of the drift (m, rad, s), default 1e-3; along the twist the
            parameter step is ``drift_step / |(pdot, omega, 1)|``, so the placement moves
            by at most ``drift_step`` (m or rad) and time by at most ``drift_step`` (s).
        name: the name used in error messages (default: the function's ``__name__``).

    Accuracy of the numerical derivatives (5-point central differences; see the module
    docstring for the error model), relative to ``max(1, |exact|)``, for values of order
    1 and a surface varying on a length scale ``L`` (``1/k`` of a sine floor
    ``a sin(k x)``; time scales likewise in seconds), with the default steps:

    ========  ==============  ==============  ==============
    ``L``     1 cm            2 cm            5 cm and more
    ========  ==============  ==============  ==============
    G, h_t    ``~ 1e-9``      ``~ 1e-10``     ``~ 1e-12``
    drift     ``~ 1e-6``      ``~ 1e-7``      ``~ 1e-8``
    ========  ==============  ==============  ==============

    The tests hold an ellipsoid (semi-axes 0.3-0.5 m) and a sine floor (``k = 10``
    rad/m) to ``1e-9`` for ``G``, ``h_t`` and ``1e-7`` for the drift. For finer features
    pass smaller steps or analytic derivatives.

    Cost: one call of ``h`` for the value, 24 for ``G``, 4 for ``h_t`` and 4 for the drift:
    33 calls per :meth:`evaluate` when nothing is supplied.

    Raises:
        ConstraintError: bad ``m``, ``unilateral``, steps, a non-callable function, or
            ``time_derivative`` given with ``stationary=True``.
        ConstraintOutputError: (at evaluation) a user function returned the wrong shape or
            a NaN/inf; the message names the function, the shape got and expected.
    """

    def __init__(
        self,
        h: Callable[[pin.SE3, float], Any],
        m: int,
        *,
        jacobian: Callable[[pin.SE3, float], Any] | None = None,
        time_derivative: Callable[[pin.SE3, float], Any] | None = None,
        drift: Callable[[pin.SE3, float, FloatArray], Any] | None = None,
        stationary: bool = False,
        unilateral: bool | Sequence[bool] | None = None,
        step: float = DEFAULT_STEP,
        drift_step: float = DEFAULT_DRIFT_STEP,
        name: str | None = None,
    ) -> None:
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
            raise ConstraintError(
                f"FunctionConstraint m (number of equations) must be a positive int, got {m!r}. "
                "Pass the length of the vector h returns, e.g. m=1 for one surface."
            )
        for label, fn in (
            ("h", h),
            ("jacobian", jacobian),
            ("time_derivative", time_derivative),
            ("drift", drift),
        ):
            if fn is not None and not callable(fn):
                raise ConstraintError(
                    f"FunctionConstraint {label} must be a callable, got {type(fn).__name__} "
                    f"({fn!r:.80}). Pass a function (e.g. a def or a lambda) taking the "
                    "placement (pinocchio.SE3) and t, or None to use finite differences."
                )
        if stationary and time_derivative is not None:
            raise ConstraintError(
                "FunctionConstraint got a time_derivative with stationary=True, which says h "
                "does not depend on time; drop one of the two."
            )
        self._m = int(m)
        self._name = name if name is not None else _describe(h)
        self._h = h
        self._user_jacobian = jacobian
        self._user_time_derivative = time_derivative
        self._user_drift = drift
        self._stationary = bool(stationary)
        self._unilateral = self._parse_unilateral(unilateral)
        self._step = positive_step(step, "FunctionConstraint step")
        self._drift_step = positive_step(drift_step, "FunctionConstraint drift_step")

    def _parse_unilateral(self, unilateral: bool | Sequence[bool] | None) -> tuple[bool, ...]:
        if unilateral is None:
            return (True,) * self._m
        if isinstance(unilateral, (bool, np.bool_)):
            return (bool(unilateral),) * self._m
        flags = tuple(unilateral)
        if len(flags) != self._m or not all(isinstance(f, (bool, np.bool_)) for f in flags):
            raise ConstraintError(
                f"FunctionConstraint unilateral must be one bool or {self._m} bools (one per "
                f"equation: True for a surface row), got {unilateral!r}. Pass e.g. "
                f"unilateral=True, or None for the default."
            )
        return tuple(bool(f) for f in flags)

    @property
    def name(self) -> str:
        """The name used in error messages."""
        return self._name

    @property
    def step(self) -> float:
        """The finite-difference step of ``G`` and ``h_t`` (m, rad, s)."""
        return self._step

    @property
    def drift_step(self) -> float:
        """The finite-difference step of the drift (m, rad, s)."""
        return self._drift_step

    @property
    def dim(self) -> int:
        return self._m

    @property
    def unilateral(self) -> tuple[bool, ...]:
        return self._unilateral

    @property
    def is_stationary(self) -> bool:
        return self._stationary

    @staticmethod
    def _where(placement: pin.SE3, t: float) -> Callable[[], str]:
        return lambda: f"at translation {np.asarray(placement.translation).tolist()}, t={t!r}"

    def _value(self, placement: pin.SE3, t: float) -> FloatArray:
        return checked_output(
            self._h(placement, t),
            (self._m,),
            f"FunctionConstraint h ({self._name})",
            self._where(placement, t),
        )

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._value(placement, t)

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        if self._user_jacobian is not None:
            return checked_output(
                self._user_jacobian(placement, t),
                (self._m, 6),
                f"FunctionConstraint jacobian of {self._name}",
                self._where(placement, t),
            )
        return fd_jacobian(self._value, placement, t, self._m, self._step)

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        if self._stationary:
            return np.zeros(self._m)
        if self._user_time_derivative is not None:
            return checked_output(
                self._user_time_derivative(placement, t),
                (self._m,),
                f"FunctionConstraint time_derivative of {self._name}",
                self._where(placement, t),
            )
        return fd_time_derivative(self._value, placement, t, self._m, self._step)

    def _drift(
        self, placement: pin.SE3, t: float, twist: FloatArray, h0: FloatArray | None
    ) -> FloatArray:
        nu = as_vector(twist, 6, "twist")
        if self._user_drift is not None:
            return checked_output(
                self._user_drift(placement, t, nu),
                (self._m,),
                f"FunctionConstraint drift of {self._name}",
                self._where(placement, t),
            )
        return fd_drift(
            self._value, placement, t, nu, self._drift_step, h0=h0, stationary=self._stationary
        )

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return self._drift(placement, t, twist, None)

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        h0 = self._value(placement, t)
        return ConstraintTerms(
            h=h0,
            G=self.jacobian(placement, t),
            h_t=self.time_derivative(placement, t),
            drift=self._drift(placement, t, twist, h0),
        )

    def __repr__(self) -> str:
        return f"FunctionConstraint({self._name}, m={self._m}, stationary={self._stationary})"
