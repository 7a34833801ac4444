"""Measurement filters for the sampled-time force loop, and its predicted poles.

In sampled time (controller period ``T``, zero-order hold) with a perfectly stiff contact
and the wrench measured at the sample instant (so it reflects the previous period's
torque), the force error obeys ``eps_k = -K_F eps_{k-1}``: it is multiplied by ``-K_F``
each period. ``K_F < 1`` decays, ``K_F = 1`` is marginal, ``K_F > 1`` diverges (Remark 4.3
in the corrected equations of ``docs/method.md``; the paper works in continuous time and
does not say this).

A first-order low-pass ``y_k = y_{k-1} + alpha (x_k - y_{k-1})`` on the measured wrench
changes the loop to ``eta_k = (1 - alpha (1 + K_F)) eta_{k-1}``: one real pole
``z = 1 - alpha (1 + K_F)``, stable for ``0 < alpha < 2 / (1 + K_F)`` and dead-beat at
``alpha = 1 / (1 + K_F)``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ._validation import FloatArray, all_finite, as_array, as_real, check_finite
from .errors import GainError

__all__ = ["LowPassWrenchFilter", "sampled_force_loop_pole"]


def sampled_force_loop_pole(kf: float, alpha: float = 1.0) -> float:
    """The pole of the sampled force-error loop (see the module docstring).

    Args:
        kf: force feedback gain ``K_F`` (>= 0).
        alpha: low-pass coefficient in (0, 1]; 1 means no filter.

    Returns:
        ``1 - alpha (1 + kf)``; the loop is stable iff its magnitude is < 1.
    """
    alpha = as_real(alpha, "alpha", error=GainError)
    kf = as_real(kf, "kf", error=GainError)
    if not 0.0 < alpha <= 1.0:
        raise GainError(f"alpha must be in (0, 1], got {alpha!r}; 1 means no filter.")
    if not kf >= 0:
        raise GainError(f"kf must be a finite number >= 0, got {kf!r}.")
    return 1.0 - alpha * (1.0 + kf)


class LowPassWrenchFilter:
    """First-order low-pass on the measured wrench, one update per control period.

    ``y_k = y_{k-1} + alpha (x_k - y_{k-1})``, initialised with the first sample.

    Args:
        alpha: coefficient in (0, 1] (1: no filtering).
    """

    def __init__(self, alpha: float) -> None:
        a = as_real(alpha, "alpha", error=GainError)
        if not 0.0 < a <= 1.0:
            raise GainError(
                f"alpha must be a number in (0, 1], got {alpha!r}; 1 means no filtering, "
                "LowPassWrenchFilter.deadbeat(kf) gives 1 / (1 + kf)."
            )
        self._alpha: float = a
        self._y: FloatArray | None = None

    @classmethod
    def from_cutoff(cls, cutoff_hz: float, period: float) -> LowPassWrenchFilter:
        """Filter with cutoff ``cutoff_hz`` (Hz) at control period ``period`` (s):
        ``alpha = 1 - exp(-2 pi f_c T)``."""
        fc = as_real(cutoff_hz, "cutoff_hz", error=GainError)
        T = as_real(period, "period", error=GainError)
        if not (fc > 0 and T > 0 and math.isfinite(fc * T)):
            raise GainError(
                f"cutoff_hz and period must be positive, got {cutoff_hz!r} Hz and {period!r} s; "
                "e.g. from_cutoff(50.0, 0.001) for a 50 Hz cutoff in a 1 kHz loop."
            )
        cutoff_hz, period = fc, T
        return cls(1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period))

    @classmethod
    def deadbeat(cls, kf: float) -> LowPassWrenchFilter:
        """The filter that cancels the sampled force loop's pole: ``alpha = 1 / (1 + K_F)``."""
        k = as_real(kf, "kf", error=GainError)
        if k < 0:
            raise GainError(f"kf must be >= 0, got {kf!r}.")
        return cls(1.0 / (1.0 + k))

    @property
    def alpha(self) -> float:
        return self._alpha

    def reset(self) -> None:
        """Forget the filter state (the next sample initialises it)."""
        self._y = None

    @property
    def state(self) -> FloatArray | None:
        """The filtered value ``y`` (a copy), None before the first sample."""
        return None if self._y is None else self._y.copy()

    @state.setter
    def state(self, value: npt.ArrayLike | None) -> None:
        if value is None:
            self._y = None
            return
        n = int(np.size(value)) if np.ndim(value) == 1 else 6
        self._y = as_array(value, (n,), "filter state", error=GainError).copy()

    def update(self, x: npt.ArrayLike) -> FloatArray:
        """Feed one measurement (a finite real vector), return the filtered value.

        Raises:
            ShapeError / NonFiniteError: ``x`` is not a finite real vector.
        """
        if not (type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1):
            x = as_array(x, (max(int(np.size(x)), 1),), "the measured wrench")
        elif not all_finite(x):
            check_finite(x, "the measured wrench")
        if self._y is None or self._y.shape != x.shape:
            self._y = np.array(x, dtype=float)
        else:
            self._y += self._alpha * (x - self._y)
        return self._y.copy()
