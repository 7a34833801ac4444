"""Input checks shared by the package (internal): every public boundary validates here.

The rules (README, "Bad input"):

* a real number is an ``int``, ``float`` or numpy real scalar; ``str``, ``bool``,
  ``complex`` and ``None`` are rejected (``float("0.001")`` or ``True == 1.0`` would
  otherwise slip through), and so are NaN and inf;
* an array has a real numeric dtype (integers or floats: strings, complex, booleans and
  ragged or object arrays are rejected), exactly the expected shape, and finite entries.

Each helper takes the exception class to raise (``error=``), so that a reference raises
:class:`~motionforce.errors.InvalidReferenceError`, a gain :class:`GainError`, and so on;
the default is :class:`ShapeError` for a wrong type or shape and :class:`NonFiniteError`
for NaN or inf. Every message names the value, what was expected and how to fix it.

The fast paths (a float, a float64 array of the right shape) cost a few hundred
nanoseconds, so the control loop can call them every step.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import MotionForceError, NonFiniteError, ShapeError

FloatArray = npt.NDArray[np.float64]

_REAL_KINDS = ("i", "u", "f")
_F64 = np.dtype(np.float64)


def all_finite(arr: FloatArray) -> bool:
    """True when every entry of the float array ``arr`` is finite; overflow-safe and fast.

    Small arrays (the control loop's vectors) are summed as Python floats, which overflow
    to inf silently (numpy's sum would warn): the sum of finite entries is finite unless it
    overflows (entries adding past 1e308), and only then is the array scanned entry by
    entry, so a huge but finite array is never reported as non-finite.
    """
    if arr.size <= 64 and math.isfinite(
        sum(arr.tolist() if arr.ndim == 1 else arr.ravel().tolist())
    ):
        return True
    return bool(np.isfinite(arr).all())


def both_finite(a: FloatArray, b: FloatArray) -> bool:
    """``all_finite(a) and all_finite(b)`` for two float vectors, with one sum of both in
    the common case (the same overflow rule: a sum past 1e308 gets the entry-wise scan)."""
    if math.isfinite(sum(a.tolist()) + sum(b.tolist())):
        return True
    return all_finite(a) and all_finite(b)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def as_real(
    value: Any,
    name: str,
    *,
    error: type[MotionForceError] | None = None,
    hint: str = "",
    expected: str = "",
) -> float:
    """Return ``value`` as a finite float or raise (``str``, ``bool``, ``complex``, ``None``
    and NaN/inf are rejected).

    ``expected`` describes the value (e.g. ``"(the end time in seconds)"``) and ``hint``
    is the fix; both go into the message.
    """
    if type(value) is float and math.isfinite(value):  # fast path for the control loop
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in _REAL_KINDS:
            value = value.item()
        else:
            raise (error or ShapeError)(
                f"{name} must be a real number {expected or '(int or float)'}, got "
                f"{_short(value)} of type {type(value).__name__}."
                + (f" {hint}" if hint else " Pass a plain number, e.g. 0.5.")
            )
    x = float(value)
    if not math.isfinite(x):
        raise (error or NonFiniteError)(
            f"{name} must be a finite number{(' ' + expected) if expected else ''}, got {x!r}."
            + (f" {hint}" if hint else " Replace the NaN or inf by a finite value.")
        )
    return x


# the historical name: every real number of the package goes through the same rules
as_scalar = as_real


def as_positive(
    value: Any,
    name: str,
    *,
    error: type[MotionForceError] | None = None,
    allow_zero: bool = False,
    unit: str = "",
    what: str = "",
    example: str = "",
    hint: str = "",
) -> float:
    """A finite real ``> 0`` (``>= 0`` with ``allow_zero``) or raise ``error``.

    ``what`` says what the value is (``"the integration step in seconds"``), ``example`` a
    good value (``"1e-3"``, the message then says ``Pass ... e.g. name=1e-3``); ``hint``
    replaces that fix.
    """
    need = ">= 0" if allow_zero else "> 0"
    expected = f"{need}{(' ' + unit) if unit else ''}{f' ({what})' if what else ''}"
    sign = "non-negative" if allow_zero else "positive"
    fix = hint or (
        f"Pass a {sign} value, e.g. {name}={example}." if example else f"Pass a {sign} number."
    )
    x = as_real(value, name, error=error, expected=expected if what else "", hint=fix)
    if x < 0.0 or (x == 0.0 and not allow_zero):
        raise (error or ShapeError)(f"{name} must be {expected}, got {x!r}. {fix}")
    return x


def as_int(
    value: Any,
    name: str,
    *,
    minimum: int = 0,
    error: type[MotionForceError] | None = None,
    what: str = "",
    example: int | None = None,
) -> int:
    """An integer ``>= minimum`` (``bool``, floats and strings are rejected).

    ``what`` says what the value is, ``example`` a good value for the fix.
    """
    expected = f"an integer >= {minimum}{f' ({what})' if what else ''}"
    good = max(minimum, 1) if example is None else example
    fix = f"Pass an integer >= {minimum}, e.g. {name}={good}."
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise (error or ShapeError)(
            f"{name} must be {expected}, got {_short(value)} of type {type(value).__name__}. " + fix
        )
    n = int(value)
    if n < minimum:
        raise (error or ShapeError)(f"{name} must be {expected}, got {n}. {fix}")
    return n


def as_choice(
    value: Any,
    name: str,
    choices: tuple[str, ...],
    *,
    error: type[MotionForceError] | None = None,
) -> str:
    """One of the strings ``choices`` or raise ``error`` (the message lists them)."""
    if not isinstance(value, str) or value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise (error or ShapeError)(
            f"{name} must be one of {listed}, got {_short(value)}. Pass e.g. {name}={choices[0]!r}."
        )
    return value


def as_array(
    value: Any,
    shape: tuple[int, ...],
    name: str,
    *,
    error: type[MotionForceError] | None = None,
    hint: str = "",
    what: str = "",
) -> FloatArray:
    """Return ``value`` as a finite float64 array of exactly ``shape`` or raise.

    ``what`` replaces ``"numeric array"`` in the message (e.g. ``"vector"``).
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:
        if all_finite(value):  # fast path for the control loop
            return value
        check_finite(value, name, error=error, hint=hint)
    kind = what or ("vector" if len(shape) == 1 else "array")
    expected = f"a real numeric {kind} of shape {shape}"
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise (error or ShapeError)(
            f"{name} must be {expected}; got {_short(value)} ({exc})."
            + (f" {hint}" if hint else "")
        ) from None
    if raw.dtype.kind not in _REAL_KINDS:
        why = {
            "U": "text", "S": "bytes", "c": "complex numbers", "b": "booleans",
            "O": "objects or ragged/None entries", "M": "dates", "m": "time deltas",
        }.get(raw.dtype.kind, f"dtype {raw.dtype}")  # fmt: skip
        raise (error or ShapeError)(
            f"{name} must be {expected}; got {why} ({_short(value)}). Pass int or float "
            "values, e.g. a numpy float array." + (f" {hint}" if hint else "")
        )
    arr = np.asarray(raw, dtype=np.float64)
    if arr.shape != shape and arr.ndim == 0 and shape == (1,):
        arr = arr.reshape(1)
    if arr.shape != shape:
        raise (error or ShapeError)(
            f"{name} must have shape {shape}, got shape {arr.shape} ({_short(value)})."
            + (f" {hint}" if hint else "")
        )
    check_finite(arr, name, error=error, hint=hint)
    return arr


def as_vector(
    value: Any,
    size: int,
    name: str,
    *,
    hint: str = "",
    error: type[MotionForceError] | None = None,
) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``size`` or raise.

    Raises:
        ShapeError: not a real numeric 1-D array of ``size`` entries (or ``error``).
        NonFiniteError: it contains NaN or inf (or ``error``).
    """
    if type(value) is np.ndarray and value.dtype is _F64 and value.shape == (size,):
        # fast path for the control loop: already a float vector of the right size, its
        # sum finite (a sum that overflows gets as_array's entry-wise check)
        if math.isfinite(sum(value.tolist())):
            return value
    return as_array(value, (size,), name, error=error, hint=hint, what="vector")


def as_matrix(
    value: Any,
    shape: tuple[int, int],
    name: str,
    *,
    error: type[MotionForceError] | None = None,
) -> FloatArray:
    """Return ``value`` as a finite float matrix of ``shape`` or raise."""
    return as_array(value, shape, name, error=error, what="matrix")


ROBOT_HINT = "load one with Robot.from_urdf or Robot.from_example"


def require_instance(
    value: Any, cls: type, name: str, *, error: type[MotionForceError], hint: str
) -> None:
    """Raise ``error`` unless ``value`` is a ``cls`` (the message names the type and a fix)."""
    if not isinstance(value, cls):
        raise error(
            f"{name} must be a motionforce.{cls.__name__}, got {type(value).__name__}; {hint}."
        )


def check_finite(
    arr: FloatArray,
    name: str,
    *,
    error: type[MotionForceError] | None = None,
    hint: str = "",
) -> None:
    """Raise :class:`NonFiniteError` naming the first bad entry if ``arr`` has NaN/inf."""
    if all_finite(arr):
        return
    bad = np.argwhere(~np.isfinite(arr))[0]
    idx = tuple(int(i) for i in bad)
    where = idx[0] if len(idx) == 1 else idx
    raise (error or NonFiniteError)(
        f"{name} contains a non-finite value ({arr[tuple(bad)]!r} at index {where}); "
        "all entries must be finite numbers."
        + (f" {hint}" if hint else " Replace NaN/inf by finite values (check the source).")
    )


def as_noise_std(value: Any, k: int, name: str, *, error: type[MotionForceError]) -> FloatArray:
    """A white-noise standard deviation per workspace axis: one number (every axis) or ``k``
    numbers, each finite and ``>= 0`` (N for forces, N m for moments); a new array."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.array(np.nan)
    if arr.ndim == 0:
        arr = np.full(k, float(arr))
    if arr.shape != (k,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise error(
            f"{name} must be one number >= 0 or {k} numbers >= 0 (standard deviations, one per "
            f"workspace axis: N for forces, N m for moments), got {_short(value)}; e.g. "
            f"{name}=0.2 for 0.2 N on every axis."
        )
    return arr
