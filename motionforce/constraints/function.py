"""A constraint from any user function ``h(placement, t)``, differentiated numerically.

The derivatives the user does not supply are computed by central finite differences
along the twist of :mod:`motionforce.constraints.base` (``p + s pdot``,
``exp(s [omega]x) R``, ``t + s``):

* ``G`` and ``h_t``: 3-point central differences (``stencil=3``, the default: 2 calls of
  ``h`` per twist direction and for time), or the 5-point stencils (``stencil=5``: steps
  ``h`` and ``2 h``, one Richardson extrapolation, 4 calls per direction);
* the drift: the 5-point stencil of the second derivative along ``(nu, 1)`` (4 calls
  besides the value).

The helpers :func:`fd_jacobian`, :func:`fd_time_derivative` and :func:`fd_drift` (the
5-point stencils, one placement at a time) differentiate
:class:`~motionforce.constraints.motion.FunctionMotion` and are the reference of
:func:`~motionforce.constraints.check.check_derivatives`.

Error of the stencils for a function varying on a length (or time) scale ``L``
(``|f^(n)| ~ |f| n! / L^n``, e.g. ``L = 1/k`` for ``sin(k x)``, the distance to the centre
for a sphere), with ``eps = 2.2e-16``:

* first derivative, 3-point, step ``h``: truncation ``h^2 |f'''| / 6 ~ (h / L)^2``
  relative to the derivative, plus round-off ``~ eps |f| / h``; the step ``2e-6`` is near
  the optimum ``eps^(1/3) L`` for ``L`` of 0.1-1 m, where the error is ``~ 1e-10``;
* first derivative, 5-point, step ``h``: truncation ``h^4 |f^(5)| / 30 ~ 4 (h / L)^4``
  relative, plus round-off ``~ 1.5 eps |f| / h``;
* second derivative, 5-point, step ``h``: truncation ``h^4 |f^(6)| / 90 ~ 4 (h / L)^4``
  relative, plus round-off ``~ 5 eps |f| / h^2``.

Hence the defaults: ``2e-6`` for ``G`` and ``h_t`` with the 3-point stencil (``1e-4`` with
the 5-point one) and ``1e-3`` for the drift (whose round-off grows as ``1 / h^2``).

Speed: a :class:`FunctionConstraint` precomputes its perturbations (the rotations
``exp(+-h [e_j]x)`` are constant), builds each perturbed placement with one or two
Pinocchio calls (a copy or a product, then the translation) and no numpy product, checks each
output with a cheap type-and-shape test (the full check, and its message, only when the
test fails) and the finiteness of all outputs at once. What is left is the user's
function: 17 calls per :meth:`~FunctionConstraint.evaluate` for a stationary surface and
19 for a moving one with the default stencil (29 and 33 with ``stencil=5``).

Under a compiled controller (``docs/compiled-kernel.md``) the kernel does all of this in
C++ (``motionforce/_ext/fd.hpp``): it builds the same samples (a fresh
:class:`pinocchio.SE3` for each perturbed placement), calls ``h`` (and the derivatives
supplied) directly, and combines them with the same weights. The combinations here add
the weighted samples one by one in the stencil's order (no matrix product), and the
drift's speed is summed in index order, so that the kernel, doing the same operations in
the same order, gets the same numbers up to round-off (1e-15 relative; about 1e-10 where
``h`` reads the rotation: the same rotation products, compiled in the kernel and in the
``pin`` wheel, differ in the last bits, which the drift's second difference amplifies).
An output the kernel does not read (anything but a float64 array of shape ``(m,)``, or a
float when ``m = 1``), a non-finite value or an exception make it decline the step:
:meth:`~FunctionConstraint.evaluate` then runs and reports the error, with its message.
The read-only properties :attr:`~FunctionConstraint.function`,
:attr:`~FunctionConstraint.stencil_offsets`, :attr:`~FunctionConstraint.stencil_weights`
and :attr:`~FunctionConstraint.stencil_rotations` are what the kernel reads.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import all_finite, as_scalar, as_vector
from ..errors import ConstraintError, ConstraintOutputError
from .base import Constraint, ConstraintTerms, FloatArray

__all__ = ["FunctionConstraint"]

#: Default step of the 5-point first derivatives (G, h_t; ``stencil=5`` and the reference
#: of check_derivatives): metres for translations, radians for rotations, seconds for time.
DEFAULT_STEP = 1e-4
#: Default step of the 3-point first derivatives (FunctionConstraint's default stencil).
DEFAULT_STEP_3POINT = 2e-6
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
#: 3-point central stencil of the first derivative: rows (offset / h, weight of f in h f').
STENCIL3: tuple[tuple[float, float], ...] = ((-1.0, -0.5), (1.0, 0.5))

_F64 = np.dtype(np.float64)

ValueFn = Callable[[pin.SE3, float], FloatArray]
Point = tuple[pin.SE3, float]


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


def speed_squared(nu: FloatArray, stationary: bool) -> float:
    """``|(pdot, omega, 1)|^2`` (``|(pdot, omega)|^2`` if ``stationary``) of the drift's
    step, summed in index order (as the compiled kernel does, bit for bit)."""
    a, b, c, d, e, f = nu.tolist()
    return a * a + b * b + c * c + d * d + e * e + f * f + (0.0 if stationary else 1.0)


def positive_step(step: Any, name: str) -> float:
    """``step`` as a positive float, or :class:`ConstraintError` naming ``name``."""
    h = as_scalar(step, name)
    if h <= 0.0:
        raise ConstraintError(
            f"{name} must be > 0 (m, rad and s of the finite differences), got {h!r}. "
            "Pass a small positive step, e.g. 1e-6, or omit it for the default."
        )
    return h


def parse_unilateral(
    unilateral: bool | Sequence[bool] | None, m: int, owner: str
) -> tuple[bool, ...]:
    """Per-row surface flags from one bool, ``m`` bools or None (all True), or raise.

    ``owner`` names the class in the message of the :class:`ConstraintError`.
    """
    if unilateral is None:
        return (True,) * m
    if isinstance(unilateral, (bool, np.bool_)):
        return (bool(unilateral),) * m
    try:
        flags = tuple(unilateral)
    except TypeError:
        flags = ()
    if len(flags) != m or not all(isinstance(f, (bool, np.bool_)) for f in flags):
        raise ConstraintError(
            f"{owner} unilateral must be one bool or {m} bools (one per equation: True for "
            f"a surface row), got {unilateral!r}. Pass e.g. unilateral=True, or None for the "
            "default."
        )
    return tuple(bool(f) for f in flags)


def _describe(fn: Any) -> str:
    name = getattr(fn, "__name__", None)
    return str(name) if name else repr(fn)


class FunctionConstraint(Constraint):
    """A constraint ``h(placement, t) = 0`` given by a user function (eqns 3.1, 3.1').

    Args:
        h: ``h(placement, t) -> array (m,)``: ``placement`` a :class:`pinocchio.SE3`
            (end-effector in the world frame, m), ``t`` in s. A scalar is accepted for
            ``m = 1``. Surface rows must be positive in free space (see
            :mod:`motionforce.constraints.base`). ``h`` gets a fresh copy of the placement
            at each finite-difference sample, so it may keep it.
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
        stencil: the finite differences of ``G`` and ``h_t``: 3 (central differences, 2
            calls of ``h`` per direction, the default) or 5 (the 5-point stencils, 4 calls
            per direction, for surfaces with features of a centimetre or less).
        step: the step of ``G`` and ``h_t`` (m, rad, s); default 2e-6 with ``stencil=3``,
            1e-4 with ``stencil=5``.
        drift_step: the step of the drift (m, rad, s), default 1e-3; along the twist the
            parameter step is ``drift_step / |(pdot, omega, 1)|``, so the placement moves
            by at most ``drift_step`` (m or rad) and time by at most ``drift_step`` (s).
        name: the name used in error messages (default: the function's ``__name__``).

    Accuracy of the numerical derivatives (see the module docstring for the error model),
    relative to ``max(1, |exact|)``, for values of order 1 and a surface varying on a
    length scale ``L`` (``1/k`` of a sine floor ``a sin(k x)``; time scales likewise in
    seconds), with the default steps:

    ==================  ==============  ==============  ==============
    ``L``               1 cm            2 cm            5 cm and more
    ==================  ==============  ==============  ==============
    G, h_t (stencil 3)  ``~ 1e-8``      ``~ 2e-9``      ``~ 3e-10``
    G, h_t (stencil 5)  ``~ 1e-9``      ``~ 1e-10``     ``~ 1e-12``
    drift               ``~ 1e-6``      ``~ 1e-7``      ``~ 1e-8``
    ==================  ==============  ==============  ==============

    The tests hold an ellipsoid (semi-axes 0.3-0.5 m) and a sine floor (``k = 10``
    rad/m) to ``1e-9`` for ``G``, ``h_t`` and ``1e-7`` for the drift. For finer features
    pass ``stencil=5``, smaller steps, or exact derivatives
    (:class:`~motionforce.constraints.symbolic.SymbolicConstraint`).

    Cost: one call of ``h`` for the value, 12 for ``G`` (24 with ``stencil=5``), 2 for
    ``h_t`` (4) and 4 for the drift: 19 calls per :meth:`evaluate` when nothing is supplied
    (33), 17 for a stationary surface (29).

    Raises:
        ConstraintError: bad ``m``, ``unilateral``, ``stencil``, steps, a non-callable
            function, or ``time_derivative`` given with ``stationary=True``.
        ConstraintOutputError: (at evaluation) a user function returned the wrong shape or
            a NaN/inf; the message names the function, the shape got and expected, and the
            placement (the perturbed one, for a finite-difference sample).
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
        stencil: int = 3,
        step: float | None = None,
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
        if isinstance(stencil, bool) or stencil not in (3, 5):
            raise ConstraintError(
                f"FunctionConstraint stencil must be 3 or 5 (points of the central differences "
                f"of G and h_t), got {stencil!r}. Pass stencil=3 (the default) or stencil=5 for "
                "higher accuracy at twice the calls."
            )
        self._m = int(m)
        self._shape = (self._m,)
        self._name = name if name is not None else _describe(h)
        self._label = f"FunctionConstraint h ({self._name})"
        self._h = h
        self._user_jacobian = jacobian
        self._user_time_derivative = time_derivative
        self._user_drift = drift
        self._stationary = bool(stationary)
        self._unilateral = parse_unilateral(unilateral, self._m, "FunctionConstraint")
        self._stencil = int(stencil)
        default = DEFAULT_STEP_3POINT if self._stencil == 3 else DEFAULT_STEP
        self._step = default if step is None else positive_step(step, "FunctionConstraint step")
        self._drift_step = positive_step(drift_step, "FunctionConstraint drift_step")
        self._precompute()

    def _precompute(self) -> None:
        """The constant parts of the perturbations: offsets, rotations and weights."""
        first = STENCIL3 if self._stencil == 3 else tuple((k, c) for k, c, _ in STENCIL)
        offsets = [k * self._step for k, _ in first]
        n = len(first)
        dp = np.zeros((3 * n, 3))
        rotations: list[pin.SE3] = []  # exp(off [e_j]x) as pure rotations, for E * placement
        for j in range(3):
            for i, off in enumerate(offsets):
                dp[j * n + i, j] = off
                twist = np.zeros(6)
                twist[3 + j] = off
                rotations.append(pin.exp6(twist))
        self._dp, self._rotations = dp, tuple(rotations)
        self._offsets = tuple(offsets)
        self._weights = tuple(c / self._step for _, c in first)

    @property
    def name(self) -> str:
        """The name used in error messages."""
        return self._name

    @property
    def stencil(self) -> int:
        """The points of the central differences of ``G`` and ``h_t`` (3 or 5)."""
        return self._stencil

    @property
    def step(self) -> float:
        """The finite-difference step of ``G`` and ``h_t`` (m, rad, s)."""
        return self._step

    @property
    def drift_step(self) -> float:
        """The finite-difference step of the drift (m, rad, s)."""
        return self._drift_step

    @property
    def function(self) -> Callable[[pin.SE3, float], Any]:
        """The user's ``h(placement, t)``."""
        return self._h

    @property
    def jacobian_function(self) -> Callable[[pin.SE3, float], Any] | None:
        """The user's ``jacobian(placement, t)``, or None (finite differences)."""
        return self._user_jacobian

    @property
    def time_derivative_function(self) -> Callable[[pin.SE3, float], Any] | None:
        """The user's ``time_derivative(placement, t)``, or None (finite differences)."""
        return self._user_time_derivative

    @property
    def drift_function(self) -> Callable[[pin.SE3, float, FloatArray], Any] | None:
        """The user's ``drift(placement, t, twist)``, or None (finite differences)."""
        return self._user_drift

    @property
    def stencil_offsets(self) -> tuple[float, ...]:
        """The offsets of the first-derivative stencil (m, rad or s): ``k step`` for the
        stencil's points ``k`` (``-1, 1``, or ``-2, -1, 1, 2`` with ``stencil=5``)."""
        return self._offsets

    @property
    def stencil_weights(self) -> tuple[float, ...]:
        """The weights of the samples at :attr:`stencil_offsets` in ``G`` and ``h_t``
        (``c / step``, 1/m, 1/rad, 1/s)."""
        return self._weights

    @property
    def stencil_rotations(self) -> FloatArray:
        """The rotations ``exp(off [e_j]x)`` of the samples of ``G``'s angular columns,
        shape (3 n, 3, 3) in the order ``j`` (axis) major, offset minor; a sample is
        ``(E R, p)`` for the placement ``(R, p)``."""
        return np.array([E.rotation for E in self._rotations])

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

    # ---------------------------------------------------------------- sampling h
    def _value(self, placement: pin.SE3, t: float) -> FloatArray:
        v = self._h(placement, t)
        if type(v) is np.ndarray and v.dtype is _F64 and v.shape == self._shape:
            if all_finite(v):  # the fast path; the full check (and message) otherwise
                return v.copy()  # h may return the same array (mutated) at every call
        elif self._m == 1 and isinstance(v, float) and math.isfinite(v):
            return np.array([v])
        value = checked_output(v, self._shape, self._label, self._where(placement, t))
        return value.copy() if value is v else value

    def _sample(self, points: list[Point]) -> FloatArray:
        """``h`` at each ``(placement, t)``, rows of an array (n, m); checked, finite."""
        h, shape = self._h, self._shape
        if self._m == 1:  # one equation: collect floats (copies), one array at the end
            values: list[float] = []
            for X, t in points:
                v = h(X, t)
                if type(v) is np.ndarray and v.dtype is _F64 and v.shape == shape:
                    values.append(v[0])
                elif isinstance(v, float):
                    values.append(v)
                else:
                    values.append(checked_output(v, shape, self._label, self._where(X, t))[0])
            F = np.array(values).reshape(-1, 1)
        else:  # copied row by row: h may return the same (mutated) array each time
            F = np.empty((len(points), self._m))
            for i, (X, t) in enumerate(points):
                v = h(X, t)
                if type(v) is np.ndarray and v.dtype is _F64 and v.shape == shape:
                    F[i] = v
                else:
                    F[i] = checked_output(v, shape, self._label, self._where(X, t))
        if not all_finite(F):
            bad = int(np.argwhere(~np.isfinite(F))[0, 0])
            X, t = points[bad]
            checked_output(F[bad], shape, self._label, self._where(X, t))  # raises
        return F

    def _jacobian_points(self, placement: pin.SE3, t: float) -> list[Point]:
        """The placements moved along each unit twist by the stencil's offsets."""
        points: list[Point] = []
        for p in placement.translation + self._dp:
            X = placement.copy()
            X.translation = p
            points.append((X, t))
        p = placement.translation
        for E in self._rotations:
            X = E * placement  # rotation E R (and translation E p, reset to p)
            X.translation = p
            points.append((X, t))
        return points

    def _time_points(self, placement: pin.SE3, t: float) -> list[Point]:
        return [(placement, t + off) for off in self._offsets]

    def _drift_points(
        self, placement: pin.SE3, t: float, nu: FloatArray
    ) -> tuple[list[Point], float]:
        """The 4 samples along ``(nu, 1)`` (``(nu, 0)`` if stationary) and the step in ``s``.

        The step is ``drift_step / |(pdot, omega, 1)|`` (see :func:`fd_drift`); no samples
        when that speed is zero (then the drift is zero).
        """
        speed2 = speed_squared(nu, self._stationary)
        if speed2 == 0.0:
            return [], 0.0
        hs = self._drift_step / math.sqrt(speed2)
        twist = np.zeros(6)
        twist[3:] = hs * nu[3:]
        E1 = pin.exp6(twist)  # the pure rotation exp(hs [omega]x), and its square
        E2 = E1 * E1
        # E^-1 chi and E chi: rotations exp(s [omega]x) R at the offsets -2, -1, 1, 2 of STENCIL
        rotated = (E2.actInv(placement), E1.actInv(placement), E1 * placement, E2 * placement)
        dt = 0.0 if self._stationary else 1.0
        p, v = placement.translation, nu[:3]
        points: list[Point] = []
        for (k, _, _), X in zip(STENCIL, rotated, strict=True):
            s = k * hs
            X.translation = p + s * v
            points.append((X, t + dt * s))
        return points, hs

    # ---------------------------------------------------------------- the terms
    # The combinations add the weighted samples one by one in the stencil's order
    # (elementwise, no matrix product), so that the compiled kernel (_ext/fd.hpp), which
    # does the same operations in the same order, gets the same numbers up to round-off.
    def _fd_jacobian(self, F: FloatArray) -> FloatArray:
        w = self._weights
        F3 = F.reshape(6, len(w), self._m)  # rows (column of G, stencil point)
        acc = F3[:, 0] * w[0]
        for i in range(1, len(w)):
            acc += F3[:, i] * w[i]
        G: FloatArray = acc.T
        return G

    def _fd_time_derivative(self, F: FloatArray) -> FloatArray:
        w = self._weights
        acc: FloatArray = F[0] * w[0]
        for i in range(1, len(w)):
            acc += F[i] * w[i]
        return acc

    @staticmethod
    def _fd_drift(F: FloatArray, h0: FloatArray, hs: float) -> FloatArray:
        acc: FloatArray = h0 * D2_CENTER
        for i, (_, _, c) in enumerate(STENCIL):
            acc += F[i] * c
        acc /= hs * hs
        return acc

    def _user_output(
        self, value: Any, shape: tuple[int, ...], what: str, where: Point
    ) -> FloatArray:
        return checked_output(
            value, shape, f"FunctionConstraint {what} of {self._name}", self._where(*where)
        )

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        return self._value(placement, t)

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        if self._user_jacobian is not None:
            return self._user_output(
                self._user_jacobian(placement, t), (self._m, 6), "jacobian", (placement, t)
            )
        return self._fd_jacobian(self._sample(self._jacobian_points(placement, t)))

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        if self._stationary:
            return np.zeros(self._m)
        if self._user_time_derivative is not None:
            return self._user_output(
                self._user_time_derivative(placement, t), (self._m,), "time_derivative",
                (placement, t),
            )  # fmt: skip
        return self._fd_time_derivative(self._sample(self._time_points(placement, t)))

    def _drift(
        self, placement: pin.SE3, t: float, nu: FloatArray, h0: FloatArray | None
    ) -> FloatArray:
        if self._user_drift is not None:
            return self._user_output(
                self._user_drift(placement, t, nu), (self._m,), "drift", (placement, t)
            )
        points, hs = self._drift_points(placement, t, nu)
        if not points:
            return np.zeros(self._m)
        if h0 is None:
            h0 = self._value(placement, t)
        return self._fd_drift(self._sample(points), h0, hs)

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return self._drift(placement, t, as_vector(twist, 6, "twist"), None)

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        nu = as_vector(twist, 6, "twist")
        h0 = self._value(placement, t)
        fd_G = self._user_jacobian is None
        fd_t = not self._stationary and self._user_time_derivative is None
        fd_drift = self._user_drift is None
        if not (fd_G or fd_t or fd_drift):
            return ConstraintTerms(
                h=h0,
                G=self.jacobian(placement, t),
                h_t=self.time_derivative(placement, t),
                drift=self._drift(placement, t, nu, h0),
            )
        # one batch of samples for every numerical term: [G; h_t; drift] rows of F
        points = self._jacobian_points(placement, t) if fd_G else []
        n_G = len(points)
        if fd_t:
            points += self._time_points(placement, t)
        n_t = len(points)
        drift_points, hs = self._drift_points(placement, t, nu) if fd_drift else ([], 0.0)
        points += drift_points
        F = self._sample(points) if points else np.empty((0, self._m))
        G = self._fd_jacobian(F[:n_G]) if fd_G else self.jacobian(placement, t)
        h_t = self._fd_time_derivative(F[n_G:n_t]) if fd_t else self.time_derivative(placement, t)
        if not fd_drift:
            drift = self._drift(placement, t, nu, h0)
        elif drift_points:
            drift = self._fd_drift(F[n_t:], h0, hs)
        else:
            drift = np.zeros(self._m)
        return ConstraintTerms(h=h0, G=G, h_t=h_t, drift=drift)

    def __repr__(self) -> str:
        return f"FunctionConstraint({self._name}, m={self._m}, stationary={self._stationary})"
