"""Input checks shared by the package (internal)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import NonFiniteError, ShapeError

FloatArray = npt.NDArray[np.float64]

# np.add.reduce directly: ndarray.sum adds a Python-level wrapper call per use
_add_reduce = np.add.reduce


def fast_sum(arr: FloatArray) -> float:
    """Sum of all entries of a float array (NaN or inf if any entry is)."""
    return float(_add_reduce(arr, None))


def as_vector(value: Any, size: int, name: str, *, hint: str = "") -> FloatArray:
    """Return ``value`` as a finite float vector of length ``size`` or raise.

    Raises:
        ShapeError: if the value is not a 1-D array of ``size`` entries.
        NonFiniteError: if it contains NaN or inf.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        # fast path for the control loop: already a float vector of the right size
        if math.isfinite(fast_sum(value)):
            return value
        check_finite(value, name)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(
            f"{name} must be a numeric vector of length {size}; got {value!r} ({exc})."
        ) from None
    if arr.shape != (size,):
        if arr.ndim == 0 and size == 1:
            arr = arr.reshape(1)
    if arr.shape != (size,):
        raise ShapeError(
            f"{name} must have shape ({size},), got shape {arr.shape}."
            + (f" {hint}" if hint else "")
        )
    check_finite(arr, name)
    return arr


def as_matrix(value: Any, shape: tuple[int, int], name: str) -> FloatArray:
    """Return ``value`` as a finite float matrix of ``shape`` or raise."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(
            f"{name} must be a numeric {shape} matrix; got {value!r} ({exc})."
        ) from None
    if arr.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got shape {arr.shape}.")
    check_finite(arr, name)
    return arr


def as_scalar(value: Any, name: str) -> float:
    """Return ``value`` as a finite float or raise."""
    if type(value) is float and math.isfinite(value):  # fast path for the control loop
        return value
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a real number, got {value!r}.") from None
    if not math.isfinite(x):
        raise NonFiniteError(f"{name} must be finite, got {x!r}.")
    return x


def check_finite(arr: FloatArray, name: str) -> None:
    """Raise :class:`NonFiniteError` naming the first bad entry if ``arr`` has NaN/inf."""
    # fast path: the sum of finite entries is finite (|x| near 1e308 aside)
    if math.isfinite(fast_sum(arr)):
        return
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        idx = tuple(int(i) for i in bad)
        where = idx[0] if len(idx) == 1 else idx
        raise NonFiniteError(
            f"{name} contains a non-finite value ({arr[tuple(bad)]!r} at index {where}); "
            "all entries must be finite numbers."
        )
